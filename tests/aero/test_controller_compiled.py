"""The compiled cascade against its own source: a closed-loop flight through every mode, with
the mixer saturated, flown once with the numba kernels and once with their ``.py_func``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aero import AeroConfig, Quadrotor
from aero import controller as ctl
from aero.controller import FlightController, Mode, Setpoint

FLIGHT_S = 4.0


def _setpoint(t: float, hold: tuple[float, float, float]) -> Setpoint:
    """Setpoint changes in every mode; the rate demand and the load below saturate the mixer."""
    x, y, z = hold
    if t < 0.8:
        return Setpoint(Mode.POSITION, position_ned_m=(x + 3.0, y - 1.0, z - 1.0), yaw_rad=0.5)
    if t < 1.6:
        return Setpoint(Mode.VELOCITY, velocity_ned_mps=(20.0, 1.0, -0.5), yaw_rad=-0.3)
    if t < 2.2:
        return Setpoint(Mode.ATTITUDE, roll_rad=0.2, pitch_rad=-0.1)
    if t < 2.4:
        return Setpoint(Mode.ATTITUDE, roll_rad=-0.1, thrust_n=40.0)
    if t < 2.6:
        return Setpoint(Mode.RATE, rates_frd_radps=(12.0, -6.0, 4.0), thrust_n=3.0)
    return Setpoint(Mode.POSITION, position_ned_m=hold, velocity_ned_mps=(0.2, 0.0, 0.0))


def _fly(vehicle: AeroConfig, *, as_array: bool) -> tuple[np.ndarray, np.ndarray]:
    """Duties and saturation flags of every step; one Setpoint object changed in place, as
    the twin does."""
    q = Quadrotor(vehicle)
    fc = FlightController(vehicle.controller, q.params, q.dt)
    fc.arm(q.fast_readings())
    hold = fc.position_hold
    sp = Setpoint()
    duties, sat = [], []
    for _ in range(round(FLIGHT_S / q.dt)):
        t = q.time_s
        q.set_external_load((0.0, 0.0, 30.0 if 3.0 <= t < 3.4 else 0.0), (0.0, 0.0, 0.0))
        new = _setpoint(t, hold)
        for name in Setpoint.__dataclass_fields__:
            setattr(sp, name, getattr(new, name))
        r = q.fast_readings()
        d = fc.update(np.array(r) if as_array else r, sp)
        duties.append(d)
        s = fc.saturation
        sat.append([*s["positive"], *s["negative"], s["thrust"]])
        q.set_esc(d)
        q.step()
    return np.array(duties), np.array(sat)


@pytest.fixture(scope="module")
def compiled(vehicle: AeroConfig) -> tuple[np.ndarray, np.ndarray]:
    return _fly(vehicle, as_array=False)


def test_kernels_are_compiled(compiled: tuple[np.ndarray, np.ndarray]) -> None:
    for name in ctl._KERNELS:
        kernel = getattr(ctl, name)
        assert hasattr(kernel, "py_func"), name
    assert ctl._update.signatures  # the flight ran the compiled cascade


def test_compiled_equals_python(
    vehicle: AeroConfig, compiled: tuple[np.ndarray, np.ndarray], monkeypatch
) -> None:
    duties, sat = compiled
    # the flight reached the limits: the collective both ways, torque in every axis
    assert (sat[:, 6] > 0).any() and (sat[:, 6] < 0).any()
    assert sat[:, :6].any(axis=0).all()
    assert duties.max() == 1.0
    for name in ctl._KERNELS:
        monkeypatch.setattr(ctl, name, getattr(ctl, name).py_func)
    py_duties, py_sat = _fly(vehicle, as_array=False)
    np.testing.assert_allclose(duties, py_duties, rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(sat, py_sat)


def test_array_readings_equal_tuple_readings(
    vehicle: AeroConfig, compiled: tuple[np.ndarray, np.ndarray]
) -> None:
    duties, _ = compiled
    np.testing.assert_array_equal(_fly(vehicle, as_array=True)[0], duties)


def test_state_reads_back_through_the_attributes(vehicle: AeroConfig) -> None:
    q = Quadrotor(vehicle)
    fc = FlightController(vehicle.controller, q.params, q.dt)
    r = q.fast_readings()
    fc.arm(r)
    assert fc.position_hold == (r[0], r[1], r[2]) and fc.yaw_hold == r[8]
    assert fc.last_thrust_n == pytest.approx(fc.mass_kg * 9.80665)
    assert fc.last_attitude_sp == (1.0, 0.0, 0.0, 0.0)
    fc.update(r, Setpoint(Mode.RATE, rates_frd_radps=(0.5, 0.0, 0.0), yaw_rad=0.25))
    assert fc.yaw_hold == 0.25
    assert fc.last_rate_sp == (0.5, 0.0, 0.0)
    assert math.isclose(sum(fc.last_rotor_thrust_n), fc.last_thrust_n, rel_tol=1e-12)
    assert all(isinstance(v, float) for v in fc.last_rotor_thrust_n)
