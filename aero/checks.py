"""The checks a drone engineer runs on the model and its controller (issue 3), as functions
that return figures and time series; ``twin aero check`` prints, plots and judges them.

Metric functions are pure (arrays in, numbers out) so that they work on recorded flights too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from aero.config import AeroConfig, CheckConfig, PublishedConfig
from aero.controller import FlightController, Mode, Setpoint
from aero.frames import quat_roll
from aero.quadrotor import FT_M, G0_MPS2, LBF_N, N_ROTORS, Quadrotor
from aero.readings import Readings

# Pass bars, issue 3 ("With the default gains the checks must show ...").
BAR_HOVER_THRUST_TOL = 0.05  # per-rotor thrust within 5% of weight / 4
BAR_TW_MIN, BAR_TW_MAX = 2.0, 3.5  # thrust-to-weight at 1280 g
BAR_ATT_RISE_S = 0.2
BAR_ATT_OVERSHOOT_PCT = 15.0
BAR_VEL_SETTLE_S = 2.5  # settled within 5%
BAR_LOAD_PEAK_M = 0.10
BAR_LOAD_STEADY_M = 0.02
SETTLE_BAND = 0.05  # issue 3: "settled within 5%"
# Bars of issue 12 (against the published figures, configs/aero.yaml check.published)
BAR_TOP_SPEED_TOL = 0.10  # top speed at the tilt limit within 10 % of the published one
BAR_VERTICAL_SPEED_TOL = 0.05  # climb and descent held within 5 % of the published limits

# Manoeuvre timings (choices: long enough for the slowest loop, position, to settle)
LEAD_IN_S = 0.5  # steady hover before a step
HOVER_S = 3.0  # hover check; the last second is averaged
ATTITUDE_S = 2.0
VELOCITY_HOLD_S = 4.0  # at 1 m/s before stepping back to 0
VELOCITY_S = 8.5
LOAD_ON_AT_S, LOAD_ON_FOR_S, LOAD_S = 1.0, 4.0, 9.0
STEADY_WINDOW_S = 0.5  # "steady" = mean over the last half second of a phase
FORWARD_S, FORWARD_AVERAGE_S = 6.0, 2.0
GUST_AFTER_S = 6.0  # flown after the gust has ended, for the recovery
TOP_SPEED_S = 16.0  # from hover to steady top speed (the speed is steady to 0.01 m/s after ~12 s)
TOP_SPEED_SETPOINT_MPS = (
    30.0  # far beyond the top speed (LimitsConfig's ceiling), so the tilt limit binds
)
VERTICAL_S = 6.0  # climb or descent at the limit; the last 2 s are averaged
VERTICAL_START_M = (
    30.0  # start height for climb and descent: 18 m of descent stay clear of the ground
)
DESCENT_THRUST_S = (
    1.5  # axial flow held on a thrust stand until the rotors settle (~20 time constants)
)
MOTOR_STEP = 0.05  # duty step for the motor time constant (as tests/aero/test_rotors.py)
MOTOR_STEP_S = 1.5

Series = dict[str, list[float]]


# -- metrics (pure) -------------------------------------------------------------------------
def step_metrics(
    t: ArrayLike, y: ArrayLike, t_step: float, y0: float, y1: float, band: float = SETTLE_BAND
) -> dict[str, float]:
    """Rise time (10-90%), overshoot (% of the step) and settling time (last entry into
    +-band of the step around ``y1``) of a step from ``y0`` to ``y1`` at ``t_step``."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    sel = t >= t_step
    t, y = t[sel] - t_step, y[sel]
    span = y1 - y0
    frac = (y - y0) / span
    i10 = np.flatnonzero(frac >= 0.1)
    i90 = np.flatnonzero(frac >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if len(i10) and len(i90) else math.inf
    overshoot = max(0.0, float(np.max(frac) - 1.0) * 100.0)
    outside = np.flatnonzero(np.abs(frac - 1.0) > band)
    if len(outside) == 0:
        settle = 0.0
    elif outside[-1] == len(t) - 1:
        settle = math.inf
    else:
        settle = float(t[outside[-1] + 1])
    return {"rise_time_s": rise, "overshoot_pct": overshoot, "settling_time_s": settle}


def recovery_time(t: ArrayLike, deviation: ArrayLike, t_start: float, band: float) -> float:
    """Time from ``t_start`` until ``deviation`` is back inside ``band`` for good."""
    t = np.asarray(t, dtype=float)
    d = np.asarray(deviation, dtype=float)
    outside = np.flatnonzero((np.abs(d) > band) & (t >= t_start))
    if len(outside) == 0:
        return 0.0
    if outside[-1] == len(t) - 1:
        return math.inf
    return float(t[outside[-1] + 1] - t_start)


# -- running a manoeuvre --------------------------------------------------------------------
@dataclass
class Flight:
    """A vehicle and its controller, flown step by step with a setpoint schedule."""

    quad: Quadrotor
    fc: FlightController
    log_every: int  # physics steps per log row (config: physics_rate_hz / log_rate_hz)
    series: Series = field(default_factory=dict)

    @classmethod
    def start(cls, config: AeroConfig) -> Flight:
        quad = Quadrotor(config)
        fc = FlightController(config.controller, quad.params, quad.dt)
        fc.arm(quad.fast_readings())
        return cls(quad, fc, config.log_every)

    def fly(
        self,
        duration_s: float,
        setpoint: Callable[[float], Setpoint] | Setpoint,
        on_step: Callable[[float], None] | None = None,
    ) -> None:
        """Fly for ``duration_s`` with a setpoint (or a function of time giving one)."""
        q, fc = self.quad, self.fc
        steps = round(duration_s / q.dt)
        for k in range(steps):
            t = q.time_s
            if on_step is not None:
                on_step(t)
            sp = setpoint(t) if callable(setpoint) else setpoint
            r = q.fast_readings()
            q.set_esc(fc.update(r, sp))
            q.step()
            if k % self.log_every == 0:
                self._log(t, r, q)

    def _log(self, t: float, readings: tuple[float, ...], q: Quadrotor) -> None:
        s = self.series
        r = Readings(readings)
        north, east, down = r.position_ned_m
        vn, ve, vd = r.velocity_ned_mps
        roll, pitch, yaw = r.euler_rad
        p, q_rate, r_rate = r.rates_frd_radps
        row = {
            "t": t,
            "north": north,
            "east": east,
            "down": down,
            "vn": vn,
            "ve": ve,
            "vd": vd,
            "roll": roll,
            "pitch": pitch,
            "yaw": yaw,
            "p": p,
            "q": q_rate,
            "r": r_rate,
            "v_batt": r.battery_v,
            "power_w": q.battery_power_w(),
            "roll_sp": quat_roll(self.fc.last_attitude_sp),
            "thrust_n": self.fc.last_thrust_n,
        }
        for k, v in row.items():
            s.setdefault(k, []).append(v)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.series.items()}


def _with_payload(config: AeroConfig, mass_kg: float) -> AeroConfig:
    """The config with a payload of ``mass_kg`` carried as a point mass (the checks' masses)."""
    return config.model_copy(
        update={
            "payload": config.payload.model_copy(update={"mass_kg": mass_kg, "point_mass": True})
        }
    )


def hover_masses(config: AeroConfig) -> tuple[float, float]:
    """The two hover masses: the airframe alone (Mass.xml) and with the configured payload."""
    airframe = Quadrotor(_with_payload(config, 0.0)).params.airframe_mass_kg
    return airframe, airframe + config.payload.mass_kg


# -- the checks -----------------------------------------------------------------------------
def hover(config: AeroConfig, mass_kg: float, duration_s: float = HOVER_S) -> dict[str, Any]:
    """Hold position at a total mass; average the last second.  Also the figures derived from
    the propulsion data alone (static propeller table, motor and battery equations)."""
    fl = Flight.start(config)
    payload = mass_kg - fl.quad.params.airframe_mass_kg
    if payload < 0.0:
        raise ValueError(f"hover mass {mass_kg} kg is below the airframe's")
    fl = Flight.start(_with_payload(config, payload))
    q = fl.quad
    sp = Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold)
    fl.fly(duration_s - 1.0, sp)
    n = round(1.0 / q.dt)
    duty = rpm = thrust = power = loss = 0.0
    r_b = q.battery_resistance_ohm()
    for _ in range(n):
        r = q.fast_readings()
        d = fl.fc.update(r, sp)
        q.set_esc(d)
        q.step()
        battery = Readings(r)
        power += battery.battery_v * battery.battery_a
        loss += r_b * battery.battery_a * battery.battery_a
        duty += sum(d) / N_ROTORS
        rpm += float(np.mean(q.rotor_speed_rpm()))
        thrust += float(np.mean(q.rotor_thrust_n()))
    p = q.params
    w4 = p.mass_kg * G0_MPS2 / N_ROTORS
    return {
        "mass_kg": round(p.mass_kg, 4),
        "throttle": duty / n,
        "rotor_speed_rpm": rpm / n,
        "thrust_per_rotor_n": thrust / n,
        "weight_per_rotor_n": w4,
        "power_w": power / n,
        # hover to empty: the pack's energy over the power drawn from its cells (terminal
        # power plus the pack's own I^2 R)
        "flight_time_min": q.battery_energy_wh() / ((power + loss) / n) * 60.0,
        "flight_time_basis": (
            f"hover at SOC {config.battery.initial_soc:g}, full pack to empty "
            f"({q.battery_energy_wh():.1f} Wh at the open-circuit voltage), no reserve"
        ),
        "expected": {
            "throttle": q.hover_duty(),
            "rotor_speed_rpm": math.sqrt(w4 / p.k_thrust) * 60.0 / (2.0 * math.pi),
            "thrust_per_rotor_n": w4,
        },
    }


def _full_throttle(config: AeroConfig, hold_s: float) -> dict[str, float]:
    """Full duty on all rotors with the airframe alone held down (a thrust stand)."""
    q = Quadrotor(_with_payload(config, 0.0))
    q.hold_down(True)
    q.set_esc((1.0,) * N_ROTORS)
    for _ in range(round(hold_s / q.dt)):
        q.step()
    thrust = float(np.sum(q.rotor_thrust_n()))
    weight = q.params.mass_kg * G0_MPS2
    # the same ceiling the mixer uses: static C_T, the motor equation at duty 1 on the pack's
    # open-circuit voltage less its sag (VehicleParams.max_rotor_thrust_n)
    expected = N_ROTORS * q.params.max_rotor_thrust_n(q.battery_ocv_v())
    return {
        "thrust_to_weight": thrust / weight,
        "max_thrust_per_rotor_n": thrust / N_ROTORS,
        "expected_thrust_to_weight": expected / weight,
    }


def thrust_to_weight(config: AeroConfig, hold_s: float = 1.0) -> dict[str, Any]:
    """Full throttle on a thrust stand, airframe alone (1280 g), at the configured state of
    charge (the bar figure) and on a full pack: the pack's sag sets the ceiling."""
    at_soc = _full_throttle(config, hold_s)
    full = _full_throttle(
        config.model_copy(
            update={"battery": config.battery.model_copy(update={"initial_soc": 1.0})}
        ),
        hold_s,
    )
    return {
        **at_soc,
        "soc": config.battery.initial_soc,
        "thrust_to_weight_full_soc": full["thrust_to_weight"],
        "max_thrust_per_rotor_full_soc_n": full["max_thrust_per_rotor_n"],
        "expected_source": (
            "consistency check, not a validation: the motor and battery equations the model "
            "integrates, solved in closed form; the pack resistance (17 mOhm/cell, Battery.xml) "
            "was chosen so that full duty at SOC 0.5 gives the E305's rated 850 g per rotor, "
            "so this thrust-to-weight is calibrated in"
        ),
    }


def attitude_step(config: AeroConfig, step_deg: float) -> tuple[dict[str, Any], Series]:
    """Roll step in attitude mode, hover thrust tilt-compensated."""
    fl = Flight.start(config)
    fl.log_every = 1
    t0 = fl.quad.time_s + LEAD_IN_S
    step = math.radians(step_deg)

    def sp(t: float) -> Setpoint:
        return Setpoint(Mode.ATTITUDE, roll_rad=step if t >= t0 else 0.0)

    fl.fly(ATTITUDE_S, sp)
    a = fl.arrays()
    m = step_metrics(a["t"], a["roll"], t0, 0.0, step)
    m["step_deg"] = step_deg
    return m, fl.series


def velocity_step(config: AeroConfig, step_mps: float) -> tuple[dict[str, Any], Series]:
    """0 -> v -> 0 along north in velocity mode; the worse of the two steps is reported."""
    fl = Flight.start(config)
    t_up = fl.quad.time_s + LEAD_IN_S
    t_down = t_up + VELOCITY_HOLD_S

    def sp(t: float) -> Setpoint:
        v = step_mps if t_up <= t < t_down else 0.0
        return Setpoint(Mode.VELOCITY, velocity_ned_mps=(v, 0.0, 0.0))

    fl.fly(VELOCITY_S, sp)
    a = fl.arrays()
    up_sel = a["t"] < t_down
    up = step_metrics(a["t"][up_sel], a["vn"][up_sel], t_up, 0.0, step_mps)
    down = step_metrics(a["t"], a["vn"], t_down, step_mps, 0.0)
    worst = {k: max(up[k], down[k]) for k in up}
    worst["max_tilt_deg"] = float(np.degrees(np.max(np.abs(a["pitch"]))))
    worst["up"] = up
    worst["down"] = down
    return worst, fl.series


def load_step(config: AeroConfig, load_n: float) -> tuple[dict[str, Any], Series]:
    """Position hold while a downward load at the attachment point is switched on, then off."""
    fl = Flight.start(config)
    q = fl.quad
    z0 = fl.fc.position_hold[2]
    t_on = q.time_s + LOAD_ON_AT_S
    t_off = t_on + LOAD_ON_FOR_S
    hold = Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold)

    def on_step(t: float) -> None:
        q.set_external_load((0.0, 0.0, load_n if t_on <= t < t_off else 0.0), (0.0, 0.0, 0.0))

    fl.fly(LOAD_S, hold, on_step)
    a = fl.arrays()
    err = a["down"] - z0
    after = a["t"] >= t_on
    steady_on = (a["t"] >= t_off - STEADY_WINDOW_S) & (a["t"] < t_off)
    steady_off = a["t"] >= a["t"][-1] - STEADY_WINDOW_S
    return {
        "peak_height_error_m": float(np.max(np.abs(err[after]))),
        "steady_height_error_m": float(
            max(np.mean(np.abs(err[steady_on])), np.mean(np.abs(err[steady_off])))
        ),
        "load_n": load_n,
    }, fl.series


def forward_flight(
    config: AeroConfig, speeds: Iterable[float], duration_s: float = FORWARD_S
) -> tuple[list[dict[str, Any]], dict[str, Series]]:
    """Track a setpoint moving north at each speed at constant height; average the last 2 s."""
    results, series = [], {}
    for v in speeds:
        fl = Flight.start(config)
        x0, y0, z0 = fl.fc.position_hold
        t0 = fl.quad.time_s

        def sp(
            t: float, v: float = v, x0: float = x0, y0: float = y0, z0: float = z0, t0: float = t0
        ) -> Setpoint:
            return Setpoint(
                Mode.POSITION,
                position_ned_m=(x0 + v * (t - t0), y0, z0),
                velocity_ned_mps=(v, 0.0, 0.0),
            )

        fl.fly(duration_s, sp)
        a = fl.arrays()
        last = a["t"] >= a["t"][-1] - FORWARD_AVERAGE_S
        results.append(
            {
                "speed_mps": v,
                "pitch_deg": float(np.degrees(np.mean(a["pitch"][last]))),
                "height_error_m": float(np.max(np.abs(a["down"][last] - z0))),
                "power_w": float(np.mean(a["power_w"][last])),
                "measured_speed_mps": float(np.mean(a["vn"][last])),
            }
        )
        series[f"{v:g}"] = fl.series
    return results, series


def gust(config: AeroConfig, check: CheckConfig) -> tuple[dict[str, Any], Series]:
    """A 1-cosine gust from the side (blowing east, across the nose) during position hold."""
    fl = Flight.start(config)
    q = fl.quad
    x0, y0, _ = fl.fc.position_hold
    t_g = q.time_s + LEAD_IN_S
    started = [False]

    def on_step(t: float) -> None:
        if not started[0] and t >= t_g:
            q.start_gust(
                (0.0, check.gust_speed_mps, 0.0),
                check.gust_rise_s,
                check.gust_hold_s,
                check.gust_rise_s,
            )
            started[0] = True

    hold = Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold)
    fl.fly(LEAD_IN_S + 2 * check.gust_rise_s + check.gust_hold_s + GUST_AFTER_S, hold, on_step)
    a = fl.arrays()
    dev = np.hypot(a["north"] - x0, a["east"] - y0)
    t_end = t_g + 2 * check.gust_rise_s + check.gust_hold_s
    band = check.recovery_band_m
    return {
        "max_deviation_m": float(np.max(dev)),
        "recovery_time_s": recovery_time(a["t"], dev, t_g, band),
        "recovery_after_gust_s": recovery_time(a["t"], dev, t_end, band),
        "recovery_measured": (
            f"recovery_time_s from the start of the gust, recovery_after_gust_s from its end "
            f"(after {2 * check.gust_rise_s + check.gust_hold_s:g} s), until back within "
            f"{band:g} m of the hold point for good"
        ),
        "gust_speed_mps": check.gust_speed_mps,
    }, fl.series


# -- against the published figures (issue 12) ------------------------------------------------
def _with_limits(config: AeroConfig, **limits: float) -> AeroConfig:
    lim = config.controller.limits.model_copy(update=limits)
    return config.model_copy(
        update={"controller": config.controller.model_copy(update={"limits": lim})}
    )


def top_speed(config: AeroConfig, duration_s: float = TOP_SPEED_S) -> tuple[dict[str, Any], Series]:
    """Full speed north at the tilt limit, the airframe alone (the published figure's vehicle):
    velocity mode with a setpoint far beyond reach and the acceleration limit opened, so that the
    configured tilt limit is what binds (the controller caps the horizontal acceleration at
    tan(tilt limit) g), height held.  The speed is the mean of the last 2 s."""
    cfg = _with_limits(_with_payload(config, 0.0), max_accel_xy_mps2=TOP_SPEED_SETPOINT_MPS)
    fl = Flight.start(cfg)
    q = fl.quad
    fl.fly(duration_s, Setpoint(Mode.VELOCITY, velocity_ned_mps=(TOP_SPEED_SETPOINT_MPS, 0.0, 0.0)))
    a = fl.arrays()
    last = a["t"] >= a["t"][-1] - FORWARD_AVERAGE_S
    f = q.fdm
    rotor_n = -f["quad/aero/rotor-drag-x-lbs"] * LBF_N
    body_x_n = -f["quad/aero/fx-body-lbs"] * LBF_N - rotor_n
    duty = [f[f"fcs/esc-duty-norm[{i}]"] for i in range(N_ROTORS)]
    t_last, v_last = a["t"][last], a["vn"][last]
    return {
        "top_speed_mps": float(np.mean(v_last)),
        # still accelerating? the slope of the speed over the averaging window
        "accel_at_end_mps2": float(np.polyfit(t_last, v_last, 1)[0]),
        "tilt_deg": float(np.degrees(-np.mean(a["pitch"][last]))),
        "tilt_limit_deg": config.controller.limits.max_tilt_deg,
        "height_error_m": float(np.max(np.abs(a["down"][last] - a["down"][0]))),
        "power_w": float(np.mean(a["power_w"][last])),
        "max_duty": max(duty),
        "advance_ratio": f["propulsion/engine[0]/advance-ratio"],
        # body x: the drag along the body's x axis, rotors' and shell's (Aero.xml)
        "rotor_drag_x_n": rotor_n,
        "body_drag_x_n": body_x_n,
        "rotor_drag_share": rotor_n / (rotor_n + body_x_n),
        "mass_kg": q.params.mass_kg,
    }, fl.series


def vertical_speed(config: AeroConfig, climb_mps: float, descent_mps: float) -> dict[str, Any]:
    """Climb, then (from a fresh hover) descent, at the given speeds in velocity mode, the
    airframe alone, from VERTICAL_START_M up; the steady speed is the mean of the last 2 s."""
    cfg = _with_payload(config, 0.0)
    cfg = cfg.model_copy(
        update={"start": cfg.start.model_copy(update={"height_m": VERTICAL_START_M})}
    )
    out: dict[str, Any] = {}
    for name, vd in (("climb", -climb_mps), ("descent", descent_mps)):
        fl = Flight.start(cfg)
        fl.fly(VERTICAL_S, Setpoint(Mode.VELOCITY, velocity_ned_mps=(0.0, 0.0, vd)))
        a = fl.arrays()
        last = a["t"] >= a["t"][-1] - FORWARD_AVERAGE_S
        f = fl.quad.fdm
        out[name] = {
            "setpoint_mps": abs(vd),
            "speed_mps": float(abs(np.mean(a["vd"][last]))),
            "thrust_per_rotor_n": float(np.mean(fl.quad.rotor_thrust_n())),
            "weight_per_rotor_n": fl.quad.params.mass_kg * G0_MPS2 / N_ROTORS,
            "max_duty": max(f[f"fcs/esc-duty-norm[{i}]"] for i in range(N_ROTORS)),
            "advance_ratio": f["propulsion/engine[0]/advance-ratio"],
            "power_w": float(np.mean(a["power_w"][last])),
        }
    return out


def _stand_thrust_n(config: AeroConfig, v_down_mps: float, host: bool) -> tuple[float, float]:
    """Total rotor thrust (N) and rotor 0's thrust coefficient at the airframe's hover duty
    with a steady axial flow: the body moving down at ``v_down_mps`` (host propagation,
    ``step_at``) or, in JSBSim's own propagation, held on a stand in air blowing up past it."""
    q = Quadrotor(_with_payload(config, 0.0), host_propagation=host)
    q.set_esc([q.hover_duty()] * N_ROTORS)
    if not host:
        q.hold_down(True)
        q.fdm["atmosphere/wind-down-fps"] = -v_down_mps / FT_M
    level = (1.0, 0.0, 0.0, 0.0)
    for _ in range(round(DESCENT_THRUST_S / q.dt)):
        if host:
            q.step_at((0.0, 0.0, v_down_mps), level, config.start.height_m)
        else:
            q.step()
    return float(np.sum(q.rotor_thrust_n())), q.fdm["propulsion/engine[0]/thrust-coefficient"]


def descent_thrust(config: AeroConfig, descent_mps: float, climb_mps: float) -> dict[str, Any]:
    """A descending rotor gains thrust: at the hover duty, the thrust in steady axial descent at
    ``descent_mps`` and in climb at ``climb_mps``, over the hover thrust, in JSBSim's own
    propagation and in the host's (the plant's), which must agree."""
    out: dict[str, Any] = {"descent_mps": descent_mps, "climb_mps": climb_mps}
    for mode, host in (("jsbsim", False), ("host", True)):
        hover, ct_h = _stand_thrust_n(config, 0.0, host)
        down, ct_d = _stand_thrust_n(config, descent_mps, host)
        up, ct_u = _stand_thrust_n(config, -climb_mps, host)
        out[mode] = {
            "hover_thrust_n": hover,
            "descent_thrust_ratio": down / hover,
            "climb_thrust_ratio": up / hover,
            "descent_ct_ratio": ct_d / ct_h,
            "climb_ct_ratio": ct_u / ct_h,
        }
    return out


def motor_time_constant(config: AeroConfig) -> dict[str, float]:
    """63 % time of rotor 0's speed after a duty step of MOTOR_STEP from hover on a thrust stand,
    airframe alone: differential (rotors 0, 1 up, 2, 3 down: the pack current holds) and
    collective (all up: the shared pack sags too).  FGPropeller integrates the rotor speed with
    the propeller's and bell's inertia against the motor's and the propeller's torques, so this
    is the model's figure, not a parameter (aero/models/README.md, "Motor time constant")."""
    out = {}
    for name, pattern in (("differential_s", (1, 1, -1, -1)), ("collective_s", (1, 1, 1, 1))):
        q = Quadrotor(_with_payload(config, 0.0))
        q.hold_down(True)
        d = q.hover_duty()
        w0 = q.rotor_speed_rpm()[0]
        q.set_esc([d + MOTOR_STEP * k for k in pattern])
        speeds = []
        for _ in range(round(MOTOR_STEP_S / q.dt)):
            q.step()
            speeds.append(q.rotor_speed_rpm()[0])
        frac = (np.array(speeds) - w0) / (speeds[-1] - w0)
        out[name] = float((np.argmax(frac >= 1.0 - math.exp(-1.0)) + 1) * q.dt)
    return out


def published_table(
    pub: PublishedConfig,
    airframe_mass_kg: float,
    top: dict[str, Any],
    vertical: dict[str, Any],
    hover_airframe: dict[str, Any],
    max_thrust_per_rotor_n: float,
    motor: dict[str, float],
) -> list[dict[str, Any]]:
    """The model's figures next to the published ones (pure): one row each, with the ratio
    model / published and what the model figure is (measured in flight, or calibrated in)."""
    rows = [
        ("mass_kg", pub.mass_kg, airframe_mass_kg, "model input (Mass.xml)"),
        (
            "top_speed_mps",
            pub.top_speed_mps,
            top["top_speed_mps"],
            "flown; body Cd calibrated to it",
        ),
        ("tilt_at_top_speed_deg", pub.tilt_at_top_speed_deg, top["tilt_deg"], "flown"),
        ("climb_mps", pub.climb_mps, vertical["climb"]["speed_mps"], "flown at the limit"),
        ("descent_mps", pub.descent_mps, vertical["descent"]["speed_mps"], "flown at the limit"),
        (
            "hover_time_min",
            pub.hover_time_min,
            hover_airframe["flight_time_min"],
            "hover power, full pack to empty; not tuned",
        ),
        (
            "max_thrust_per_rotor_kg",
            pub.max_thrust_per_rotor_kg,
            max_thrust_per_rotor_n / G0_MPS2,
            "thrust stand at SOC 0.5; calibrated in (pack resistance)",
        ),
        (
            "motor_time_constant_s",
            pub.motor_time_constant_s,
            motor["differential_s"],
            "thrust stand, differential step; emerges from inertia and resistance",
        ),
    ]
    return [
        {"figure": k, "published": p, "model": m, "ratio": m / p, "model_is": note}
        for k, p, m, note in rows
    ]
