"""Mocap in for `twin bridge`: a simulated Motive server on loopback (unicast and multicast)
read by NatNetSource into the twin's world, an unsupported bitstream refused, and a recorded
Motive take replayed on the bridge's clock."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from flights import PAPER_TWIN
from sim_hardware import NatNetServer

from twin.errors import InputError
from twin.flights.groundstation import free_udp_port
from twin.hardware import load_hardware
from twin.hardware.bridge import Bridge
from twin.hardware.mocap_in import CsvReplay, NatNetSource, open_mocap
from twin.motive import read_motive_csv
from twin.settings import load_setup

TAKE = Path(__file__).resolve().parents[2] / "data" / "motive_sample_take.csv"


def _collect(src, n=20, timeout_s=3.0, every_s=0.002):
    poses, end = [], time.monotonic() + timeout_s
    while len(poses) < n and time.monotonic() < end:
        poses += src.poll(round(time.monotonic() * 1e6))
        time.sleep(every_s)
    return poses


def _check_stream(poses, server):
    assert len(poses) >= 20 and all(p.valid for p in poses)
    # Motive (x, 0.5 up, 0) -> the twin's (x, 0, 0.5); moving forward at the server's speed
    xs = np.array([p.position_m for p in poses])
    assert np.allclose(xs[:, 1:], [0.0, 0.5], atol=1e-6)
    t = np.array([p.capture_us for p in poses]) * 1e-6
    assert np.polyfit(t, xs[:, 0], 1)[0] == pytest.approx(server.speed_mps, rel=0.2)
    # capture time from Motive's own stamps: mid-exposure to transmit, 4.5 ms at 10 MHz, before
    # it was sent (the least delay seen); frames read together keep Motive's 10 ms spacing
    assert all(p.arrival_us - p.capture_us >= 4500 for p in poses)
    assert np.median(np.diff([p.capture_us for p in poses])) == pytest.approx(10_000, rel=0.2)


@pytest.mark.wallclock
def test_unicast_stream_into_the_world_frame():
    hw = load_hardware()
    with NatNetServer(speed_mps=0.5) as server:
        src = NatNetSource.from_url(
            f"natnet://127.0.0.1:{server.port}?unicast", hw.mocap, latency_us=10_000
        )
        try:
            poses = _collect(src)
            assert src.server_info.application == "Motive" and src.version == (3, 1)
            _check_stream(poses, server)
            bursts = _collect(src, n=20, every_s=0.05)  # read every 50 ms: five at a time
            _check_stream(bursts, server)
            assert len({p.arrival_us for p in bursts}) < len(bursts) / 2
            server.tracking = False
            time.sleep(0.05)
            src.poll(0)
            assert not any(p.valid for p in _collect(src, 5))
        finally:
            src.close()


@pytest.mark.wallclock
def test_multicast_stream_on_loopback():
    port = free_udp_port()
    hw = load_hardware()
    mocap = hw.mocap.model_copy(update={"data_port": port})
    group = mocap.multicast_group
    with NatNetServer(multicast=(group, port)) as server:
        src = NatNetSource.from_url(
            f"natnet://127.0.0.1:{server.port}?interface=127.0.0.1", mocap, latency_us=10_000
        )
        try:
            assert not src.unicast
            _check_stream(_collect(src), server)
        finally:
            src.close()


@pytest.mark.wallclock
def test_a_server_on_an_unsupported_bitstream_is_not_trusted():
    hw = load_hardware()
    with NatNetServer(version=(4, 1, 0, 0)) as server:
        src = NatNetSource.from_url(
            f"natnet://127.0.0.1:{server.port}?unicast", hw.mocap, latency_us=10_000
        )
        try:
            end = time.monotonic() + 3
            while not src.error and time.monotonic() < end:
                src.poll(0)
                time.sleep(0.005)
            assert "4.1 is not supported" in src.error
            time.sleep(0.05)
            assert src.poll(0) == [] and server.sent > 0
            bridge = Bridge(load_setup(PAPER_TWIN), hw, mocap=src, vehicle=None, servos=None)
            tick = bridge.step(2_000_000)
            assert tick.mode == "stand" and "4.1 is not supported" in tick.why
        finally:
            src.close()


def test_a_recorded_take_replays_on_the_bridge_clock():
    frames = read_motive_csv(TAKE)
    src = open_mocap(str(TAKE), load_hardware().mocap, latency_us=10_000)
    assert isinstance(src, CsvReplay)
    assert src.poll(9_999) == []  # the first frame arrives one latency after its capture
    first = src.poll(10_000)
    assert len(first) == 1 and first[0].capture_us == 0
    got = first + src.poll(1_010_000)  # one second of a 100 Hz take
    assert len(got) == 101
    for pose, frame in zip(got, frames, strict=False):
        assert pose.valid == frame.valid
        assert np.allclose(pose.position_m, frame.position_m)
        assert pose.yaw_rad == pytest.approx(frame.yaw_rad)
    while not src.finished:
        src.poll(10**9)
    assert src.frames == len(frames)


def test_mocap_specs():
    cfg = load_hardware().mocap
    for bad in (
        "natnet://",
        "natnet://h:99999",
        "natnet://h?x=1",
        "natnet://h?interface=eth0",
        "tcp://h",
        "nofile.csv",
    ):
        with pytest.raises(InputError, match="--mocap"):
            open_mocap(bad, cfg, latency_us=0)
