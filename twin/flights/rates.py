"""The robot's rates against the lockstep reference: the default scenario flown on the same
seeds with the autopilot and the force model at the physics rate (1 kHz, JSBSim and MuJoCo in
lockstep) and at another ``rates.autopilot_hz``, each figure of ``twin legs check`` compared
with its noise (``twin bench rates``, ``tests/twin/flights/test_rates.py``).

A figure's noise is the largest of
- its scatter: twice the larger standard deviation over the seeds of the two runs (what a new
  seed alone moves it by);
- the lockstep reference's own discretisation: how far the same flights at half the physics
  step move it (DESIGN.md: "halving the step changes little");
- its resolution: 5 % of its bar in the twin config's ``bars`` (a change that cannot move a
  flight across its bar by more than that), the NEES's and NIS's half a 95 % interval, and for
  the figures without a bar (stride, cadence) 1 % of the reference's value (the three figures
  the check's table shows).
A rate holds when it moves no figure's mean over the seeds by more than its noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from twin.flights.estimator_check import flight_consistency
from twin.flights.fly import fly, summarise
from twin.settings import BarsConfig, Setup, with_autopilot_rate, with_physics_rate

NOISE_STDS = 2.0  # the seeds' scatter: two standard deviations
BAR_RESOLUTION = 0.05  # of a figure's bar
VALUE_RESOLUTION = 0.01  # of an unbarred figure's value


def flight_figures(setup: Setup, seed: int) -> dict[str, float]:
    """One flight of the scenario: the figures of ``twin legs check`` by name (each walking
    segment's, the estimator's over the walking part, the peak tether load, the stop)."""
    robot, rec = fly(setup, seed=seed)
    summary = summarise(setup, robot, rec, seed=seed, compare=False)
    out: dict[str, float] = {"completed": float(summary["completed"])}
    for s in summary["segments"]:
        if s["name"] not in setup.twin.bars.walking.segments or not s.get("window_s"):
            continue
        for key in (
            "stance_foot_speed_median_mps",
            "midstance_foot_speed_mean_mps",
            "airborne_frac",
            "stride_m",
            "cadence_hz",
            "velocity_rmse_mps",
        ):
            out[f"{s['name']} {key}"] = s[key]
        out[f"{s['name']} airframe_pitch_max_abs_deg"] = s["airframe_pitch_deg"]["max_abs"]
        out[f"{s['name']} hip_height_error_p95_m"] = s["hip_height_error_m"]["p95"]
    est = flight_consistency(rec, setup.twin.bars.estimator.interval_probability)
    out["estimator velocity_rmse_mps"] = est["velocity_rmse_mps"]
    out["estimator nees_mean"] = est["nees_mean"]
    out["estimator nis_mean"] = est["nis_mean"]
    for k, interval in (("nees_mean", "nees_interval"), ("nis_mean", "nis_interval")):
        lo, hi = est[interval]
        out[f"estimator {k}_half_interval"] = (hi - lo) / 2
    out["peak_tether_load_weights"] = summary["peak_tether_load_n"] / summary["weight_n"]
    out["stop_both_feet_down_frac"] = summary["end"]["both_feet_down_frac"]
    return {k: float("nan") if v is None else float(v) for k, v in out.items()}


def resolution(name: str, bars: BarsConfig, reference: float) -> float:
    """The least change of figure ``name`` that counts (the module's note)."""
    w = bars.walking
    kind = name.split(" ")[-1]
    barred = {
        "stance_foot_speed_median_mps": w.stance_foot_speed_median_mps,
        "midstance_foot_speed_mean_mps": w.midstance_foot_speed_mean_mps,
        "airborne_frac": w.both_feet_off_frac,
        "airframe_pitch_max_abs_deg": w.airframe_pitch_deg,
        "hip_height_error_p95_m": w.hip_height_error_p95_m,
        "peak_tether_load_weights": w.peak_tether_load_weights,
        "stop_both_feet_down_frac": 1.0 - w.stop_both_feet_down_frac,
    }
    if kind == "velocity_rmse_mps":
        bar = bars.estimator.velocity_rmse_mps if name.startswith("estimator") else None
        return BAR_RESOLUTION * (bar or w.segment_velocity_rmse_mps)
    if kind in barred:
        return BAR_RESOLUTION * barred[kind]
    if kind in ("nees_mean", "nis_mean"):
        return 0.0  # judge() takes half the flight's own interval
    if kind == "completed":
        return 0.0
    return VALUE_RESOLUTION * abs(reference)


def judge(
    reference: Sequence[dict[str, float]],
    half_step: Sequence[dict[str, float]],
    rate: Sequence[dict[str, float]],
    bars: BarsConfig,
    intervals: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Each figure of the runs (one dict per seed, :func:`flight_figures`): the reference's
    and the rate's mean and scatter, the noise (the module's note; ``intervals``: half the
    95 % interval of the NEES and NIS by name) and whether the rate stayed inside it."""
    out: dict[str, Any] = {}
    for name in reference[0]:
        a = np.array([r[name] for r in reference])
        f = np.array([r.get(name, math.nan) for r in half_step])
        b = np.array([r.get(name, math.nan) for r in rate])
        res = (intervals or {}).get(name.split(" ")[-1], resolution(name, bars, a.mean()))
        noise = max(NOISE_STDS * max(a.std(), b.std()), abs(f.mean() - a.mean()), res)
        moved = b.mean() - a.mean()
        out[name] = {
            "reference_mean": float(a.mean()),
            "reference_std": float(a.std()),
            "half_step_mean": float(f.mean()),
            "rate_mean": float(b.mean()),
            "rate_std": float(b.std()),
            "noise": float(noise),
            "within_noise": bool(np.isfinite(moved) and abs(moved) <= noise),
        }
    return out


def compare_rates(setup: Setup, rate_hz: float, seeds: Sequence[int]) -> dict[str, Any]:
    """The scenario on ``seeds`` in lockstep, in lockstep at half the physics step, and at
    ``rate_hz``; :func:`judge` of every figure."""
    lockstep = with_autopilot_rate(setup, None)
    physics_hz = round(1e6 / setup.aero.dt_us)
    runs = {
        "reference": lockstep,
        "half_step": with_physics_rate(lockstep, 2 * physics_hz),
        "rate": with_autopilot_rate(setup, rate_hz),
    }
    flown = {k: [flight_figures(s, seed) for seed in seeds] for k, s in runs.items()}
    intervals = {
        k: float(np.mean([r[f"estimator {k}_half_interval"] for r in flown["reference"]]))
        for k in ("nees_mean", "nis_mean")
    }
    for r in (r for v in flown.values() for r in v):
        for k in ("nees_mean", "nis_mean"):
            r.pop(f"estimator {k}_half_interval")
    figures = judge(
        flown["reference"], flown["half_step"], flown["rate"], setup.twin.bars, intervals
    )
    return {
        "physics_hz": physics_hz,
        "rate_hz": rate_hz,
        "seeds": list(seeds),
        "figures": figures,
        "all_within_noise": all(f["within_noise"] for f in figures.values()),
    }
