"""The built-in vehicle flown from outside its position controller, as PX4 offboard and
ArduCopter GUIDED / GUIDED_NOGPS are: SET_ATTITUDE_TARGET (type masks, modes, the hover-thrust
parameter, the setpoint timeout), and the accelerometer streams a companion computer needs
(HIGHRES_IMU, ATTITUDE_QUATERNION) at the rates SET_MESSAGE_INTERVAL asks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink import mavutil

from aero.frames import euler_to_quat
from aero.readings import Readings
from bridge.mavlink.vehicle import HOVER_THRUST_PARAM
from twin.flights.groundstation import acks, make_rig, of

mav = mavutil.mavlink
ACCEPTED = mav.MAV_RESULT_ACCEPTED
MODES = {"arducopter": ("GUIDED_NOGPS", 20), "px4": ("OFFBOARD", (6 << 16))}
# SET_ATTITUDE_TARGET type_mask: ignore the three body rates (MAVLink ATTITUDE_TARGET_TYPEMASK)
IGNORE_RATES, IGNORE_THRUST = 0b111, 1 << 6


@pytest.fixture(params=["arducopter", "px4"])
def rig(request):
    r = make_rig(request.param)
    yield r
    r.close()


def _param(rig, name: str) -> float:
    return rig.sitl.vehicle.params[name].value


def _attitude(rig, pitch: float, thrust: float, mask: int = IGNORE_RATES) -> None:
    q = euler_to_quat(0.0, pitch, 0.0)
    rig.gcs.mav.set_attitude_target_send(0, 1, 1, mask, [float(v) for v in q], 0, 0, 0, thrust)


def _set_mode(rig, custom_mode: int) -> None:
    rig.gcs.mav.set_mode_send(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)
    rig.run(0.05)


def _enter(rig) -> None:
    """Armed in the personality's attitude mode (ArduCopter: thrust as thrust)."""
    pers = rig.sitl.cfg.personality
    rig.run(0.3)
    if pers == "arducopter":
        rig.gcs.mav.param_set_send(1, 1, b"GUID_OPTIONS", 8, mav.MAV_PARAM_TYPE_INT32)
    rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    rig.run(0.05)
    _set_mode(rig, MODES[pers][1])
    assert rig.sitl.vehicle.mode == MODES[pers][0]


def test_attitude_and_thrust_fly_the_vehicle_and_time_out(rig):
    _enter(rig)
    hover = _param(rig, HOVER_THRUST_PARAM[rig.sitl.cfg.personality])
    assert 0.0 < hover < 1.0
    z0 = Readings(rig.twin.plant.readings()).position_ned_m[2]
    # a little over hover, nose down 3 deg: the vehicle climbs and accelerates forward
    for _ in range(20):
        _attitude(rig, math.radians(-3.0), hover * 1.3)
        rig.run(0.05)
    r = Readings(rig.twin.plant.readings())
    assert rig.sitl.vehicle.attitude_targets >= 20
    assert r.position_ned_m[2] < z0 - 0.01  # up
    assert r.velocity_ned_mps[0] > 0.02  # forward (north)
    assert r.euler_rad[1] == pytest.approx(math.radians(-3.0), abs=math.radians(1.0))
    # thrust ignored: refused (both autopilots need the attitude and the thrust)
    n = rig.sitl.vehicle.attitude_targets
    _attitude(rig, 0.0, hover, mask=IGNORE_RATES | IGNORE_THRUST)
    msgs = rig.run(0.05)
    assert rig.sitl.vehicle.attitude_targets == n
    assert any("ignored" in m.text for m in of(msgs, "STATUSTEXT"))
    # the stream stops: after the timeout the vehicle holds where it is
    timeout = rig.sitl.cfg.failsafe.setpoint_timeout_s
    rig.run(timeout * 0.5)
    assert rig.twin.sp.mode.value == "attitude"
    msgs = rig.run(timeout * 0.6 + 0.1)
    assert rig.twin.sp.mode.value == "position"
    assert any("attitude setpoints lost" in m.text for m in of(msgs, "STATUSTEXT"))


def test_attitude_target_ignored_outside_its_modes(rig):
    rig.run(0.3)
    rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    rig.run(0.05)  # armed in the initial mode (STABILIZE, AUTO_LOITER): a pilot's mode
    _attitude(rig, 0.0, 0.9)
    rig.run(0.1)
    assert rig.sitl.vehicle.attitude_targets == 0
    assert rig.twin.sp.mode.value == "position"


def test_arducopter_needs_thrust_as_thrust():
    rig = make_rig("arducopter")
    try:
        rig.run(0.3)
        rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        rig.run(0.05)
        _set_mode(rig, 20)
        _attitude(rig, 0.0, 0.5)  # GUID_OPTIONS 0: 0.5 is "hold the climb rate at 0"
        msgs = rig.run(0.1)
        assert rig.sitl.vehicle.attitude_targets == 0
        assert any("GUID_OPTIONS" in m.text for m in of(msgs, "STATUSTEXT"))
    finally:
        rig.close()


def test_imu_streams_at_the_asked_rate_with_the_parts_noise(rig):
    rig.run(0.3)
    for name in ("HIGHRES_IMU", "ATTITUDE_QUATERNION"):
        msg_id = getattr(mav, f"MAVLINK_MSG_ID_{name}")
        rig.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 5_000)  # 200 Hz
    assert acks(rig.run(0.05), mav.MAV_CMD_SET_MESSAGE_INTERVAL) == [ACCEPTED, ACCEPTED]
    msgs = rig.run(1.0)
    imu, att = of(msgs, "HIGHRES_IMU"), of(msgs, "ATTITUDE_QUATERNION")
    assert len(imu) == pytest.approx(200, abs=2) and len(att) == pytest.approx(200, abs=2)
    t = np.array([m.time_usec for m in imu])
    assert set(np.diff(t).tolist()) == {5_000}  # the vehicle's clock, the asked interval
    acc = np.array([(m.xacc, m.yacc, m.zacc) for m in imu])
    # standing on the rig: -g along FRD z, with the part's white noise at 200 Hz
    density = rig.twin.setup.estimation.imu.accel_noise_density_mps2_rthz
    assert acc[:, 2].mean() == pytest.approx(-9.80665, abs=0.1)
    assert acc[:, 0].std() == pytest.approx(density * math.sqrt(200.0), rel=0.3)
    q = att[-1]
    assert math.isclose(q.q1**2 + q.q2**2 + q.q3**2 + q.q4**2, 1.0, rel_tol=1e-5)
