"""What a natural gait costs the coupled body: a walker's servo targets scaled about the zero
posture (its stride and its swing scaled together, its cadence kept), flown at constant speeds
(``twin.envs.evaluate.run_constant_speed``, as ``twin legs eval --env coupled``) for each
walking share of the weight the vehicle carries, each row the gait's figures beside the
airframe's peak pitch and the heading's largest error.

The natural-walker acceptance asks, where the pitch bar and the gait bars conflict under the
vehicle's pitch authority, for the trade-off measured rather than either bar loosened: ``twin
legs tradeoff`` measures it with the paper's walker (``legs/policies/walker.npz``: in the
paper's env it strides 0.57-0.77 of dynamic similarity's stride, its feet 28-120 mm up), or
any other.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from legs.export import NumpyPolicy
from legs.model import JOINTS
from twin.envs.evaluate import run_constant_speed
from twin.envs.training import CoupledTraining


class ScaledPolicy:
    """``policy`` with its servo targets scaled by ``scale`` about the legs' zero posture (1:
    the policy itself, 0: the zero posture held)."""

    def __init__(self, policy: NumpyPolicy, scale: float):
        self.policy, self.scale = policy, scale
        self.observation = policy.observation
        self.meta = getattr(policy, "meta", {})
        self._zero: np.ndarray | None = None

    def attach(self, env) -> None:
        """The env it drives (its action of the zero posture)."""
        self._zero = env.obs.targets_to_action(np.zeros(len(JOINTS)))

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self._zero is None:
            raise RuntimeError("ScaledPolicy.attach(env) first")
        return self._zero + self.scale * (self.policy.act(obs) - self._zero)


def with_share(training: CoupledTraining, share: float | None) -> CoupledTraining:
    """The training's robot with the vehicle carrying ``share`` of the weight at every walking
    speed (none: its own schedule)."""
    if share is None:
        return training
    ap = training.setup.twin.autopilot
    ws = ap.weight_support.model_copy(update={"vehicle_share": share, "by_speed": None})
    twin = training.setup.twin.model_copy(
        update={"autopilot": ap.model_copy(update={"weight_support": ws})}
    )
    return replace(training, setup=replace(training.setup, twin=twin))


def _figures(row: dict) -> dict:
    """A constant-speed row's figures for the table (none where the flight fell first)."""
    if row.get("fell_at_x_m") is not None and "stride_m" not in row:
        return {"fell_at_x_m": row["fell_at_x_m"]}
    swing = row.get("swing_height_m") or {}
    return {
        "fell_at_x_m": row.get("fell_at_x_m"),
        "both_feet_off_frac": row["both_feet_off_frac"],
        "airframe_pitch_max_deg": row["airframe_pitch_deg"]["max_abs"],
        "heading_error_max_deg": row["heading_error_deg"]["max_abs"],
        "stance_foot_speed_median_mps": row["stance_foot_speed_median_mps"],
        "stride_m": row.get("stride_m"),
        "stride_vs_similarity": row.get("stride_vs_similarity"),
        "cadence_hz": row.get("cadence_hz"),
        "swing_height_median_m": swing.get("median"),
    }


def tradeoff(
    policy: NumpyPolicy,
    training: CoupledTraining,
    *,
    scales: Sequence[float],
    shares: Sequence[float | None],
    speeds: Sequence[float],
    seed: int,
    progress=lambda: None,
) -> list[dict]:
    """One row per share, scale and speed (``progress`` called after each)."""
    rows = []
    for share in shares:
        tr = with_share(training, share)
        for scale in scales:
            for v in speeds:
                row = run_constant_speed(ScaledPolicy(policy, scale), tr, v, seed)
                rows.append(
                    {"vehicle_share": share, "scale": scale, "speed_mps": v} | _figures(row)
                )
                progress()
    return rows


def table(rows: list[dict]) -> str:
    """The rows as text: one line each."""

    def f(x, fmt):
        return "-" if x is None else format(x, fmt)

    head = (
        f"{'share':>8} {'scale':>6} {'m/s':>5} {'fell at':>8} {'both off':>9} {'pitch':>6} "
        f"{'heading':>8} {'stance':>7} {'stride':>7} {'/ sim':>6} {'steps/s':>8} {'swing mm':>9}"
    )
    lines = [head]
    for r in rows:
        share = "schedule" if r["vehicle_share"] is None else f"{r['vehicle_share']:.2f}"
        swing = r.get("swing_height_median_m")
        lines.append(
            f"{share:>8} {r['scale']:>6.2f} {r['speed_mps']:>5.2f} "
            f"{f(r.get('fell_at_x_m'), '.2f'):>8} {f(r.get('both_feet_off_frac'), '.3f'):>9} "
            f"{f(r.get('airframe_pitch_max_deg'), '.1f'):>6} "
            f"{f(r.get('heading_error_max_deg'), '.1f'):>8} "
            f"{f(r.get('stance_foot_speed_median_mps'), '.4f'):>7} "
            f"{f(r.get('stride_m'), '.3f'):>7} {f(r.get('stride_vs_similarity'), '.2f'):>6} "
            f"{f(r.get('cadence_hz'), '.2f'):>8} "
            f"{f(None if swing is None else 1000 * swing, '.1f'):>9}"
        )
    return "\n".join(lines)


__all__ = ["ScaledPolicy", "table", "tradeoff", "with_share"]
