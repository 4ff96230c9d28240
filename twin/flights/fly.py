"""``twin fly``: fly a scripted scenario with the whole twin in the loop and report how the legs
walked, how well the estimator tracked the body, and what the tether carried.

The run writes as it goes: ``flight.csv`` (the log rate), then ``physics.npz`` (every tick of
the robot, ``rates.autopilot_hz``, of the feet and the body), ``summary.json`` and the plots.
Figures per segment are taken over its *steady* part (the reference speed and height at the
segment's value for the scenario's ``settle_s``); the stance-foot figures use the same
definitions and keys as ``twin legs eval`` (``legs.metrics.gait_metrics``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero.frames import quat_to_euler, rotate
from aero.readings import forward_speed
from legs.evaluate import run_constant_speed
from legs.metrics import gait_metrics
from twin.clock import Pacer
from twin.cosim.plant import PlantState
from twin.onboard.consistency import (
    chi2_mean_interval,
    effective_samples,
    gated_chi2_mean_interval,
    lag_s,
    nees,
)
from twin.robot import Robot
from twin.scenario import Reference
from twin.settings import Setup

# a hard landing of the airframe on its legs peaks at tens of times the weight; a hundred is a
# solver that has lost the state
_DIVERGED_LOAD_WEIGHTS = 100.0
# the flight ends standing (issue 8): both feet down this share of its last second
_END_WINDOW_S = 1.0
_END_BOTH_DOWN_FRAC = 0.95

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
    foot_force_n: np.ndarray  # (n, 2) the ground's normal force on each foot
    thrust_n: np.ndarray  # (n,) the rotors' thrust along the body axis (JSBSim's)
    log_t_s: np.ndarray  # (n,) the time of each of those
    policy_tick: np.ndarray  # physics-step index of each policy step
    v_est_mps: np.ndarray  # forward velocity the policy read
    v_true_mps: np.ndarray  # true forward velocity at the same instant
    v_std_mps: np.ndarray  # the estimator's standard deviation of the forward velocity read
    v_true_step_mps: np.ndarray  # (n,) true forward velocity of the CG, every physics step
    nis: np.ndarray  # (m, 2) capture time (s) and NIS of every mocap frame the filter accepted
    nis_gate_probability: float  # the filter's gate (estimator.gate_probability): what it accepts
    cg_pos_m: np.ndarray  # (n, 3) what the mocap tracks, world: the truth for tuning the estimator
    cg_vel_mps: np.ndarray  # (n, 3)
    cg_quat: np.ndarray  # (n, 4) body FLU to world
    accel_flu_mps2: np.ndarray  # (n, 3) the exact IMU reading over each tick (Plant.imu_reading)
    wall_s: float
    lost: tuple[float, str] | None  # when and why the flight ended early
    fell_behind: int  # --realtime: checks (every 0.1 s) that found the loop behind the clock


def fly(
    setup: Setup,
    *,
    seed: int,
    twin: Robot | None = None,
    on_log_row: Callable[[list[float]], None] | None = None,
    on_frame: Callable[[Robot], None] | None = None,
    frame_every: int = 0,
    realtime: bool = False,
    progress: Callable[[float], None] | None = None,
) -> tuple[Robot, FlightRecord]:
    """Fly ``setup.scenario``.  ``on_log_row`` gets each log row (``LOG_COLUMNS``) as it is
    made, ``on_frame`` the twin every ``frame_every`` physics steps (video), ``progress`` the
    simulated seconds done, about ten times per simulated second.  ``realtime`` paces the loop
    to the wall clock.  ``twin``: one built for ``setup`` and ``seed`` (to write its resolved
    config first), else a new one."""
    twin = Robot(setup, seed=seed) if twin is None else twin
    plant = twin.plant
    dt_s = twin.dt_s
    ref = setup.reference(dt_s)
    n = ref.n
    # every physics step of the plant's state, one instant per row (PlantState's buffers)
    probe = plant.step_probe()
    sens = np.zeros((n, probe[0].size))
    wrench = np.zeros((n, 6))
    jsb = np.zeros((n, probe[2].size))
    log_every = setup.ticks(setup.twin.rates.log_hz, "rates.log_hz")
    pol_ticks, v_est, v_true, v_std = [], [], [], []
    progress_every = max(1, round(0.1 / dt_s))
    pacer = Pacer(realtime=realtime, check_every_s=progress_every * dt_s)
    lost: tuple[float, str] | None = None
    step = twin.follow(ref)  # the reference converted once: the loop only looks it up
    for k in range(n):
        state = step(k)
        sens[k] = state.raw_sensors
        wrench[k] = state.airframe_wrench_flu
        jsb[k] = state.raw_jsbsim
        if k % twin.policy_ticks == 0:
            pol_ticks.append(k)
            v_est.append(twin.v_forward_est)
            v_std.append(twin.v_forward_std)
            v = state.velocity_mps
            v_true.append(float(forward_speed(v[0], v[1], state.yaw_rad)))
        if k % log_every == 0:
            why = lost_reason(twin, state)
            if why is not None:
                # keep the flight up to the last good log row: what follows is the crash
                n = max(0, k - log_every)
                lost = (n * dt_s, why)
                break
            if on_log_row is not None:
                on_log_row(_log_row(twin, ref, k, state))
        if frame_every and k % frame_every == 0 and on_frame is not None:
            on_frame(twin)
        if k % progress_every == 0:
            if progress is not None:
                progress(k * dt_s)
            pacer.tick(k * dt_s)
    wall_s = pacer.elapsed_s()
    if lost is not None:  # keep what was flown
        ref = ref.head(n)
        sens, wrench, jsb = sens[:n], wrench[:n], jsb[:n]
        cut = [i for i, t in enumerate(pol_ticks) if t < n]
        pol_ticks, v_est, v_true = pol_ticks[: len(cut)], v_est[: len(cut)], v_true[: len(cut)]
        v_std = v_std[: len(cut)]
    states = plant.states_from(sens, wrench, jsb)
    vel, yaw = states["velocity_mps"], states["yaw_rad"]
    nis = [(t_us * 1e-6, v) for t_us, v, ok in twin.estimator.nis_log if ok]
    record = FlightRecord(
        ref=ref,
        dt_s=dt_s,
        hip_pos_m=states["hip_position_m"],
        hip_vel_mps=states["hip_velocity_mps"],
        yaw_rad=states["yaw_rad"],
        load_world_n=states["tether_force_world_n"],
        foot_pos_m=states["foot_positions_m"],
        foot_vel_mps=states["foot_velocities_mps"],
        contact=states["foot_contacts"],
        foot_force_n=states["foot_forces_n"],
        thrust_n=wrench[:, 2].copy(),
        log_t_s=np.arange(len(wrench)) * dt_s,
        policy_tick=np.array(pol_ticks, dtype=int),
        v_est_mps=np.array(v_est),
        v_true_mps=np.array(v_true),
        v_std_mps=np.array(v_std),
        v_true_step_mps=forward_speed(vel[:, 0], vel[:, 1], yaw),
        nis=np.array(nis, dtype=float).reshape(-1, 2),
        nis_gate_probability=setup.estimation.estimator.gate_probability,
        cg_pos_m=states["position_m"],
        cg_vel_mps=vel,
        cg_quat=states["quat"],
        accel_flu_mps2=plant.imu_readings_from(vel, states["quat"]),
        wall_s=wall_s,
        lost=lost,
        fell_behind=pacer.fell_behind,
    )
    return twin, record


def lost_reason(twin: Robot, state: PlantState) -> str | None:
    """Why the flight cannot go on, or None: the state is no longer finite, or the airframe has
    turned over or come down on the ground."""
    q = state.quat
    if not (np.isfinite(state.raw_sensors).all() and np.isfinite(state.raw_jsbsim).all()):
        return "the simulation diverged (non-finite state)"
    if np.linalg.norm(state.tether_force_flu_n) > _DIVERGED_LOAD_WEIGHTS * twin.weight_n():
        return "the simulation diverged (tether load beyond any impact)"
    # the body's z axis points down: 1 - 2 (x^2 + y^2) is its world z component
    if 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]) < 0.0:
        return "the airframe turned over"
    if state.position_m[2] < twin.lever_m:
        return "the airframe came down on the ground"
    return None


def _log_row(twin: Robot, ref: Reference, k: int, state: PlantState) -> list:
    """One log row, every value of the instant ``k`` (the plant's state at its start, the
    onboard loop's estimate as the policy read it, the estimator's counters)."""
    roll, pitch, yaw = quat_to_euler(state.quat)
    est = twin.estimator
    fp = state.foot_positions_m
    fv = np.linalg.norm(state.foot_velocities_mps, axis=1)
    touch = state.foot_contacts
    load = rotate(state.quat, state.tether_force_flu_n)
    row = [
        k * twin.dt_s,
        int(ref.segment[k]),
        *ref.position_m[k],
        ref.speed_mps[k],
        ref.yaw_rad[k],
        *state.hip_position_m,
        *state.hip_velocity_mps,
        yaw,
        roll,
        pitch,
        float(forward_speed(state.velocity_mps[0], state.velocity_mps[1], yaw)),
        twin.v_forward_est,
        twin.v_forward_std,
        float(state.airframe_wrench_flu[2]),
        *load,
        float(np.linalg.norm(load)),
        float(state.foot_forces_n.sum()),
    ]
    for f in range(2):
        row += [fp[f, 0], fp[f, 2], fv[f], int(touch[f])]
    row += list(state.joint_angles_rad)
    row += [est.accepted, est.rejected_outliers, est.dropped, state.battery_voltage_v]
    return [float(v) for v in row]


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def _consistency(rec: FlightRecord, mask: np.ndarray, pmask: np.ndarray) -> dict[str, Any]:
    """The estimator's lag against the truth and its consistency over ``mask``: the mean NEES
    of the forward velocity the policy read (1 dof) and the mean NIS of the mocap frames
    captured in it (3 dof, accepted frames), each with its chi-square 95 % interval, the
    NEES's for the independent samples its estimates are worth, the NIS's for the frames that
    passed the filter's gate (``twin.onboard.consistency``)."""
    steps = np.flatnonzero(mask)
    t_pol = rec.policy_tick[pmask] * rec.dt_s
    lag = lag_s(t_pol, rec.v_est_mps[pmask], steps * rec.dt_s, rec.v_true_step_mps[steps])
    err = rec.v_est_mps[pmask] - rec.v_true_mps[pmask]
    var = rec.v_std_mps[pmask] ** 2
    ok = np.isfinite(var) & (var > 0.0)
    e = nees(err[ok], var[ok])
    n_eff = effective_samples(err[ok] / np.sqrt(var[ok]))
    k = np.clip(np.round(rec.nis[:, 0] / rec.dt_s).astype(int), 0, len(mask) - 1)
    s = rec.nis[mask[k], 1] if len(rec.nis) else np.zeros(0)
    return {
        "velocity_lag_ms": lag * 1e3 if np.isfinite(lag) else float("nan"),
        "nees_mean": float(e.mean()) if len(e) else float("nan"),
        "nees_interval_95": list(chi2_mean_interval(1, n_eff)),
        "nis_mean": float(s.mean()) if len(s) else float("nan"),
        "nis_interval_95": list(gated_chi2_mean_interval(3, len(s), rec.nis_gate_probability)),
    }


def _figures(
    rec: FlightRecord,
    mask: np.ndarray,
    trim_s: float,
    speed_mps: float | None = None,
    hip_height_m: float | None = None,
) -> dict[str, Any]:
    """Gait, estimator, tracking and load figures over the physics steps in ``mask``; with the
    steady ``speed_mps`` and the ``hip_height_m`` the stride against dynamic similarity."""
    out: dict[str, Any] = gait_metrics(
        rec.contact[mask],
        rec.foot_pos_m[mask],
        rec.foot_vel_mps[mask],
        rec.dt_s,
        midstance_trim_s=trim_s,
        hip_pos_m=rec.hip_pos_m[mask],
        speed_mps=speed_mps,
        hip_height_m=hip_height_m,
    )
    pmask = mask[rec.policy_tick]
    err = rec.v_est_mps[pmask] - rec.v_true_mps[pmask]
    out["velocity_rmse_mps"] = _rms(err)
    out["velocity_bias_mps"] = float(err.mean()) if len(err) else float("nan")
    out["velocity_max_error_mps"] = float(np.abs(err).max()) if len(err) else float("nan")
    out |= _consistency(rec, mask, pmask)
    track = np.linalg.norm(rec.hip_pos_m[mask] - rec.ref.position_m[mask], axis=1)
    out["tracking_error_m"] = _rms(track)
    out["tracking_error_max_m"] = float(track.max()) if len(track) else float("nan")
    # the airframe's pitch (nose up, as NED/FRD: from the FLU-to-world quaternion) and the
    # hip's height off its reference: what issue 9's acceptance holds the walking body to
    qw, qx, qy, qz = rec.cg_quat[mask].T
    pitch = np.degrees(np.arcsin(np.clip(-2.0 * (qw * qy - qz * qx), -1.0, 1.0)))
    out["airframe_pitch_deg"] = {
        "max_abs": float(np.abs(pitch).max()) if len(pitch) else float("nan"),
        "std": float(pitch.std()) if len(pitch) else float("nan"),
    }
    dz = np.abs(rec.hip_pos_m[mask, 2] - rec.ref.position_m[mask, 2])
    out["hip_height_error_m"] = {"p95": float(np.percentile(dz, 95)) if len(dz) else float("nan")}
    loads = np.linalg.norm(rec.load_world_n[mask], axis=1)
    out["peak_tether_load_n"] = float(loads.max()) if len(loads) else float("nan")
    out["mean_tether_load_n"] = float(loads.mean()) if len(loads) else float("nan")
    out["window_s"] = float(mask.sum() * rec.dt_s)
    return out


def summarise(
    setup: Setup, twin: Robot, rec: FlightRecord, *, seed: int, compare: bool = True
) -> dict[str, Any]:
    """The flight's ``summary.json``: whole flight, each segment, the estimator, the end state,
    and (``compare``) the same policy's ``twin legs eval`` figures at each walking speed."""
    ref = rec.ref
    trim = setup.legs.eval.midstance_trim_s
    # dynamic similarity's hip height: the hip's when the feet touch in the zero posture
    hip_h = setup.legs.model.hip_height_m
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
            "yaw_rate_dps": seg.yaw_rate_dps,
            "legs": seg.legs,
            "start_s": float(np.flatnonzero(in_seg)[0] * rec.dt_s),
            "end_s": float((np.flatnonzero(in_seg)[-1] + 1) * rec.dt_s),
        }
        # the steady part holds the reference at the segment's speed
        row |= _figures(rec, steady, trim, seg.speed_mps, hip_h)
        if compare and seg.legs == "policy" and seg.speed_mps > 0 and seg.yaw_rate_dps == 0:
            v = seg.speed_mps
            if v not in legs_eval:
                r = run_constant_speed(twin.policy, setup.legs, v, seed)
                # the paper env records every physics step (the flight, every tick)
                legs_eval[v] = gait_metrics(
                    r.contact, r.foot_pos_m, r.foot_vel_mps, setup.legs.sim.physics_dt_s,
                    midstance_trim_s=trim, hip_pos_m=r.hip_pos_m,
                    speed_mps=v, hip_height_m=hip_h,
                )  # fmt: skip
            row["legs_eval"] = legs_eval[v]  # the same keys, for the same policy
        segments.append(row)
    walking = ~ref.stand
    flight = _figures(rec, walking, trim)
    est = twin.estimator
    end_n = max(1, round(_END_WINDOW_S / rec.dt_s))
    sim_s = ref.n * rec.dt_s
    load = np.linalg.norm(rec.load_world_n, axis=1)
    both_down_frac = float(rec.contact[-end_n:].all(axis=1).mean()) if ref.n else 0.0
    ground = rec.foot_force_n[-end_n:].sum(axis=1)
    both_down = both_down_frac >= _END_BOTH_DOWN_FRAC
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
            "aiding": setup.estimation.estimator.aiding,
            "model": setup.estimation.estimator.model,
            "frames_accepted": est.accepted,
            "outliers_rejected": est.rejected_outliers,
            "frames_dropped": est.dropped,
            "velocity_rmse_mps": _rms(rec.v_est_mps - rec.v_true_mps),
        },
        "end": {
            "window_s": _END_WINDOW_S,
            "both_feet_down": both_down,
            "both_feet_down_frac": both_down_frac,
            "ground_force_mean_n": float(ground.mean()) if len(ground) else None,
            "ground_force_std_n": float(ground.std()) if len(ground) else None,
            "hip_height_m": float(rec.hip_pos_m[-1, 2]),
            "position_error_m": float(np.linalg.norm(rec.hip_pos_m[-1] - ref.position_m[-1])),
            "ground_share": float(ground.mean() / twin.weight_n()) if len(ground) else None,
        },
    }
    bar = setup.twin.bars.velocity_rmse_mps
    summary["bars"] = {
        "the flight completed": rec.lost is None,
        f"velocity_rmse_mps <= {bar:g}": summary["estimator"]["velocity_rmse_mps"] <= bar,
        f"both feet down >= {_END_BOTH_DOWN_FRAC:.0%} of the last {_END_WINDOW_S:g} s": (
            both_down and rec.lost is None
        ),
    }
    return summary
