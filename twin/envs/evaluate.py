"""A policy on the coupled env, as ``twin legs eval`` measures one on the paper's: constant
speeds (ramp from rest, the paper's window of body x from 5 to 10 m, every tick of the robot) and
seeded Algorithm-2 episodes scored by Algorithm 1.  Randomisation is always off here.

Besides the gait metrics of :mod:`legs.metrics` (same keys, same definitions), each speed
gives what issue 9's acceptance asks of the body: ``airframe_pitch_deg`` {max_abs, std},
``hip_height_error_m`` {p95 of |error|}, ``both_feet_off_frac``, the estimator's
``velocity_rmse_mps`` (at the policy rate, against the truth), ``peak_ground_force_n``,
``hip_torque_nm`` {mean_abs, stall_frac: the share of time at stall} and
``thrust_margin_min`` (1 - collective thrust / the rotors' ceiling, its least over the window).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from legs.env import check_policy_clock, observation_parts
from legs.evaluate import returns_summary
from legs.export import NumpyPolicy
from legs.metrics import gait_metrics
from legs.motion import ConstantMotion
from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.envs.training import CoupledTraining


def _env(policy: NumpyPolicy, training: CoupledTraining, **kw) -> PseudoLocomotionCoupledEnv:
    _, body, clock = observation_parts(policy.observation)
    check_policy_clock(getattr(policy, "meta", {}), training.legs)
    env = PseudoLocomotionCoupledEnv(
        config=training.coupled,
        setup=training.setup,
        observation=policy.observation,
        body_state=body,
        clock=clock,
        reward_sampling="instant",
        randomise=False,
        **kw,
    )
    return env


def _reset(policy, env: PseudoLocomotionCoupledEnv, seed: int) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "attach"):  # the reference gait reads the plant (twin/envs/reference.py)
        policy.attach(env)
    return obs


def run_constant_speed(
    policy: NumpyPolicy, training: CoupledTraining, speed_mps: float, seed: int
) -> dict:
    """Ramp to ``speed_mps`` and walk the window; the metrics over it, or ``fell`` with the
    body x where it did."""
    legs = training.legs
    ev = legs.eval
    motion = ConstantMotion(speed_mps, ev.ramp_accel_mps2, legs.sim.policy_dt_s)
    env = _env(policy, training, body_motion=motion, record_substeps=True)
    obs = _reset(policy, env, seed)
    x0, x1 = ev.window_m
    keep, est_err, margin = [], [], []
    max_steps = int(np.ceil((x1 / speed_mps + 2 * speed_mps / ev.ramp_accel_mps2) / env.dt)) + 40
    fell_at = None
    for _ in range(max_steps):
        obs, _, terminated, _, info = env.step(policy.act(obs))
        sub = info["substeps"]
        hip_x = sub["hip_pos_m"][:, 0]
        if hip_x[-1] >= x0:
            keep.append(sub)
            est_err.append(info["v_observed_mps"] - info["v_true_mps"])
            margin.append(info["thrust_margin"])
        if terminated:
            fell_at = float(hip_x[-1])
            break
        if hip_x[-1] >= x1:
            break
    row: dict = {"speed_mps": speed_mps, "fell_at_x_m": fell_at}
    if not keep:
        return row
    cat = {k: np.concatenate([s[k] for s in keep]) for k in keep[0]}
    inside = (cat["hip_pos_m"][:, 0] >= x0) & (cat["hip_pos_m"][:, 0] <= x1)
    cat = {k: v[inside] for k, v in cat.items()}
    dt = env.plant.dt_s  # the substeps are the robot's ticks
    stall = legs.servo.stall_torque_nm
    m = gait_metrics(
        cat["contact"], cat["foot_pos_m"], cat["foot_vel_mps"], dt,
        midstance_trim_s=ev.midstance_trim_s, hip_pos_m=cat["hip_pos_m"],
        speed_mps=speed_mps, hip_height_m=legs.model.hip_height_m,
    )  # fmt: skip
    pitch = np.degrees(cat["pitch_rad"])
    # the heading off the walking direction (the setpoint's, constant here): the gait's yaw
    # moment against the rotors' yaw authority
    heading = (cat["yaw_rad"] - env.sp.yaw_rad + np.pi) % (2 * np.pi) - np.pi
    # the hip's height off the walking mode's rig height, as the env holds it
    hip_err = cat["hip_pos_m"][:, 2] - env.ride_height_m
    row |= m | {
        "both_feet_off_frac": m["airborne_frac"],
        "airframe_pitch_deg": {
            "max_abs": float(np.abs(pitch).max()),
            "std": float(pitch.std()),
        },
        "hip_height_error_m": {"p95": float(np.percentile(np.abs(hip_err), 95))},
        "heading_error_deg": {"max_abs": float(np.degrees(np.abs(heading).max()))},
        "velocity_rmse_mps": float(np.sqrt(np.mean(np.square(est_err)))),
        "peak_ground_force_n": float(cat["ground_force_n"].max()),
        # the hips' servo torque (their reaction is the airframe's to absorb, issue 9)
        "hip_torque_nm": {
            "mean_abs": float(np.abs(cat["hip_torque_nm"]).mean()),
            "stall_frac": float((np.abs(cat["hip_torque_nm"]) >= 0.99 * stall).mean()),
        },
        "thrust_margin_min": float(np.min(margin)),
        "duration_s": float(inside.sum() * dt),
    }
    return row


def episode_scores(
    policy: NumpyPolicy, training: CoupledTraining, episodes: int, seed: int
) -> np.ndarray:
    """Algorithm 1's score of seeded Algorithm-2 episodes (seeds seed .. seed + n - 1)."""
    env = _env(policy, training)
    steps = training.legs.env.episode_steps
    out = []
    for ep in range(episodes):
        obs = _reset(policy, env, seed + ep)
        info: dict = {}
        for _ in range(steps):
            obs, _, terminated, _, info = env.step(policy.act(obs))
            if terminated:
                break
        out.append(info["episode_score"])
    return np.array(out)


def evaluate_coupled(
    policy: NumpyPolicy,
    training: CoupledTraining,
    *,
    speeds_mps: list[float],
    episodes: int,
    seed: int,
    on_progress: Callable[[str], None] = lambda _: None,
) -> dict:
    """The summary of ``twin legs eval --env coupled``."""
    rows = []
    for v in speeds_mps:
        rows.append(run_constant_speed(policy, training, v, seed))
        on_progress(f"{v} m/s done")
    scores = episode_scores(policy, training, episodes, seed)
    on_progress(f"{episodes} Algorithm-2 episodes done")
    max_return = training.legs.env.reward.alpha * training.legs.env.episode_steps
    return {"env": "coupled"} | returns_summary(scores, max_return, policy, rows)
