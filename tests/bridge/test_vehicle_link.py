"""The bridge's side of the autopilot's MAVLink link, against a scripted autopilot on loopback:
telemetry in (the IMU in the estimator's frames, the height, armed), external vision out in
NED with its covariance, the kill command acknowledged."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from aero.frames import euler_to_quat, quat_world_to_ned
from bridge.mavlink.link import mavutil
from twin.flights.groundstation import free_udp_port
from twin.hardware import load_hardware
from twin.hardware.mocap_in import Pose
from twin.hardware.vehicle_in import VehicleLink, vision_covariance

pytestmark = pytest.mark.wallclock  # every test here runs on the wall clock

mavlink = mavutil.mavlink


def _pair():
    port = free_udp_port()
    hw = load_hardware()
    link = VehicleLink(
        f"udpin:127.0.0.1:{port}", hw.vehicle, position_std_m=0.0005, angle_std_rad=0.005
    )
    ap = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
    return hw, link, ap


def _poll(link, until, now_us=1000, timeout_s=2.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not until():
        link.poll(now_us)
        time.sleep(0.002)
    assert until()


def test_telemetry_in_feeds_the_estimator_in_its_frames():
    hw, link, ap = _pair()
    try:
        ap.mav.heartbeat_send(
            mavlink.MAV_TYPE_QUADROTOR,
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
            0,
            mavlink.MAV_STATE_ACTIVE,
        )
        roll, pitch, yaw = 0.1, -0.05, 0.5
        ap.mav.attitude_send(1000, roll, pitch, yaw, 0, 0, 0)
        ap.mav.local_position_ned_send(1000, 1.0, 2.0, -0.5, 0, 0, 0)
        _poll(link, lambda: link.state.received.get("LOCAL_POSITION_NED"))
        # on the autopilot's clock (ATTITUDE's 1 s since boot came at the bridge's 1 ms)
        ap.mav.highres_imu_send(1_005_000, 0.5, -0.2, -9.8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0b111)
        ap.mav.highres_imu_send(1_010_000, 0.5, -0.2, -9.8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0b111)
        # with HIGHRES_IMU coming, SCALED_IMU is not the accelerometer (no reading twice)
        ap.mav.scaled_imu_send(1010, 100, 0, -1000, 0, 0, 0, 0, 0, 0)
        _poll(link, lambda: link.state.received.get("SCALED_IMU"), now_us=12_000)
        hi, hi2 = link.take_imu()
        # FRD specific force -> FLU: at rest +g up
        assert hi.specific_force_flu_mps2 == pytest.approx([0.5, 0.2, 9.8])
        # on the bridge's clock; the second the mean over the 5 ms since the first
        assert (hi.time_us, hi2.time_us, hi2.interval_us) == (6_000, 11_000, 5_000)
        assert hi2.arrival_us == 12_000
        q_ned = quat_world_to_ned(hi.quat)
        assert np.allclose(q_ned, euler_to_quat(roll, pitch, yaw))
        st = link.state
        assert st.armed and st.euler_rad == pytest.approx((roll, pitch, yaw))
        ap.mav.local_position_ned_send(2000, 1.0, 2.0, -0.8, 0, 0, 0)
        _poll(link, lambda: st.position_ned_m[2] == pytest.approx(-0.8))
        assert st.height_above_start_m() == pytest.approx(0.3)
        assert link.age_s(5000 + 1_000_000) > 0.99 and link.take_imu() == []
    finally:
        link.close()
        ap.close()


def test_scaled_imu_is_the_accelerometer_without_highres_imu():
    hw, link, ap = _pair()
    try:
        ap.mav.attitude_send(1000, 0.0, 0.0, 0.0, 0, 0, 0)
        ap.mav.scaled_imu_send(1010, 100, 0, -1000, 0, 0, 0, 0, 0, 0)
        _poll(link, lambda: len(link.state.imu) == 1, now_us=12_000)
        (sc,) = link.take_imu()
        assert sc.specific_force_flu_mps2 == pytest.approx([0.980665, 0.0, 9.80665])  # milli-g
    finally:
        link.close()
        ap.close()


def test_vision_out_in_ned_with_covariance_and_kill():
    hw, link, ap = _pair()
    try:
        ap.mav.heartbeat_send(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0)
        _poll(link, lambda: link.state.heartbeat_us is not None)  # udpin learns where to send
        yaw = 0.3  # counter-clockwise from the twin's x: NED yaw -0.3
        q = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        link.send_vision(Pose(123_000, 133_000, np.array([1.0, 2.0, 0.5]), q, True))
        m = ap.recv_match(type="VISION_POSITION_ESTIMATE", blocking=True, timeout=2)
        assert m is not None and m.usec == 123_000
        assert (m.x, m.y, m.z) == pytest.approx((1.0, -2.0, -0.5))
        assert (m.roll, m.pitch, m.yaw) == pytest.approx((0.0, 0.0, -0.3), abs=1e-6)
        assert list(m.covariance) == pytest.approx(vision_covariance(0.0005, 0.005))
        cov = m.covariance
        assert cov[0] == pytest.approx(0.0005**2) and cov[20] == pytest.approx(0.005**2)
        assert m.get_srcComponent() == hw.vehicle.bridge_component_id
        kill = (mavlink.MAV_CMD_DO_FLIGHTTERMINATION, 0, 1, 0, 0, 0, 0, 0, 0)
        # a kill for another component is not ours
        ap.mav.command_long_send(1, 42, *kill)
        _poll(link, lambda: link.state.received.get("COMMAND_LONG") == 1)
        assert not link.state.killed
        # ours, from a ground station (system 255) as the autopilot routes it: acknowledged
        gcs = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{link.url.rsplit(':', 1)[1]}",
            source_system=255,
            source_component=190,
        )
        try:
            gcs.mav.command_long_send(1, hw.vehicle.bridge_component_id, *kill)
            _poll(link, lambda: link.state.received.get("COMMAND_LONG") == 2)
            assert link.state.killed
            ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
            assert ack.command == mavlink.MAV_CMD_DO_FLIGHTTERMINATION
            assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        finally:
            gcs.close()
    finally:
        link.close()
        ap.close()
