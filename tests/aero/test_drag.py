"""Body and rotor drag: opposes the airspeed and grows with it (JSBSim's wind as the source)."""

from __future__ import annotations

import pytest

from aero import Quadrotor


def _drag_x(vehicle, wind_north_mps: float) -> float:
    wind = vehicle.wind.model_copy(update={"steady_ned_mps": (wind_north_mps, 0.0, 0.0)})
    q = Quadrotor(vehicle.model_copy(update={"wind": wind}))
    q.set_esc([q.hover_duty()] * 4)
    q.step()
    return float(q.state.specific_force_frd_mps2[0] * q.params.mass_kg)


def test_drag_follows_the_wind_and_grows_with_airspeed(vehicle) -> None:
    f1, f2, f4 = (_drag_x(vehicle, w) for w in (1.0, 2.0, 4.0))
    assert 0.0 < f1 < f2 < f4  # a wind from the south (blowing north) pushes north
    # rotor drag is linear in airspeed, body drag quadratic: between the two laws
    assert 2.0 * f1 <= f2 * 1.001 and f4 <= 4.0 * f2
    assert _drag_x(vehicle, -2.0) == pytest.approx(-f2, rel=1e-6)


def test_rotor_drag_dominates_at_walking_speed(vehicle) -> None:
    # Aero.xml: 6.13e-4 N/(m/s)/rps rotor drag (PX4's EKF2_MCOEF 0.15 1/s at 1.28 kg),
    # 0.0286 m^2 body CdA; at 2 m/s the rotors at ~95 rps each give ~0.47 N, the body ~0.07 N
    assert _drag_x(vehicle, 2.0) == pytest.approx(0.54, rel=0.1)


def test_rotor_drag_acts_in_the_rotor_plane(vehicle) -> None:
    """In a head wind the drag pushes above the CG and pitches the nose: rotor drag h = 0.03 m
    above the airframe CG (Propulsion.xml), body drag at the airframe CG, both above the CG of
    airframe + payload."""
    wind = vehicle.wind.model_copy(update={"steady_ned_mps": (2.0, 0.0, 0.0)})
    q = Quadrotor(vehicle.model_copy(update={"wind": wind}))
    q.set_esc([q.hover_duty()] * 4)
    q.step()
    s0 = q.state
    drag = float(s0.specific_force_frd_mps2[0] * q.params.mass_kg)
    body = 0.5 * 1.225 * 2.0**2 * 0.0286  # Aero.xml: CdA 0.0286 m^2 front, ISA sea level
    rotor = drag - body
    steps = 20
    for _ in range(steps):
        q.step()
    q_dot = (q.state.rates_frd_radps[1] - s0.rates_frd_radps[1]) / (steps * q.dt)
    p = vehicle.payload
    cg_below_m = p.mass_kg * p.position_frd_m[2] / q.params.mass_kg
    h_rotor_m = 0.03  # Propulsion.xml: rotor plane above the airframe CG
    moment = -(h_rotor_m + cg_below_m) * rotor - cg_below_m * body  # nose down (FRD pitch < 0)
    assert q_dot == pytest.approx(moment / q.params.inertia_kgm2[1], rel=0.03)
    # without the rotor-plane lever the nose would pitch about half as fast
    assert abs(q_dot) > 1.5 * abs(-cg_below_m * drag / q.params.inertia_kgm2[1])
