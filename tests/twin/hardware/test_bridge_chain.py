"""The whole real-hardware chain without hardware: the built-in `twin sitl` vehicle as the
autopilot (loopback UDP) <-> `twin bridge`'s loop <-> a simulated ICS servo chain (pty) and a
simulated Motive NatNet server (loopback UDP), paced to the wall clock, about 5 s."""

from __future__ import annotations

import numpy as np
import pytest
from flights import PAPER_TWIN
from sim_hardware import IcsChain, NatNetServer

from bridge.mavlink.link import mavutil
from twin.flights.groundstation import Served, free_udp_port, loopback_sitl
from twin.hardware import load_hardware
from twin.hardware.bridge import Bridge
from twin.hardware.mocap_in import NatNetSource
from twin.hardware.servo_out import ServoOutput
from twin.hardware.vehicle_in import VehicleLink
from twin.settings import load_setup

pytestmark = pytest.mark.wallclock  # every test here runs on the wall clock

# the script, in seconds of the bridge's clock
MOCAP_OFF, MOCAP_ON, LINK_OFF, KILL, END = 1.6, 2.4, 3.1, 4.1, 4.6


def _tlog_vision(path):
    """The vehicle's tlog: (its wall-clock stamp, the capture time the bridge put in usec)."""
    log = mavutil.mavlink_connection(str(path))
    out = []
    while (m := log.recv_match(type="VISION_POSITION_ESTIMATE")) is not None:
        out.append((m._timestamp, m.usec * 1e-6))
    return np.array(out)


def test_sitl_vehicle_bridge_servos_and_mocap(tmp_path):
    hw = load_hardware()
    hw = hw.model_copy(
        update={
            "mocap": hw.mocap.model_copy(update={"timeout_s": 0.3}),
            "vehicle": hw.vehicle.model_copy(update={"timeout_s": 0.5}),
            # the simulated chain is a thread of this process, beside the vehicle's physics:
            # it waits for the GIL (5 ms switch interval, more on a loaded machine) where a
            # real servo answers in under a millisecond; faults are tested in test_servos.py
            # and test_bridge_loop.py
            "servos": hw.servos.model_copy(update={"reply_timeout_s": 0.2}),
        }
    )
    setup = load_setup(PAPER_TWIN)
    est = setup.estimation.mocap
    port = free_udp_port()
    sitl = loopback_sitl(port, tlog=tmp_path / "vehicle.tlog")
    served = Served(sitl)
    with NatNetServer(speed_mps=0.5) as motive, IcsChain() as chain:
        mocap = NatNetSource(
            "127.0.0.1", hw.mocap, latency_us=est.latency_us, unicast=True, command_port=motive.port
        )
        vehicle = VehicleLink(
            f"udpin:127.0.0.1:{port}",
            hw.vehicle,
            position_std_m=est.position_noise_std_m,
            angle_std_rad=est.yaw_noise_std_rad,
        )
        servos = ServoOutput(f"ics:{chain.name}", hw.servos, setup.legs)
        bridge = Bridge(setup, hw, mocap=mocap, vehicle=vehicle, servos=servos)
        ticks, marks = [], {}
        served.__enter__()
        try:

            def script(tick) -> None:
                t = tick.time_us * 1e-6
                ticks.append(tick)
                if t >= MOCAP_OFF and "mocap_off" not in marks:
                    marks["mocap_off"] = t
                    motive.tracking = False  # occluded: Motive sends the body untracked
                if t >= MOCAP_ON and "mocap_on" not in marks:
                    marks["mocap_on"] = t
                    motive.tracking = True
                if t >= LINK_OFF and "link_off" not in marks:
                    marks["link_off"] = t
                    marks["vision_at_link_off"] = bridge.c.vision_sent
                    served.__exit__(None, None, None)  # the vehicle falls silent
                if t >= KILL and "kill" not in marks:
                    marks["kill"] = t
                    marks["bytes_at_kill"] = chain.received_bytes
                    # a ground station's kill, relayed by the autopilot to the bridge
                    sitl.vehicle.links[0].mav.command_long_send(
                        1,
                        hw.vehicle.bridge_component_id,
                        mavutil.mavlink.MAV_CMD_DO_FLIGHTTERMINATION,
                        0,
                        1,
                        0,
                        0,
                        0,
                        0,
                        0,
                        0,
                    )

            summary = bridge.run(END, on_tick=script)
        finally:
            if "link_off" not in marks:
                served.__exit__(None, None, None)
            bridge.close()
            sitl.close()
        bytes_at_end = chain.received_bytes
        log = list(chain.log)

    def during(a, b):
        return [k for k in ticks if a <= k.time_us * 1e-6 < b]

    # walking before the mocap goes: the vehicle heard, the mocap fresh, the legs move
    walk = during(0.8, MOCAP_OFF)
    assert walk and all(k.mode == "walk" for k in walk), {(k.mode, k.why) for k in walk}
    sent = [k for k in walk if k.sent]
    angles = np.array([k.targets_rad for k in sent])
    assert angles.std(axis=0).max() > 0.02  # the policy walks the legs
    # vision reaches the vehicle at the configured rate (its own tlog, its wall-clock stamps)
    vis = _tlog_vision(tmp_path / "vehicle.tlog")
    t_vis = vis[vis[:, 1] < MOCAP_OFF, 0]  # the vehicle's stamps while every frame was valid
    rate = (len(t_vis) - 1) / (t_vis[-1] - t_vis[0])
    assert rate == pytest.approx(hw.vision.rate_hz, rel=0.1), rate
    assert len(vis) >= marks["vision_at_link_off"] - 2  # every one sent while it listened
    # mocap lost beyond its timeout: the legs stand (the zero posture, rate-limited)
    stand = during(MOCAP_OFF + hw.mocap.timeout_s + 0.1, MOCAP_ON)
    assert stand and all(k.mode == "stand" and k.why == "mocap lost" for k in stand), {
        (k.mode, k.why) for k in stand
    }
    assert np.abs(stand[-1].targets_rad).max() < 0.02
    back = during(MOCAP_ON + 0.2, LINK_OFF)
    assert back and all(k.mode == "walk" for k in back), {(k.mode, k.why) for k in back}
    # the vehicle silent beyond its timeout: the legs hold what they had
    hold = during(LINK_OFF + hw.vehicle.timeout_s + 0.1, KILL)
    assert hold and all(k.mode == "hold" for k in hold), {(k.mode, k.why) for k in hold}
    assert np.ptp(np.array([k.targets_rad for k in hold]), axis=0).max() == 0.0
    # killed: nothing more on the servo line
    killed = during(KILL + 0.1, END)
    assert killed and all(k.mode == "killed" for k in killed) and summary["killed"]
    extra = bytes_at_end - marks["bytes_at_kill"]
    assert extra <= 6 * 4, extra  # at most the exchange under way
    # every command reached the chain inside the joints' range, and no faster than the servo
    lo, hi = setup.legs.model.joint_range_rad
    c_lo, c_hi = servos.to_counts(np.array([lo] * 4))[0], servos.to_counts(np.array([hi] * 4))[0]
    pos = np.array([p for _, _, p in log if p])
    assert pos.min() >= c_lo and pos.max() <= c_hi
    sent = [k for k in ticks if k.sent]
    for a, b in zip(sent, sent[1:], strict=False):
        dt = (b.time_us - a.time_us) * 1e-6
        assert np.abs(b.targets_rad - a.targets_rad).max() <= servos.max_rate_radps * dt + 1e-9
    assert summary["servos"]["faults"] == 0, summary["servos"]["last_error"]
    assert summary["servos"]["commands"] == len(sent)
