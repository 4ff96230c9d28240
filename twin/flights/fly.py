"""``twin fly``: fly a scripted scenario with the whole twin in the loop and report how the legs
walked, how well the estimator tracked the body, and what the tether carried.

The run writes as it goes: ``flight.csv`` (the log rate), then ``physics.npz`` (every physics
step of the feet and the body), ``summary.json`` and the plots.  Figures per segment are taken
over its *steady* part (the reference speed and height at the segment's value for the scenario's
``settle_s``); the stance-foot figures use the same definitions and keys as ``twin legs eval``
(``legs.metrics.gait_metrics``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from legs.evaluate import run_constant_speed
from legs.metrics import gait_metrics
from twin.flights.robot import Twin
from twin.flights.scenario import Reference, reference
from twin.settings import Setup

# a hard landing of the airframe on its legs peaks at tens of times the weight; a hundred is a
# solver that has lost the state
_DIVERGED_LOAD_WEIGHTS = 100.0

LOG_COLUMNS = [
    "t_s", "segment",
    "ref_x_m", "ref_y_m", "ref_z_m", "ref_speed_mps", "ref_yaw_rad",
    "hip_x_m", "hip_y_m", "hip_z_m", "vel_x_mps", "vel_y_mps", "vel_z_mps", "yaw_rad",
    "roll_rad", "pitch_rad",
    "v_forward_true_mps", "v_forward_est_mps", "v_forward_std_mps",
    "thrust_n", "load_x_n", "load_y_n", "load_z_n", "load_n", "ground_n",
    "foot_L_x_m", "foot_L_z_m", "foot_L_speed_mps", "foot_L_contact",
    "foot_R_x_m", "foot_R_z_m", "foot_R_speed_mps", "foot_R_contact",
    "hip_L_rad", "knee_L_rad", "hip_R_rad", "knee_R_rad",
    "mocap_accepted", "mocap_rejected", "mocap_dropped", "battery_v",
]  # fmt: skip


@dataclass
class FlightRecord:
    """Every physics step of the flight (and the policy-rate estimator samples)."""

    ref: Reference
    dt_s: float
    hip_pos_m: np.ndarray  # (n, 3) world
    hip_vel_mps: np.ndarray
    yaw_rad: np.ndarray
    load_world_n: np.ndarray  # (n, 3) the legs' force on the airframe
    foot_pos_m: np.ndarray  # (n, 2, 3)
    foot_vel_mps: np.ndarray
    contact: np.ndarray  # (n, 2)
    thrust_n: np.ndarray  # (n_log,) at the log rate
    log_t_s: np.ndarray
    policy_tick: np.ndarray  # physics-step index of each policy step
    v_est_mps: np.ndarray  # forward velocity the policy read
    v_true_mps: np.ndarray  # true forward velocity at the same instant
    wall_s: float
    lost: tuple[float, str] | None  # when and why the flight ended early
    fell_behind: int  # --realtime: checks (every 0.1 s) that found the loop behind the clock


def fly(
    setup: Setup,
    *,
    seed: int,
    on_log_row: Callable[[list[float]], None] | None = None,
    on_frame: Callable[[Twin], None] | None = None,
    frame_every: int = 0,
    realtime: bool = False,
    progress: Callable[[float], None] | None = None,
) -> tuple[Twin, FlightRecord]:
    """Fly ``setup.scenario``.  ``on_log_row`` gets each log row (``LOG_COLUMNS``) as it is
    made, ``on_frame`` the twin every ``frame_every`` physics steps (video), ``progress`` the
    simulated seconds done, about ten times per simulated second.  ``realtime`` paces the loop
    to the wall clock."""
    twin = Twin(setup, seed=seed)
    dt_s = twin.dt_s
    ref = reference(setup.scenario, setup.twin.coupling.ride_height_m, dt_s)
    n = ref.n
    legs = twin.legs.legs
    idx = legs.idx
    sd = legs.data.sensordata
    hip_pos = np.zeros((n, 3))
    hip_vel = np.zeros((n, 3))
    yaw = np.zeros(n)
    load = np.zeros((n, 3))
    sens = np.zeros((n, legs.model.nsensordata))
    log_every = setup.ticks(setup.twin.rates.log_hz, "rates.log_hz")
    n_log = (n + log_every - 1) // log_every
    thrust = np.zeros(n_log)
    log_t = np.zeros(n_log)
    pol_ticks, v_est, v_true = [], [], []
    progress_every = max(1, round(0.1 / dt_s))
    fell_behind = 0
    lost: tuple[float, str] | None = None
    wall0 = time.perf_counter()
    step = twin.step
    for k in range(n):
        rec = step(ref.position_m[k], ref.velocity_mps[k], ref.yaw_rad[k], stand=ref.stand[k])
        sens[k] = sd  # computed by mj_step from the state the step started from
        hip_pos[k] = rec.hip_pos_m
        hip_vel[k] = rec.hip_vel_mps
        yaw[k] = rec.yaw_rad
        load[k] = rec.load_world_n
        if k % twin.policy_ticks == 0:
            pol_ticks.append(k)
            v_est.append(twin.v_forward_est)
            c, s = np.cos(rec.yaw_rad), np.sin(rec.yaw_rad)
            v_true.append(rec.cg_vel_mps[0] * c + rec.cg_vel_mps[1] * s)
        if k % log_every == 0:
            why = lost_reason(twin, rec)
            if why is not None:
                # keep the flight up to the last good log row: what follows is the crash
                n = max(0, k - log_every)
                lost = (n * dt_s, why)
                break
            i = k // log_every
            thrust[i] = float(twin.quad.rotor_thrust_n().sum())
            log_t[i] = k * dt_s
            if on_log_row is not None:
                on_log_row(_log_row(twin, ref, k, rec, sens[k], idx, thrust[i]))
        if frame_every and k % frame_every == 0 and on_frame is not None:
            on_frame(twin)
        if k % progress_every == 0:
            if progress is not None:
                progress(k * dt_s)
            if realtime:
                ahead = k * dt_s - (time.perf_counter() - wall0)
                if ahead > 0:
                    time.sleep(ahead)
                elif ahead < -dt_s * progress_every:
                    fell_behind += 1
    wall_s = time.perf_counter() - wall0
    if lost is not None:  # keep what was flown
        ref = ref.head(n)
        hip_pos, hip_vel, yaw, load, sens = hip_pos[:n], hip_vel[:n], yaw[:n], load[:n], sens[:n]
        keep = (n + log_every - 1) // log_every
        thrust, log_t = thrust[:keep], log_t[:keep]
        cut = [i for i, t in enumerate(pol_ticks) if t < n]
        pol_ticks, v_est, v_true = pol_ticks[: len(cut)], v_est[: len(cut)], v_true[: len(cut)]
    record = FlightRecord(
        ref=ref,
        dt_s=dt_s,
        hip_pos_m=hip_pos,
        hip_vel_mps=hip_vel,
        yaw_rad=yaw,
        load_world_n=load,
        foot_pos_m=sens[:, idx.s_foot_pos].reshape(n, 2, 3),
        foot_vel_mps=sens[:, idx.s_foot_vel].reshape(n, 2, 3),
        contact=sens[:, idx.s_touch] > 0.0,
        thrust_n=thrust,
        log_t_s=log_t,
        policy_tick=np.array(pol_ticks),
        v_est_mps=np.array(v_est),
        v_true_mps=np.array(v_true),
        wall_s=wall_s,
        lost=lost,
        fell_behind=fell_behind,
    )
    return twin, record


def lost_reason(twin: Twin, rec) -> str | None:
    """Why the flight cannot go on, or None: the state is no longer finite, or the airframe has
    turned over or come down on the ground."""
    r = twin.quad.fast_readings()
    if not (np.isfinite(r).all() and np.isfinite(rec.load_world_n).all()):
        return "the simulation diverged (non-finite state)"
    if np.linalg.norm(rec.load_world_n) > _DIVERGED_LOAD_WEIGHTS * twin.weight_n():
        return "the simulation diverged (tether load beyond any impact)"
    if np.cos(r[6]) * np.cos(r[7]) < 0.0:
        return "the airframe turned over"
    if rec.cg_pos_m[2] < twin.lever_m:
        return "the airframe came down on the ground"
    return None


def _log_row(twin: Twin, ref: Reference, k: int, rec, sens_row, idx, thrust_n: float) -> list:
    r = twin.quad.fast_readings()
    c, s = np.cos(rec.yaw_rad), np.sin(rec.yaw_rad)
    v_true = rec.cg_vel_mps[0] * c + rec.cg_vel_mps[1] * s
    est = twin.estimator
    fp = sens_row[idx.s_foot_pos].reshape(2, 3)
    fv = np.linalg.norm(sens_row[idx.s_foot_vel].reshape(2, 3), axis=1)
    touch = sens_row[idx.s_touch] > 0.0
    row = [
        k * twin.dt_s,
        int(ref.segment[k]),
        *ref.position_m[k],
        ref.speed_mps[k],
        ref.yaw_rad[k],
        *rec.hip_pos_m,
        *rec.hip_vel_mps,
        rec.yaw_rad,
        r[6],
        r[7],
        v_true,
        twin.v_forward_est,
        twin.v_forward_std,
        thrust_n,
        *rec.load_world_n,
        float(np.linalg.norm(rec.load_world_n)),
        twin.ground_force_n(),
    ]
    for f in range(2):
        row += [fp[f, 0], fp[f, 2], fv[f], int(touch[f])]
    row += list(sens_row[idx.s_joint_pos])
    row += [est.accepted, est.rejected_outliers, est.dropped, r[12]]
    return [float(v) for v in row]


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def _figures(rec: FlightRecord, mask: np.ndarray, trim_s: float) -> dict[str, Any]:
    """Gait, estimator, tracking and load figures over the physics steps in ``mask``."""
    out: dict[str, Any] = gait_metrics(
        rec.contact[mask],
        rec.foot_pos_m[mask],
        rec.foot_vel_mps[mask],
        rec.dt_s,
        midstance_trim_s=trim_s,
    )
    pmask = mask[rec.policy_tick]
    err = rec.v_est_mps[pmask] - rec.v_true_mps[pmask]
    out["velocity_rmse_mps"] = _rms(err)
    out["velocity_bias_mps"] = float(err.mean()) if len(err) else float("nan")
    out["velocity_max_error_mps"] = float(np.abs(err).max()) if len(err) else float("nan")
    track = np.linalg.norm(rec.hip_pos_m[mask] - rec.ref.position_m[mask], axis=1)
    out["tracking_error_m"] = _rms(track)
    out["tracking_error_max_m"] = float(track.max()) if len(track) else float("nan")
    loads = np.linalg.norm(rec.load_world_n[mask], axis=1)
    out["peak_tether_load_n"] = float(loads.max()) if len(loads) else float("nan")
    out["mean_tether_load_n"] = float(loads.mean()) if len(loads) else float("nan")
    out["window_s"] = float(mask.sum() * rec.dt_s)
    return out


def summarise(
    setup: Setup, twin: Twin, rec: FlightRecord, *, seed: int, compare: bool = True
) -> dict[str, Any]:
    """The flight's ``summary.json``: whole flight, each segment, the estimator, the end state,
    and (``compare``) the same policy's ``twin legs eval`` figures at each walking speed."""
    ref = rec.ref
    trim = setup.legs.eval.midstance_trim_s
    segments = []
    legs_eval: dict[float, dict[str, float]] = {}
    for i, seg in enumerate(setup.scenario.segments):
        in_seg = ref.segment == i
        if not in_seg.any():
            continue  # not reached: the flight ended early
        steady = in_seg & ref.steady
        row: dict[str, Any] = {
            "name": seg.name,
            "speed_mps": seg.speed_mps,
            "legs": seg.legs,
            "start_s": float(np.flatnonzero(in_seg)[0] * rec.dt_s),
            "end_s": float((np.flatnonzero(in_seg)[-1] + 1) * rec.dt_s),
        }
        row |= _figures(rec, steady, trim)
        if compare and seg.legs == "policy" and seg.speed_mps > 0 and seg.yaw_rate_dps == 0:
            v = seg.speed_mps
            if v not in legs_eval:
                r = run_constant_speed(twin.policy, setup.legs, v, seed)
                legs_eval[v] = gait_metrics(
                    r.contact, r.foot_pos_m, r.foot_vel_mps, rec.dt_s, midstance_trim_s=trim
                )
            row["legs_eval"] = legs_eval[v]  # the same keys, for the same policy
        segments.append(row)
    walking = ~ref.stand
    flight = _figures(rec, walking, trim)
    est = twin.estimator
    end_n = max(1, round(0.5 / rec.dt_s))  # the last half second
    sim_s = ref.n * rec.dt_s
    load = np.linalg.norm(rec.load_world_n, axis=1)
    both_down_frac = float(rec.contact[-end_n:].all(axis=1).mean()) if ref.n else 0.0
    both_down = both_down_frac == 1.0
    summary: dict[str, Any] = {
        "scenario": setup.scenario.name,
        "seed": seed,
        "policy": str(setup.policy_path),
        "sim_s": sim_s,
        "wall_s": rec.wall_s,
        "realtime_factor": sim_s / rec.wall_s,
        "physics_steps": ref.n,
        "fell_behind": rec.fell_behind,
        "completed": rec.lost is None,
        "lost_at_s": rec.lost[0] if rec.lost else None,
        "lost_reason": rec.lost[1] if rec.lost else None,
        "peak_tether_load_n": float(load.max()),
        "weight_n": twin.weight_n(),
        "flight": flight,
        "segments": segments,
        "estimator": {
            "model": setup.estimation.estimator.model,
            "frames_accepted": est.accepted,
            "outliers_rejected": est.rejected_outliers,
            "frames_dropped": est.dropped,
            "velocity_rmse_mps": _rms(rec.v_est_mps - rec.v_true_mps),
        },
        "end": {
            "both_feet_down": both_down,  # over the whole last half second
            "both_feet_down_frac": both_down_frac,
            "hip_height_m": float(rec.hip_pos_m[-1, 2]),
            "position_error_m": float(np.linalg.norm(rec.hip_pos_m[-1] - ref.position_m[-1])),
            "ground_share": float(1.0 - rec.thrust_n[-1] / twin.weight_n()),
        },
    }
    bar = setup.twin.bars.velocity_rmse_mps
    summary["bars"] = {
        "the flight completed": rec.lost is None,
        f"velocity_rmse_mps <= {bar:g}": summary["estimator"]["velocity_rmse_mps"] <= bar,
        "both feet down at the end": both_down and rec.lost is None,
    }
    return summary
