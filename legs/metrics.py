"""Gait metrics from recorded foot data: pure functions, usable on any recording.

Inputs are sampled at every physics step: ``contact`` (n, 2) bool, ``foot_pos_m`` (n, 2, 3) and
``foot_vel_mps`` (n, 2, 3) in the world frame (x forward, z up), with the sample period ``dt_s``.
"""

from __future__ import annotations

import math

import numpy as np

# Dynamic similarity (Alexander, "Estimates of speeds of dinosaurs", Nature 261, 129-130, 1976):
# animals of every size walk at a relative stride (stride / hip height) of about
# 2.3 Fr^0.3, Fr = v^2 / (g h) the Froude number of the speed v and the hip height h
SIMILARITY_COEFFICIENT = 2.3
SIMILARITY_EXPONENT = 0.3
# standard gravity (3rd CGPM, 1901), as the twin's plant has it (aero.quadrotor.G0_MPS2; the
# legs import nothing of ours)
STANDARD_GRAVITY_MPS2 = 9.80665


def contact_runs(contact: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index pairs of the runs where ``contact`` (n,) is True."""
    c = np.concatenate([[False], np.asarray(contact, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(c.astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def steps_of(contact: np.ndarray, trim: int) -> list[tuple[int, int]]:
    """The steps of one foot: its contacts (``contact`` (n,)) longer than twice ``trim``
    samples; shorter ones are touch-and-go bounces."""
    return [(a, b) for a, b in contact_runs(contact) if b - a > 2 * trim]


def swing_heights_m(
    contact: np.ndarray, foot_pos_m: np.ndarray, dt_s: float, *, midstance_trim_s: float
) -> np.ndarray:
    """The swing foot's peak height above the ground, one value per swing, pooled over both
    feet: a swing runs from the end of one step of a foot to the start of its next (a bounce
    in between is part of it), and its height is the foot's highest point over it above the
    mean of its heights at that lift-off and that touchdown (the ground where this foot meets
    it, whatever the foot's shape or the floor's height).  Only swings between two steps inside
    the recording count."""
    trim = int(round(midstance_trim_s / dt_s))
    out = []
    for foot in range(2):
        z = foot_pos_m[:, foot, 2]
        steps = steps_of(np.asarray(contact, dtype=bool)[:, foot], trim)
        for (_, lift), (land, _) in zip(steps, steps[1:], strict=False):
            ground = 0.5 * (z[lift - 1] + z[land])
            out.append(float(z[lift:land].max() - ground))
    return np.array(out)


def similarity_stride_m(
    speed_mps: float, hip_height_m: float, gravity_mps2: float = STANDARD_GRAVITY_MPS2
) -> float:
    """The stride of dynamic similarity at ``speed_mps`` for a hip ``hip_height_m`` high:
    2.3 Fr^0.3 hip heights, Fr = v^2 / (g h) (Alexander 1976; the module's note)."""
    froude = speed_mps**2 / (gravity_mps2 * hip_height_m)
    return SIMILARITY_COEFFICIENT * froude**SIMILARITY_EXPONENT * hip_height_m


def stride_vs_similarity(stride_m: float, speed_mps: float, hip_height_m: float) -> float:
    """``stride_m`` as a fraction of the dynamic-similarity stride at ``speed_mps`` (NaN at
    rest or without a stride)."""
    if not (speed_mps > 0.0 and math.isfinite(stride_m)):
        return float("nan")
    return stride_m / similarity_stride_m(speed_mps, hip_height_m)


def gait_metrics(
    contact: np.ndarray,
    foot_pos_m: np.ndarray,
    foot_vel_mps: np.ndarray,
    dt_s: float,
    *,
    midstance_trim_s: float,
    hip_pos_m: np.ndarray | None = None,
    speed_mps: float | None = None,
    hip_height_m: float | None = None,
) -> dict[str, float | dict[str, float]]:
    """Stance-foot speed, slip, stride, cadence, duty factor, airborne time, foot placement,
    swing height and the stride against dynamic similarity.

    - stance-foot speed: the speed of each foot while it touches the ground, at every sample,
      pooled over both feet (mean, median, 95th percentile);
    - mid-stance mean: the same, without the first and last ``midstance_trim_s`` of each contact
      (touchdown and lift-off transients dominate the plain mean);
    - a *step* is a contact longer than twice the trim (shorter ones are touch-and-go bounces:
      their samples count in the speeds but they are not steps);
    - slip per step: horizontal path length of the foot during a step (its horizontal speed
      integrated over the contact), mean over steps that lie
      wholly inside the recording;
    - stride: horizontal distance between successive touchdowns of the same foot (mean and
      spread pooled over both feet, and the mean of each foot: a limping gait shows there; in a
      turn the chord of the foot's arc); cadence: steps of either foot per second; duty factor:
      fraction of time a foot is down (mean of both feet, and each foot's: a one-legged gait
      shows there); airborne fraction: fraction of time with no foot down;
    - foot placement (with ``hip_pos_m``, (n, 3), the hip in the same frame): how far ahead of
      the hip a foot lands and lifts off, along the hip's horizontal travel over that step
      (median over steps that lie wholly inside the recording; negative: behind the hip). A
      walk that lands ahead and lifts behind sweeps the stance under the body; a shuffle that
      lands and lifts behind it keeps short stances that cannot overlap at speed;
    - swing height (``swing_height_m``: median and 10th percentile over the swings): the swing
      foot's peak height above the ground, each swing's (:func:`swing_heights_m`);
    - stride against dynamic similarity (with ``speed_mps``, the body's steady speed, and
      ``hip_height_m``): ``similarity_stride_m`` (:func:`similarity_stride_m`) and the mean
      stride as a fraction of it, ``stride_vs_similarity`` (NaN without them).
    """
    contact = np.asarray(contact, dtype=bool)
    speed = np.linalg.norm(foot_vel_mps, axis=2)
    n = len(contact)
    trim = int(round(midstance_trim_s / dt_s))
    stance = speed[contact]
    mid, slips, strides, touchdowns = [], [], [], []
    ahead_td: list[float] = []
    ahead_lo: list[float] = []
    stride_per_foot: list[float] = []
    for foot in range(2):
        tds = []
        for a, b in steps_of(contact[:, foot], trim):
            mid.append(speed[a + trim : b - trim, foot])
            if a > 0 and b < n:
                v_xy = np.linalg.norm(foot_vel_mps[a:b, foot, :2], axis=1)
                slips.append(float(v_xy.sum() * dt_s))
                if hip_pos_m is not None:
                    td, lo = _placement(foot_pos_m[a:b, foot], hip_pos_m[a:b])
                    ahead_td.append(td)
                    ahead_lo.append(lo)
            if a > 0:
                tds.append(a)
        touchdowns += tds
        xy_td = foot_pos_m[tds, foot, :2]
        foot_strides = np.linalg.norm(np.diff(xy_td, axis=0), axis=1)
        strides += foot_strides.tolist()
        stride_per_foot.append(float(foot_strides.mean()) if len(foot_strides) else float("nan"))
    mid_all = np.concatenate(mid) if mid else np.zeros(0)
    duration_s = n * dt_s
    swings = swing_heights_m(contact, foot_pos_m, dt_s, midstance_trim_s=midstance_trim_s)
    stride_m = float(np.mean(strides)) if strides else float("nan")
    similarity = vs_similarity = float("nan")
    if speed_mps is not None and hip_height_m is not None and speed_mps > 0.0:
        similarity = similarity_stride_m(speed_mps, hip_height_m)
        vs_similarity = stride_m / similarity

    def stat(f, v: np.ndarray) -> float:
        return float(f(v)) if len(v) else float("nan")

    return {
        "stance_foot_speed_mean_mps": stat(np.mean, stance),
        "stance_foot_speed_median_mps": stat(np.median, stance),
        "stance_foot_speed_p95_mps": stat(lambda v: np.percentile(v, 95), stance),
        "midstance_foot_speed_mean_mps": stat(np.mean, mid_all),
        "slip_per_step_m": stat(np.mean, np.array(slips)),
        "stride_m": stride_m,
        "stride_std_m": stat(np.std, np.array(strides)),
        "stride_left_m": stride_per_foot[0],
        "stride_right_m": stride_per_foot[1],
        "cadence_hz": len(touchdowns) / duration_s if duration_s > 0 else float("nan"),
        "duty_factor": float(contact.mean()) if n else float("nan"),
        "duty_left": float(contact[:, 0].mean()) if n else float("nan"),
        "duty_right": float(contact[:, 1].mean()) if n else float("nan"),
        "airborne_frac": float((~contact.any(axis=1)).mean()) if n else float("nan"),
        "steps": len(touchdowns),
        "touchdown_ahead_m": stat(np.median, np.array(ahead_td)),
        "liftoff_ahead_m": stat(np.median, np.array(ahead_lo)),
        "swing_height_m": {
            "median": stat(np.median, swings),
            "p10": stat(lambda v: np.percentile(v, 10), swings),
        },
        "swings": len(swings),
        "similarity_stride_m": similarity,
        "stride_vs_similarity": vs_similarity,
    }


def _placement(foot: np.ndarray, hip: np.ndarray) -> tuple[float, float]:
    """The foot's offset ahead of the hip at the first and the last sample of a step, along the
    hip's horizontal travel over it (world x when the hip did not move)."""
    travel = hip[-1, :2] - hip[0, :2]
    norm = float(np.hypot(*travel))
    u = travel / norm if norm > 0.0 else np.array([1.0, 0.0])
    rel = foot[:, :2] - hip[:, :2]
    return float(rel[0] @ u), float(rel[-1] @ u)
