"""``twin legs check``: a walking policy held to issue 9's acceptance in the twin's own flight.

Each seed of ``bars.walking.seeds`` flies the scenario (``twin fly``: the JSBSim plant, the mocap
and the Kalman filter, the policy in the loop) in the ``measured`` loop, where the bars hold,
and in the ``shadow`` loop, reported beside it (a ``+body`` policy observes the airframe and
runs in the measured loop only); then ``twin legs eval`` scores the same policy in the paper's
env.  Every bar is a figure of a flight's ``summary.json`` against ``bars.walking``
(``configs/twin.yaml``), and the estimator's consistency, RMSE and lag over the flight
(``summary['estimator']['consistency']``, ``twin.flights.estimator_check``) against
``bars.estimator``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

from legs.env import observation_parts
from twin.flights.estimator_check import estimator_bars
from twin.settings import EstimatorBarsConfig, Setup, WalkingBarsConfig

LOOPS = ("measured", "shadow")


def _with_loop(setup: Setup, loop: str) -> Setup:
    """``setup`` in ``loop``; a policy that stands the legs, and ramped targets, run in the
    measured loop only (the shadow stands in the zero posture and streams its own joints)."""
    pol = setup.twin.policy
    if loop != "measured":
        pol = pol.model_copy(update={"stand": "zero_pose", "targets": "hold"})
    pol = pol.model_copy(update={"joint_angles": loop})
    return dataclasses.replace(setup, twin=setup.twin.model_copy(update={"policy": pol}))


def with_seeds(setup: Setup, seeds: list[int]) -> Setup:
    """``setup`` with ``bars.walking.seeds`` at ``seeds`` (``twin legs check --seeds``)."""
    walking = setup.twin.bars.walking.model_copy(update={"seeds": list(seeds)})
    bars = setup.twin.bars.model_copy(update={"walking": walking})
    return dataclasses.replace(setup, twin=setup.twin.model_copy(update={"bars": bars}))


def _le(x: float | None, bar: float) -> bool:
    """``x <= bar``; a figure the flight could not give (no steps: None or NaN) fails."""
    return x is not None and math.isfinite(x) and x <= bar


def flight_bars(
    summary: dict[str, Any], bars: WalkingBarsConfig, estimator: EstimatorBarsConfig
) -> dict[str, bool]:
    """Each bar of one flight (a ``twin fly`` summary with the estimator's consistency),
    named as the table prints it."""
    segs = {s["name"]: s for s in summary["segments"]}
    out = {"completed": bool(summary["completed"])}
    strides = []
    for name in bars.segments:
        s = segs.get(name)
        if s is None or not s.get("window_s"):
            out[f"{name} flown"] = False
            continue
        out[f"{name} stance median"] = _le(
            s["stance_foot_speed_median_mps"], bars.stance_foot_speed_median_mps
        )
        out[f"{name} mid-stance mean"] = _le(
            s["midstance_foot_speed_mean_mps"], bars.midstance_foot_speed_mean_mps
        )
        out[f"{name} stance mean"] = _le(
            s["stance_foot_speed_mean_mps"], bars.stance_foot_speed_mean_mps
        )
        out[f"{name} both feet off"] = _le(s["airborne_frac"], bars.both_feet_off_frac)
        out[f"{name} pitch"] = _le(s["airframe_pitch_deg"]["max_abs"], bars.airframe_pitch_deg)
        out[f"{name} hip height p95"] = _le(
            s["hip_height_error_m"]["p95"], bars.hip_height_error_p95_m
        )
        strides.append(s["stride_m"])
    known = [x for x in strides if x is not None and math.isfinite(x)]
    out["stride rises with speed"] = len(known) == len(bars.segments) and all(
        b > a for a, b in zip(known, known[1:], strict=False)
    )
    out["peak tether load"] = _le(
        summary["peak_tether_load_n"], bars.peak_tether_load_weights * summary["weight_n"]
    )
    out["stop: both feet down"] = summary["completed"] and (
        summary["end"]["both_feet_down_frac"] >= bars.stop_both_feet_down_frac
    )
    out["velocity RMSE, every segment"] = all(
        _le(s["velocity_rmse_mps"], bars.segment_velocity_rmse_mps) for s in summary["segments"]
    )
    # a summary without the figures (not made by `twin legs check`) fails them
    out |= estimator_bars(summary["estimator"].get("consistency") or {}, estimator)
    return {k: bool(v) for k, v in out.items()}


def _row(summary: dict[str, Any], bars: WalkingBarsConfig) -> dict[str, Any]:
    """What the table shows of one flight: its walking segments' figures and the end."""
    segs = {s["name"]: s for s in summary["segments"]}
    keep = (
        "stance_foot_speed_median_mps",
        "midstance_foot_speed_mean_mps",
        "stance_foot_speed_mean_mps",
        "airborne_frac",
        "duty_left",
        "duty_right",
        "stride_m",
        "touchdown_ahead_m",
        "liftoff_ahead_m",
        "velocity_rmse_mps",
    )
    walking = {}
    for name in bars.segments:
        s = segs.get(name)
        if s is not None and s.get("window_s"):
            walking[name] = {k: s[k] for k in keep} | {
                "airframe_pitch_max_abs_deg": s["airframe_pitch_deg"]["max_abs"],
                "hip_height_error_p95_m": s["hip_height_error_m"]["p95"],
            }
    return {
        "completed": summary["completed"],
        "lost_at_s": summary["lost_at_s"],
        "lost_reason": summary["lost_reason"],
        "peak_tether_load_weights": summary["peak_tether_load_n"] / summary["weight_n"],
        "stop_both_feet_down_frac": summary["end"]["both_feet_down_frac"],
        "velocity_rmse_max_mps": max(s["velocity_rmse_mps"] for s in summary["segments"]),
        "estimator": summary["estimator"].get("consistency"),
        "segments": walking,
    }


def check_walking(
    setup: Setup,
    *,
    observation: str,
    fly_one: Callable[[Setup, int], dict[str, Any]],
    paper_eval: Callable[[], dict[str, Any]],
    on_progress: Callable[[str], None] = lambda _: None,
) -> dict[str, Any]:
    """The summary of ``twin legs check``.  ``observation``: the policy's (its export's
    kind); ``fly_one(setup, seed)`` flies one flight and returns its ``twin fly`` summary;
    ``paper_eval()`` the policy's ``twin legs eval`` summary in the paper env."""
    bars = setup.twin.bars.walking
    body = observation_parts(observation)[1]
    flights: dict[str, Any] = {}
    checks: dict[str, bool] = {}
    for loop in LOOPS:
        if loop == "shadow" and body:
            flights[loop] = "not flown: a +body policy observes the airframe (measured loop only)"
            continue
        runs = []
        for seed in bars.seeds:
            summary = fly_one(_with_loop(setup, loop), seed)
            held = flight_bars(summary, bars, setup.twin.bars.estimator)
            runs.append({"seed": seed} | _row(summary, bars) | {"bars": held})
            if loop == "measured":
                checks |= {f"seed {seed}: {k}": v for k, v in held.items()}
            on_progress(f"{loop} loop, seed {seed}: {sum(held.values())}/{len(held)} bars")
        flights[loop] = runs
    paper = paper_eval()
    on_progress("paper env done")
    checks["paper env return"] = paper["return_pct"] >= bars.paper_return_pct
    return {
        "policy": str(setup.policy_path),
        "observation": observation,
        "flights": flights,
        "paper_env": {"return_pct": paper["return_pct"], "speeds": paper["speeds"]},
        "bars": checks,
        "all": all(checks.values()),
    }


def check_policy(
    setup: Setup,
    observation: str,
    *,
    episodes: int,
    write_json: Callable[[str, dict[str, Any]], Any] = lambda _n, _s: None,
    on_progress: Callable[[str], None] = lambda _: None,
) -> dict[str, Any]:
    """``twin legs check`` of ``setup``'s policy (an ``observation`` export): each seed's
    ``twin fly`` (its summary given to ``write_json(name, summary)``) and the paper env's
    return over ``episodes`` Algorithm-2 episodes; the summary of :func:`check_walking`."""
    from legs.evaluate import evaluate
    from legs.export import NumpyPolicy
    from twin.flights.estimator_check import add_to_summary
    from twin.flights.fly import fly, summarise

    def fly_one(s: Setup, seed: int) -> dict:
        twin, rec = fly(s, seed=seed)
        summary = summarise(s, twin, rec, seed=seed, compare=False)
        add_to_summary(summary, rec, s.twin.bars.estimator)
        write_json(f"flight_{s.twin.policy.joint_angles}_seed{seed}", summary)
        return summary

    # the paper's env as `twin legs eval` has it: the legs' file as written, without the
    # twin's servo settings (those are the robot's, not the paper's body)
    paper_legs = setup.paper_legs

    def paper_eval() -> dict:
        pol = NumpyPolicy.load(setup.policy_path)
        summary, _ = evaluate(
            pol, paper_legs, speeds_mps=paper_legs.eval.speeds_mps, episodes=episodes, seed=0
        )
        return summary

    return check_walking(
        setup,
        observation=observation,
        fly_one=fly_one,
        paper_eval=paper_eval,
        on_progress=on_progress,
    )
