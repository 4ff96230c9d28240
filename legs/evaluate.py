"""``twin legs eval``: the policy at constant body speeds (paper Fig. 5) and on Algorithm 2.

Runs the exported NumPy policy (no PyTorch needed), records every physics step inside the
paper's window (x from 5 to 10 m) and computes the gait metrics of :mod:`legs.metrics`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from legs.config import LegsConfig
from legs.env import PseudoLocomotionEnv, check_policy_clock
from legs.export import NumpyPolicy
from legs.metrics import gait_metrics
from legs.motion import ConstantMotion
from legs.train import theoretical_max_return


@dataclass
class SpeedRecording:
    """Physics-step samples of one constant-speed run, inside the window."""

    speed_mps: float
    t_s: np.ndarray
    body_x_m: np.ndarray
    foot_pos_m: np.ndarray
    foot_vel_mps: np.ndarray
    contact: np.ndarray

    @property
    def hip_pos_m(self) -> np.ndarray:
        """(n, 3): the hips sit over the body's slide (the paper's body moves along x only)."""
        z = np.zeros_like(self.body_x_m)
        return np.column_stack([self.body_x_m, z, z])


# after each step of a constant-speed walk: the env and the step's info (a recorder's hook)
StepHook = Callable[[PseudoLocomotionEnv, dict], None]


def run_constant_speed(
    policy: NumpyPolicy,
    cfg: LegsConfig,
    speed_mps: float,
    seed: int,
    on_step: StepHook | None = None,
) -> SpeedRecording:
    """Ramp from rest to ``speed_mps`` and walk until the body leaves the window;
    ``on_step`` sees every step."""
    ev = cfg.eval
    motion = ConstantMotion(speed_mps, ev.ramp_accel_mps2, cfg.sim.policy_dt_s)
    check_policy_clock(getattr(policy, "meta", {}), cfg)
    env = PseudoLocomotionEnv(
        config=cfg, body_motion=motion, observation=policy.observation, record_substeps=True
    )
    obs, _ = env.reset(seed=seed)
    x0, x1 = ev.window_m
    ramp_m = speed_mps**2 / (2 * ev.ramp_accel_mps2)
    if ramp_m > x0:
        raise ValueError(
            f"at {speed_mps} m/s the ramp ({ramp_m:.1f} m) does not end before the window"
        )
    keep: list[dict] = []
    dt = cfg.sim.physics_dt_s
    # Enough steps to cross the window, with margin for the ramp.
    max_steps = int(np.ceil((x1 / speed_mps + speed_mps / ev.ramp_accel_mps2) / env.dt)) + 10
    for _ in range(max_steps):
        obs, _, _, _, info = env.step(policy.act(obs))
        if on_step is not None:
            on_step(env, info)
        sub = info["substeps"]
        if sub["body_x_m"][-1] >= x0:
            keep.append(sub)
        if sub["body_x_m"][-1] >= x1:
            break
    cat = {k: np.concatenate([s[k] for s in keep]) for k in keep[0]}
    inside = (cat["body_x_m"] >= x0) & (cat["body_x_m"] <= x1)
    n = int(inside.sum())
    return SpeedRecording(
        speed_mps=speed_mps,
        t_s=np.arange(n) * dt,
        body_x_m=cat["body_x_m"][inside],
        foot_pos_m=cat["foot_pos_m"][inside],
        foot_vel_mps=cat["foot_vel_mps"][inside],
        contact=cat["contact"][inside],
    )


SERIES_COLUMNS = [
    "t_s", "body_x_m",
    "foot_L_x_m", "foot_L_z_m", "foot_L_speed_mps", "foot_L_contact",
    "foot_R_x_m", "foot_R_z_m", "foot_R_speed_mps", "foot_R_contact",
]  # fmt: skip


def series_rows(rec: SpeedRecording):
    """The recording as rows of :data:`SERIES_COLUMNS`, one per physics step."""
    speed = np.linalg.norm(rec.foot_vel_mps, axis=2)
    for i in range(len(rec.t_s)):
        row = [float(rec.t_s[i]), float(rec.body_x_m[i])]
        for f in range(2):
            p = rec.foot_pos_m[i, f]
            row += [float(p[0]), float(p[2]), float(speed[i, f]), int(rec.contact[i, f])]
        yield row


# the width of the speed bands ``twin legs eval`` splits the return's shortfall into (m/s;
# a report's choice: Fig. 5's speeds fall one to a band)
LOSS_BAND_MPS = 0.5


def episode_returns(
    policy: NumpyPolicy,
    cfg: LegsConfig,
    episodes: int,
    seed: int,
    lost: dict | None = None,
    stops: dict | None = None,
) -> np.ndarray:
    """Returns of seeded Algorithm-2 episodes with the paper's reward (seeds seed .. seed+n-1).

    ``lost``, where given, gets each step's shortfall below alpha by the body's speed: under
    ``"stopped"`` (Algorithm 1's body at rest, below epsilon) and under each band of
    :data:`LOSS_BAND_MPS` by its lower edge, ``[steps, shortfall]``.  ``stops``, where given,
    gets the feet at the stopped steps: under ``"first"`` (a stop's first step, which the
    policy meets before it has read the stop: its observation carries the velocity of the step
    just run) and ``"later"``, ``[steps, both feet down, one foot down]``."""
    check_policy_clock(getattr(policy, "meta", {}), cfg)
    env = PseudoLocomotionEnv(config=cfg, observation=policy.observation, reward_sampling="instant")
    rc = cfg.env.reward
    out = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        total = 0.0
        stopped_before = False
        for _ in range(cfg.env.episode_steps):
            obs, r, _, _, info = env.step(policy.act(obs))
            total += r
            v = info["v_body_mps"]
            stopped = v < rc.epsilon
            if lost is not None:
                key = "stopped" if stopped else LOSS_BAND_MPS * int(v // LOSS_BAND_MPS)
                row = lost.setdefault(key, [0, 0.0])
                row[0] += 1
                row[1] += rc.alpha - r
            if stops is not None and stopped:
                down = int(np.count_nonzero(env.legs.foot_contacts()))
                row = stops.setdefault("later" if stopped_before else "first", [0, 0, 0])
                row[0] += 1
                row[1] += down == 2
                row[2] += down == 1
            stopped_before = stopped
        out.append(total)
    return np.array(out)


def stop_feet(stops: dict) -> dict:
    """:func:`episode_returns`' ``stops`` as figures: per part (``first``, ``later``) its
    steps and the shares of them with both feet down and with one."""
    return {
        part: {
            "steps": n,
            "both_feet_down_frac": both / n if n else float("nan"),
            "one_foot_down_frac": one / n if n else float("nan"),
        }
        for part, (n, both, one) in ((k, stops.get(k, [0, 0, 0])) for k in ("first", "later"))
    }


def lost_by_speed(lost: dict, max_return: float, episodes: int) -> list[dict]:
    """:func:`episode_returns`' ``lost`` as rows: each band's share of the steps and the
    points of the maximum return its steps lost (the points sum to 100 less the return's)."""
    total = sum(n for n, _ in lost.values())
    keys = (["stopped"] if "stopped" in lost else []) + sorted(k for k in lost if k != "stopped")
    return [
        {
            "speeds_mps": "stopped" if k == "stopped" else [k, k + LOSS_BAND_MPS],
            "steps_frac": lost[k][0] / total,
            "lost_pct": 100 * lost[k][1] / (max_return * episodes),
        }
        for k in keys
    ]


def evaluate(
    policy: NumpyPolicy,
    cfg: LegsConfig,
    *,
    speeds_mps: list[float],
    episodes: int,
    seed: int,
    on_progress: Callable[[str], None] = lambda _: None,
    on_recording: Callable[[SpeedRecording], None] = lambda _: None,
    on_step: Callable[[float], StepHook | None] = lambda _: None,
) -> tuple[dict, list[SpeedRecording]]:
    """The summary of ``twin legs eval`` and the recordings it came from.

    ``on_progress`` is called after each part (each speed, then the episodes) with its name,
    ``on_recording`` with each speed's recording as soon as it is done (to write it as it goes),
    ``on_step`` with each speed before its walk, for the hook that sees its steps (or None).
    """
    recs, rows = [], []
    for v in speeds_mps:
        rec = run_constant_speed(policy, cfg, v, seed, on_step(v))
        m = gait_metrics(
            rec.contact,
            rec.foot_pos_m,
            rec.foot_vel_mps,
            cfg.sim.physics_dt_s,
            midstance_trim_s=cfg.eval.midstance_trim_s,
            hip_pos_m=rec.hip_pos_m,
            speed_mps=v,
            hip_height_m=cfg.model.hip_height_m,
        )
        recs.append(rec)
        on_recording(rec)
        rows.append({"speed_mps": v} | m)
        on_progress(f"{v} m/s done")
    lost: dict = {}
    stops: dict = {}
    returns = episode_returns(policy, cfg, episodes, seed, lost, stops)
    on_progress(f"{episodes} Algorithm-2 episodes done")
    top = theoretical_max_return(cfg)
    summary = returns_summary(returns, top, policy, rows)
    return summary | {
        "return_lost_by_speed": lost_by_speed(lost, top, episodes),
        "stops": stop_feet(stops),
    }, recs


def returns_summary(
    returns: np.ndarray, max_return: float, policy: NumpyPolicy, speeds: list[dict]
) -> dict:
    """The episodes' Algorithm-1 returns against the maximum, and the per-speed rows: what
    ``twin legs eval`` reports, on the paper's body or the coupled plant."""
    return {
        "return_mean": float(returns.mean()),
        "return_std": float(returns.std()),
        "return_pct": float(100 * returns.mean() / max_return),
        "return_min": float(returns.min()),
        "episodes": len(returns),
        "theoretical_max_return": max_return,
        "observation": policy.observation,
        "speeds": speeds,
    }


def check_bars(summary: dict, cfg: LegsConfig) -> dict[str, bool]:
    """Each bar of ``eval.bars`` at each speed, and stride rising with speed."""
    b = cfg.eval.bars
    out = {"return_pct": summary["return_pct"] >= b.return_pct_min}
    for row in summary["speeds"]:
        v = row["speed_mps"]
        med = row["stance_foot_speed_median_mps"]
        mid = row["midstance_foot_speed_mean_mps"]
        out[f"median_{v}"] = bool(med <= b.stance_foot_speed_median_max_mps)
        out[f"midstance_{v}"] = bool(mid <= b.midstance_foot_speed_mean_max_mps)
    rows = sorted(summary["speeds"], key=lambda r: r["speed_mps"])
    strides = [r["stride_m"] for r in rows]
    out["stride_rises_with_speed"] = bool(
        len(strides) < 2 or all(b2 > b1 for b1, b2 in zip(strides, strides[1:], strict=False))
    )
    return out
