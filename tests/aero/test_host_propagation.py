"""``Quadrotor(host_propagation=True)``: JSBSim as the airframe's force model only, evaluated at a
state another engine integrates (``step_at``), gives the forces JSBSim computes with its own
propagation at the same state; what it leaves out by design is measured and bounded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aero import AeroConfig
from aero.controller import FlightController, Mode, Setpoint
from aero.frames import euler_to_quat, quat_to_rotmat
from aero.quadrotor import FT_M, G0_MPS2, N_ROTORS, Quadrotor

# The manoeuvre: a position hold from standstill (rotors spinning up, the fall caught), then a
# velocity step with a climb, in NED.  Peak body rates ~3.9 rad/s, tilt ~24 deg, speed ~2.5 m/s.
_HOLD_STEPS = 1000
_STEPS = 4000
_VELOCITY_STEP_NED_MPS = (2.0, -1.0, -1.0)
_WINDS_NED_MPS = {"still": (0.0, 0.0, 0.0), "wind": (2.0, -1.5, 0.3)}
# JSBSim's propeller inertia (aero/models/engine/DJI_9450.xml) and sense (Propulsion.xml)
_PROP_IXX_KGM2 = 6.52e-5
_PROP_SENSE = (1.0, 1.0, -1.0, -1.0)
_RPM_TO_RADPS = 2.0 * math.pi / 60.0


def _config(vehicle: AeroConfig, wind_ned_mps) -> AeroConfig:
    """As ``twin.cosim.Plant`` builds it (no point-mass payload, rotors still at the start),
    20 m up so that JSBSim's own run never meets the ground, in a steady wind."""
    return vehicle.model_copy(
        update={
            "payload": vehicle.payload.model_copy(update={"point_mass": False}),
            "start": vehicle.start.model_copy(update={"spin_up_s": 0.0, "height_m": 20.0}),
            "wind": vehicle.wind.model_copy(update={"steady_ned_mps": wind_ned_mps}),
        }
    )


def _host_state(a: Quadrotor):
    """JSBSim's own state of ``a`` as a host would hand it to ``step_at``: the CG's velocity in
    body FRD, the attitude body -> NED and the height above the ground."""
    r = a.fast_readings()
    q = euler_to_quat(r[6], r[7], r[8])
    vel_body = quat_to_rotmat(q).T @ np.array(r[3:6])
    return tuple(float(v) for v in vel_body), q, a.fdm["position/h-agl-ft"] * FT_M


def _aero_velocity_mps(q: Quadrotor) -> np.ndarray:
    return np.array([q.fdm[f"velocities/{k}-aero-fps"] for k in "uvw"]) * FT_M


def _fly_both(cfg: AeroConfig) -> dict[str, np.ndarray]:
    """A flies itself (JSBSim's propagation) under a flight controller; B evaluates the same
    duties at A's state each step.  Per step: force and moment differences, rotor speed
    difference, air velocity difference, A's body rates and the rotors' gyroscopic bound."""
    a = Quadrotor(cfg, single_step_integrators=True)
    b = Quadrotor(cfg, host_propagation=True)
    fc = FlightController(cfg.controller, a.params, a.dt)
    fc.arm(a.fast_readings())
    hold = Setpoint(mode=Mode.POSITION, position_ned_m=(0.0, 0.0, 0.0))
    go = Setpoint(mode=Mode.VELOCITY, velocity_ned_mps=_VELOCITY_STEP_NED_MPS)
    out = {k: np.zeros(_STEPS) for k in ("df", "df_rel", "dm", "drpm", "dair", "rate", "gyro")}
    out["tilt"] = np.zeros(_STEPS)
    out["speed"] = np.zeros(_STEPS)
    sense = np.array(_PROP_SENSE)
    for k in range(_STEPS):
        duties = fc.update(a.fast_readings(), hold if k < _HOLD_STEPS else go)
        a.set_esc(duties)
        a.step()  # JSBSim integrates to t + dt, then evaluates its forces there
        vel, q, h = _host_state(a)
        b.set_esc(duties)
        b.step_at(vel, q, h)
        fa, ma = (np.array(v) for v in a.own_loads_frd())
        lb = np.array(b.loads_frd())
        out["df"][k] = np.linalg.norm(fa - lb[:3])
        out["df_rel"][k] = out["df"][k] / np.linalg.norm(fa)
        out["dm"][k] = np.linalg.norm(ma - lb[3:])
        rpm_a = np.array(a.rotor_rpm())
        out["drpm"][k] = np.abs(rpm_a - b.rotor_rpm()).max()
        out["dair"][k] = np.abs(_aero_velocity_mps(a) - _aero_velocity_mps(b)).max()
        r = a.fast_readings()
        rate = np.linalg.norm(r[9:12])
        out["rate"][k] = rate
        # |w x H| <= |w| |H|, H the rotors' net angular momentum along the shaft
        out["gyro"][k] = rate * _PROP_IXX_KGM2 * abs(sense @ rpm_a) * _RPM_TO_RADPS
        out["tilt"][k] = math.hypot(r[6], r[7])
        out["speed"][k] = np.linalg.norm(r[3:6])
    return out


@pytest.fixture(scope="module")
def flights(vehicle: AeroConfig):
    """The manoeuvre in each wind, flown once per module on first use."""
    done: dict[str, dict[str, np.ndarray]] = {}

    def get(wind: str) -> dict[str, np.ndarray]:
        if wind not in done:
            done[wind] = _fly_both(_config(vehicle, _WINDS_NED_MPS[wind]))
        return done[wind]

    return get


@pytest.fixture(params=sorted(_WINDS_NED_MPS))
def flown(request, flights) -> dict[str, np.ndarray]:
    return flights(request.param)


def test_the_manoeuvre_tilts_turns_and_moves(flown) -> None:
    assert flown["tilt"].max() > math.radians(15.0)
    assert flown["rate"].max() > 2.0
    assert flown["speed"].max() > 2.0


def test_the_air_velocity_jsbsim_sees_is_the_host_states(flown) -> None:
    """The wind trick is exact: the air velocity in body axes that B's force models see is
    A's, steady wind included (measured: < 1e-9 m/s, the rounding of the unit conversions)."""
    assert flown["dair"].max() < 1e-9


def test_at_negligible_body_rates_the_forces_are_jsbsims(flights) -> None:
    """In still air the hold does not turn the body (rates < 1e-3 rad/s): there B's loads are
    A's to rounding (measured: force 5e-13 relative, moment 1.4e-7 N m, rotor speed 1.2e-4
    rpm).  In the wind the hold already tilts and turns, so the manoeuvre's bounds apply."""
    flown = flights("still")
    hold = slice(0, _HOLD_STEPS)
    assert flown["rate"][hold].max() < 1e-3
    assert flown["df_rel"][hold].max() < 1e-6
    assert flown["dm"][hold].max() < 1e-5
    assert flown["drpm"][hold].max() < 1e-2


def test_the_gyroscopic_moment_left_out_is_a_few_mn_m(flown) -> None:
    """B holds JSBSim's body rates at zero, so the rotors' gyroscopic moment w x H is left out.
    The rotors' angular momenta cancel but for the yaw differential: over the manoeuvre the
    bound |w| |H| stays a few mN m (measured 3.9 mN m at 3.9 rad/s in still air, 4.7 mN m at
    4.5 rad/s in the wind), 0.3 % of the 1.9 N m pitch authority."""
    assert flown["gyro"].max() < 0.007


def test_in_the_manoeuvre_the_loads_agree_to_within_the_rate_terms(flown) -> None:
    """What B gives during the manoeuvre, against JSBSim's own.  Measured, still air / wind:
    force 0.068 / 0.041 N (0.37 / 0.19 % of the thrust), moment 18 / 16 mN m, rotor speed
    22 / 25 rpm (of ~4700 at hover), all at the peak body rates.  More than the gyroscopic
    moment alone: JSBSim 1.3's FGPropeller takes each rotor's inflow as AeroUVW + AeroPQR x r
    (r the rotor's lever from the CG), and B's AeroPQR is zero, so the rotors' rate damping
    is left out too (step_at's docstring).  Bounds: about 1.5x the measured figures."""
    assert flown["df_rel"].max() < 0.006
    assert flown["df"].max() < 0.1
    assert flown["dm"].max() < 0.03
    assert flown["drpm"].max() < 40.0


def test_zero_velocity_in_still_air_gives_the_hover_thrust(vehicle: AeroConfig) -> None:
    """At rest in still air, the hover duty (B's own mass, the airframe without the legs) gives
    each rotor a quarter of the weight once the rotors have spun up (~5 motor time constants
    of 0.12 s; measured: 0.06 % above)."""
    cfg = _config(vehicle, (0.0, 0.0, 0.0))
    b = Quadrotor(cfg, host_propagation=True)
    weight_n = b.params.mass_kg * G0_MPS2
    level = (1.0, 0.0, 0.0, 0.0)
    duty = b.hover_duty()
    for _ in range(round(1.5 / b.dt)):
        b.set_esc((duty,) * N_ROTORS)
        b.step_at((0.0, 0.0, 0.0), level, 2.0)
    fx, fy, fz, mx, my, mz = b.loads_frd()
    assert -fz == pytest.approx(weight_n, rel=0.01)
    assert b.rotor_thrust_n() == pytest.approx(np.full(N_ROTORS, weight_n / N_ROTORS), rel=0.01)
    assert abs(fx) < 1e-6 and abs(fy) < 1e-6
    assert max(abs(mx), abs(my), abs(mz)) < 1e-6
