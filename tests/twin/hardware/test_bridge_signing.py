"""`twin bridge --signing-key`: the bridge's link to a vehicle that signs (MAVLink 2 signing, the
key of a passphrase as MAVProxy's `signing key`): with the key both ways are heard, without it
the vehicle refuses the bridge's messages; on the simulated clock."""

from __future__ import annotations

from twin.flights.groundstation import free_udp_port, loopback_sitl
from twin.flights.sitl import key_from_file
from twin.hardware import load_hardware
from twin.hardware.vehicle_in import VehicleLink


def _exchange(sitl, link, ticks=100):
    for k in range(ticks):
        sitl.step()
        link.poll(k * 5000)
        if k % 20 == 0:
            link.heartbeat()


def test_a_signed_link_both_ways_and_unsigned_refused(tmp_path):
    (tmp_path / "key.txt").write_text("lab robot passphrase\n")
    key = key_from_file(tmp_path / "key.txt")
    hw = load_hardware()
    for with_key in (True, False):
        port = free_udp_port()
        sitl = loopback_sitl(port, key=key)
        link = VehicleLink(
            f"udpin:127.0.0.1:{port}",
            hw.vehicle,
            position_std_m=0.0005,
            angle_std_rad=0.005,
            key=key if with_key else None,
        )
        try:
            _exchange(sitl, link)
            v = sitl.vehicle
            assert link.state.received.get("HEARTBEAT", 0) >= 1  # the vehicle's, signed
            if with_key:
                assert v.counters.rejected_unsigned == 0 and v.counters.received > 0
            else:
                assert v.counters.rejected_unsigned > 0 and v.counters.received == 0
        finally:
            link.close()
            sitl.close()
