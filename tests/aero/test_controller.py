"""The flight controller: step responses against the bars of issue 3 (shortened where they
can be), the modes, yaw hold, tilt and speed limits, anti-windup, integrator reset on arming."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aero import checks as C
from aero.checks import Flight
from aero.controller import Mode, Setpoint


def test_attitude_step_meets_the_bars(vehicle) -> None:
    m, _ = C.attitude_step(vehicle, 10.0)
    assert m["rise_time_s"] <= C.BAR_ATT_RISE_S
    assert m["overshoot_pct"] <= C.BAR_ATT_OVERSHOOT_PCT
    assert m["settling_time_s"] < 1.0


def test_velocity_step_meets_the_bar(vehicle) -> None:
    m, _ = C.velocity_step(vehicle, 1.0)
    assert m["settling_time_s"] <= C.BAR_VEL_SETTLE_S
    # the tilt that 1 m/s needs stays well inside the tilt limit
    assert 1.0 < m["max_tilt_deg"] < vehicle.controller.limits.max_tilt_deg


def test_load_step_meets_the_bars(vehicle) -> None:
    m, _ = C.load_step(vehicle, 5.0)
    assert m["peak_height_error_m"] <= C.BAR_LOAD_PEAK_M
    assert m["steady_height_error_m"] <= C.BAR_LOAD_STEADY_M


def test_rate_mode_tracks_a_roll_rate(vehicle) -> None:
    fl = Flight.start(vehicle)
    fl.fly(0.4, Setpoint(Mode.RATE, rates_frd_radps=(1.0, 0.0, 0.0)))
    p, q, r = fl.quad.state.rates_frd_radps
    assert p == pytest.approx(1.0, abs=0.05)
    assert abs(q) < 0.05 and abs(r) < 0.05


def test_yaw_hold_against_a_yaw_disturbance(vehicle) -> None:
    fl = Flight.start(vehicle)
    yaw0 = fl.quad.state.euler_rad[2]
    fl.quad.set_external_load((0.0, 0.0, 0.0), (0.0, 0.0, 0.05))
    fl.fly(3.0, Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold))
    dyaw = math.remainder(fl.quad.state.euler_rad[2] - yaw0, math.tau)
    assert abs(dyaw) < math.radians(1.0)


def test_yaw_setpoint_is_reached(vehicle) -> None:
    fl = Flight.start(vehicle)
    target = math.radians(30.0)
    # yaw is the slow axis (PX4: MC_YAW_P 2.8 at MC_YAW_WEIGHT 0.4): give it 5 s
    fl.fly(5.0, Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold, yaw_rad=target))
    assert math.remainder(fl.quad.state.euler_rad[2] - target, math.tau) == pytest.approx(
        0.0, abs=math.radians(1.0)
    )


def test_tilt_limit(vehicle) -> None:
    fl = Flight.start(vehicle)
    fl.fly(1.5, Setpoint(Mode.VELOCITY, velocity_ned_mps=(20.0, 0.0, 0.0)))
    a = fl.arrays()
    tilt = np.degrees(np.arccos(np.cos(a["roll"]) * np.cos(a["pitch"])))
    assert tilt.max() <= vehicle.controller.limits.max_tilt_deg + 2.0
    assert tilt.max() > 10.0  # it did lean into the demand


def test_speed_limit_in_position_mode(vehicle) -> None:
    fl = Flight.start(vehicle)
    x, y, z = fl.fc.position_hold
    fl.fly(6.0, Setpoint(Mode.POSITION, position_ned_m=(x + 100.0, y, z)))
    a = fl.arrays()
    assert np.hypot(a["vn"], a["ve"]).max() <= vehicle.controller.limits.max_speed_xy_mps * 1.05


def test_integrators_reset_on_arming_and_hold_the_load(vehicle) -> None:
    fl = Flight.start(vehicle)
    fl.quad.set_external_load((0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    fl.fly(3.0, Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold))
    # the z velocity integrator carries the 5 N load: 5 N / m of extra upward acceleration
    i_z = fl.fc.integrators["velocity"][2]
    assert -i_z == pytest.approx(5.0 / fl.quad.params.mass_kg, rel=0.1)
    fl.fc.arm(fl.quad.fast_readings())
    assert all(v == 0.0 for k in ("rate", "velocity") for v in fl.fc.integrators[k])


def test_anti_windup_when_thrust_saturates(vehicle) -> None:
    """A load the rotors cannot carry: the z integrator stops growing instead of winding up
    to its limit, so the vehicle recovers as soon as the load goes."""
    fl = Flight.start(vehicle)
    fl.quad.set_external_load((0.0, 0.0, 25.0), (0.0, 0.0, 0.0))
    hold = Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold)
    fl.fly(1.0, hold)
    i_z = fl.fc.integrators["velocity"][2]
    assert abs(i_z) < 0.9 * vehicle.controller.velocity.i_limit_mps2
    fl.quad.set_external_load((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    fl.fly(4.0, hold)
    a = fl.arrays()
    after = a["t"] > a["t"][-1] - 1.0
    assert np.abs(a["down"][after] - hold.position_ned_m[2]).max() < 0.1


def test_position_hold_is_steady(vehicle) -> None:
    fl = Flight.start(vehicle)
    hold = Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold)
    fl.fly(2.0, hold)
    np.testing.assert_allclose(fl.quad.state.position_ned_m, hold.position_ned_m, atol=1e-3)


def test_retune_in_flight_changes_the_gains_and_keeps_the_state(vehicle) -> None:
    """A ground station's PARAM_SET (twin sitl) retunes the flying controller: the integrators,
    the scheduled inertia and the feed-forward carry on; tuned back, it flies as one never
    retuned, to the bit."""
    from aero.controller import FlightController
    from aero.quadrotor import Quadrotor

    quad = Quadrotor(vehicle)
    fcs = [FlightController(vehicle.controller, quad.params, quad.dt) for _ in range(2)]
    sp = Setpoint(mode=Mode.VELOCITY, velocity_ned_mps=(1.0, 0.0, 0.0))
    r = quad.fast_readings()
    for fc in fcs:
        fc.arm(r)
        fc.set_inertia(tuple(2 * j for j in quad.params.inertia_kgm2))
        fc.torque_feedforward_frd_nm = (0.0, 0.1, 0.0)
    for _ in range(500):
        duties = [fc.update(r, sp) for fc in fcs]
        quad.set_esc(duties[0])
        quad.step()
        r = quad.fast_readings()
    fc = fcs[0]
    before = (fc.integrators, fc.inertia, fc.torque_feedforward_frd_nm)
    data = vehicle.controller.model_dump()
    data["velocity"]["p_xy"] = 1.5
    fc.retune(type(vehicle.controller).model_validate(data))
    assert fc.cfg.velocity.p_xy == 1.5
    assert (fc.integrators, fc.inertia, fc.torque_feedforward_frd_nm) == before
    fc.retune(vehicle.controller)
    for _ in range(200):
        duties = [c.update(r, sp) for c in fcs]
        assert duties[0] == duties[1]
        quad.set_esc(duties[0])
        quad.step()
        r = quad.fast_readings()
    fc.retune(type(vehicle.controller).model_validate(data))
    assert fc.update(r, sp) != fcs[1].update(r, sp)  # the new gain acts
