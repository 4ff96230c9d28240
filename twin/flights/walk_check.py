"""``twin legs check``: a walking policy held to its acceptance in the twin's own flight.

Each seed of ``bars.walking.seeds`` flies the default scenario (``twin fly``: the JSBSim plant,
the mocap and the Kalman filter, the policy in the loop) in the ``measured`` loop, where the bars
hold, and in the ``shadow`` loop, reported beside it (a ``+body`` policy observes the airframe
and runs in the measured loop only); the same seeds fly the range scenario (``bars.range``,
issue 29: the speeds from 0.25 to 1.5 m/s and turns both ways); then ``twin legs eval`` scores
the same policy in the paper's env.  Every bar is a figure of a flight's ``summary.json``, in
three groups, each reported on its own:

- ``walking`` (issue 9): the default scenario's ``bars.walking.segments`` against
  ``bars.walking`` (``configs/twin.yaml``), the estimator's consistency, RMSE and lag over the
  flight (``summary['estimator']['consistency']``, ``twin.flights.estimator_check``) against
  ``bars.estimator``, its NEES and NIS intervals holding for the check's measured flights
  together (their figures pooled over them reported beside), and the paper env's return;
- ``range``: the same bars over the range scenario's ``bars.range.segments``;
- ``gait`` (issue 29): a natural gait in the barred segments of both scenarios against
  ``bars.gait``: the swing foot's height, the stride against dynamic similarity, the cadence
  rising with speed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

from legs.env import observation_parts
from twin.config import load
from twin.errors import InputError
from twin.flights.estimator_check import estimator_bars, for_flights, pooled
from twin.scenario import Scenario
from twin.settings import EstimatorBarsConfig, GaitBarsConfig, Setup, WalkingBarsConfig

LOOPS = ("measured", "shadow")
# the groups of bars, each reported on its own; a bar's name starts with its group's (but the
# walking group's, as they were before the others)
GROUPS = ("walking", "range", "gait")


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


def range_setup(setup: Setup) -> Setup:
    """``setup`` flying ``bars.range.scenario`` (relative to the twin's file), each of
    ``bars.range.segments`` a segment of it, or bad input."""
    rng = setup.twin.bars.range
    path = setup.source.parent / rng.scenario
    if not path.is_file():
        raise InputError(f"{setup.source}: bars.range.scenario: {path} not found")
    scenario = load(path, Scenario)
    names = {s.name for s in scenario.segments}
    for name in rng.segments:
        if name not in names:
            raise InputError(
                f"{setup.source}: bars.range.segments: {name!r} is not a segment of {path}"
            )
    return dataclasses.replace(setup, scenario=scenario)


def _le(x: float | None, bar: float) -> bool:
    """``x <= bar``; a figure the flight could not give (no steps: None or NaN) fails."""
    return x is not None and math.isfinite(x) and x <= bar


def _ge(x: float | None, bar: float) -> bool:
    """``x >= bar``; a figure the flight could not give fails."""
    return x is not None and math.isfinite(x) and x >= bar


def _rises(points: list[tuple[float, float | None]]) -> bool:
    """The figures of (speed, figure) pairs rise strictly with the speed, every one known."""
    ys = [y for _, y in sorted(points, key=lambda p: p[0])]
    known = all(y is not None and math.isfinite(y) for y in ys)
    return known and all(b > a for a, b in zip(ys, ys[1:], strict=False))


def _flown(segs: dict[str, dict[str, Any]], name: str) -> dict[str, Any] | None:
    """The summary of segment ``name`` if the flight reached its steady part."""
    s = segs.get(name)
    return s if s is not None and s.get("window_s") else None


def flight_bars(
    summary: dict[str, Any],
    bars: WalkingBarsConfig,
    estimator: EstimatorBarsConfig,
    segments: list[str] | None = None,
    flights: int = 1,
) -> dict[str, bool]:
    """Each bar of one flight (a ``twin fly`` summary with the estimator's consistency),
    named as the table prints it, over ``segments`` (default: ``bars.segments``); the stride
    rises with speed over the straight ones.  ``flights``: how many flights the check judges
    together (the estimator's intervals, ``estimator_check.for_flights``)."""
    segs = {s["name"]: s for s in summary["segments"]}
    out = {"completed": bool(summary["completed"])}
    strides = []
    every = True
    for name in bars.segments if segments is None else segments:
        s = _flown(segs, name)
        if s is None:
            out[f"{name} flown"] = False
            every = False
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
        if not s.get("yaw_rate_dps"):
            strides.append((s["speed_mps"], s["stride_m"]))
    out["stride rises with speed"] = every and _rises(strides)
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
    figs = for_flights(summary["estimator"].get("consistency") or {}, flights)
    out |= estimator_bars(figs, estimator)
    return {k: bool(v) for k, v in out.items()}


def gait_bars(
    summary: dict[str, Any], scenario: Scenario, segments: list[str], gait: GaitBarsConfig
) -> dict[str, bool]:
    """Issue 29's natural gait in one flight of ``scenario``, over ``segments``: in each, the
    swing foot's median height and the stride against dynamic similarity (a segment not flown,
    or not in the scenario, fails both); over the straight ones the cadence rising with speed,
    and its ratio between ``gait.cadence_ratio``'s speeds where the segments have both."""
    segs = {s["name"]: s for s in summary["segments"]}
    plan = {s.name: s for s in scenario.segments}
    out: dict[str, bool] = {}
    cadence: dict[float, float | None] = {}
    every = True
    for name in segments:
        s, seg = _flown(segs, name), plan.get(name)
        if s is None or seg is None:
            out[f"{name} swing height"] = out[f"{name} stride vs similarity"] = False
            every = False
            continue
        bar = gait.swing_height_median_m.at(seg.speed_mps)
        out[f"{name} swing height"] = _ge(s["swing_height_m"]["median"], bar)
        out[f"{name} stride vs similarity"] = _ge(
            s["stride_vs_similarity"], gait.stride_vs_similarity
        )
        if seg.yaw_rate_dps == 0.0:
            cadence[seg.speed_mps] = s["cadence_hz"]
    out["cadence rises with speed"] = every and _rises(list(cadence.items()))
    ratio = gait.cadence_ratio
    slow, fast = ratio.speeds_mps
    straight = {plan[n].speed_mps for n in segments if n in plan and plan[n].yaw_rate_dps == 0.0}
    if slow in straight and fast in straight:
        c0, c1 = cadence.get(slow), cadence.get(fast)
        held = c0 is not None and c1 is not None and _ge(c1, ratio.at_least * c0) and c0 > 0
        out[f"cadence at {fast:g} m/s >= {ratio.at_least:g}x at {slow:g}"] = held
    return {k: bool(v) for k, v in out.items()}


def _row(summary: dict[str, Any], segments: list[str], flights: int) -> dict[str, Any]:
    """What the table shows of one flight: its barred segments' figures and the end."""
    segs = {s["name"]: s for s in summary["segments"]}
    keep = (
        "stance_foot_speed_median_mps",
        "midstance_foot_speed_mean_mps",
        "stance_foot_speed_mean_mps",
        "airborne_frac",
        "duty_left",
        "duty_right",
        "stride_m",
        "stride_vs_similarity",
        "cadence_hz",
        "touchdown_ahead_m",
        "liftoff_ahead_m",
        "velocity_rmse_mps",
    )
    walking = {}
    for name in segments:
        s = _flown(segs, name)
        if s is not None:
            walking[name] = {k: s[k] for k in keep} | {
                "airframe_pitch_max_abs_deg": s["airframe_pitch_deg"]["max_abs"],
                "hip_height_error_p95_m": s["hip_height_error_m"]["p95"],
                "swing_height_median_m": s["swing_height_m"]["median"],
                "swing_height_p10_m": s["swing_height_m"]["p10"],
            }
    return {
        "completed": summary["completed"],
        "lost_at_s": summary["lost_at_s"],
        "lost_reason": summary["lost_reason"],
        "peak_tether_load_weights": summary["peak_tether_load_n"] / summary["weight_n"],
        "stop_both_feet_down_frac": summary["end"]["both_feet_down_frac"],
        "velocity_rmse_max_mps": max(s["velocity_rmse_mps"] for s in summary["segments"]),
        "estimator": for_flights(summary["estimator"].get("consistency") or {}, flights) or None,
        "segments": walking,
    }


def _fly_scenario(
    setup: Setup,
    segments: list[str],
    observation: str,
    fly_one: Callable[[Setup, int, str], dict[str, Any]],
    on_progress: Callable[[str], None],
    label: str,
    together: int,
) -> tuple[dict[str, Any], list[tuple[int, dict[str, Any], dict[str, bool]]]]:
    """Each seed of ``bars.walking.seeds`` flown in each loop: the table's runs by loop, and
    the measured loop's seed, summary and flight bars (``together``: the measured flights the
    check judges together)."""
    w = setup.twin.bars.walking
    body = observation_parts(observation)[1]
    flights: dict[str, Any] = {}
    measured = []
    for loop in LOOPS:
        if loop == "shadow" and body:
            flights[loop] = "not flown: a +body policy observes the airframe (measured loop only)"
            continue
        runs = []
        for seed in w.seeds:
            summary = fly_one(_with_loop(setup, loop), seed, f"{label}_{loop}_seed{seed}")
            held = flight_bars(summary, w, setup.twin.bars.estimator, segments, together)
            runs.append({"seed": seed} | _row(summary, segments, together) | {"bars": held})
            if loop == "measured":
                measured.append((seed, summary, held))
            on_progress(f"{label}, {loop} loop, seed {seed}: {sum(held.values())}/{len(held)} bars")
        flights[loop] = runs
    return flights, measured


def group_of(bar: str) -> str:
    """The group (:data:`GROUPS`) a bar of ``twin legs check``'s summary belongs to."""
    head = bar.split(" ", 1)[0]
    return head if head in GROUPS[1:] else GROUPS[0]


def check_walking(
    setup: Setup,
    *,
    observation: str,
    fly_one: Callable[[Setup, int, str], dict[str, Any]],
    paper_eval: Callable[[], dict[str, Any]],
    on_progress: Callable[[str], None] = lambda _: None,
    range_: Setup | None = None,
) -> dict[str, Any]:
    """The summary of ``twin legs check``.  ``observation``: the policy's (its export's
    kind); ``fly_one(setup, seed, name)`` flies one flight and returns its ``twin fly``
    summary (``name`` its file's: ``flight_<loop>_seed<N>``, ``range_<loop>_seed<N>``);
    ``paper_eval()`` the policy's ``twin legs eval`` summary in the paper env; ``range_``: the
    set-up flying the range scenario (:func:`range_setup`), or None to leave it out."""
    bars = setup.twin.bars
    checks: dict[str, bool] = {}
    gait: dict[str, bool] = {}
    segs = bars.walking.segments
    # the measured flights, whose estimator's intervals hold together
    n = len(bars.walking.seeds) * (1 if range_ is None else 2)
    flights, measured = _fly_scenario(setup, segs, observation, fly_one, on_progress, "flight", n)
    judged = [summary for _, summary, _ in measured]
    for seed, summary, held in measured:
        checks |= {f"seed {seed}: {k}": v for k, v in held.items()}
        for k, v in gait_bars(summary, setup.scenario, segs, bars.gait).items():
            gait[f"gait default seed {seed}: {k}"] = v
    ranged: dict[str, Any] | str = "not flown"
    if range_ is not None:
        segs = bars.range.segments
        r_flights, r_measured = _fly_scenario(
            range_, segs, observation, fly_one, on_progress, "range", n
        )
        judged += [summary for _, summary, _ in r_measured]
        ranged = {"scenario": bars.range.scenario, "flights": r_flights}
        for seed, summary, held in r_measured:
            checks |= {f"range seed {seed}: {k}": v for k, v in held.items()}
            for k, v in gait_bars(summary, range_.scenario, segs, bars.gait).items():
                gait[f"gait range seed {seed}: {k}"] = v
    pool = pooled(
        [s["estimator"].get("consistency") or {} for s in judged],
        bars.estimator.interval_probability,
    )
    paper = paper_eval()
    on_progress("paper env done")
    checks["paper env return"] = paper["return_pct"] >= bars.walking.paper_return_pct
    checks |= gait
    groups = {}
    for g in GROUPS:
        mine = [v for k, v in checks.items() if group_of(k) == g]
        if mine:
            groups[g] = {"all": all(mine), "held": sum(mine), "bars": len(mine)}
    return {
        "policy": str(setup.policy_path),
        "observation": observation,
        "flights": flights,
        "range": ranged,
        "estimator": pool,
        "paper_env": {
            k: paper[k] for k in ("return_pct", "speeds", "return_lost_by_speed", "stops")
        },
        "bars": checks,
        "groups": groups,
        "all": all(checks.values()),
    }


def check_policy(
    setup: Setup,
    observation: str,
    *,
    episodes: int,
    write_json: Callable[[str, dict[str, Any]], Any] = lambda _n, _s: None,
    on_progress: Callable[[str], None] = lambda _: None,
    with_range: bool = True,
) -> dict[str, Any]:
    """``twin legs check`` of ``setup``'s policy (an ``observation`` export): each seed's
    ``twin fly`` of the default scenario and (``with_range``) of the range scenario (each
    summary given to ``write_json(name, summary)``) and the paper env's return over
    ``episodes`` Algorithm-2 episodes; the summary of :func:`check_walking`."""
    from legs.evaluate import evaluate
    from legs.export import NumpyPolicy
    from twin.flights.estimator_check import add_to_summary
    from twin.flights.fly import fly, summarise

    def fly_one(s: Setup, seed: int, name: str) -> dict:
        twin, rec = fly(s, seed=seed)
        summary = summarise(s, twin, rec, seed=seed, compare=False)
        add_to_summary(summary, rec, s.twin.bars.estimator)
        write_json(name, summary)
        return summary

    # the paper's env as `twin legs eval` has it: the legs' file as written, without the
    # twin's servo settings (those are the robot's, not the paper's body), on the paper's
    # episodes: Algorithm 2 from rest (a file's start_max_mps is a training setting, and
    # episodes that start at speed stop less often)
    legs_env = setup.paper_legs.env
    motion = legs_env.body_motion.model_copy(update={"start_max_mps": 0.0})
    paper_legs = setup.paper_legs.model_copy(
        update={"env": legs_env.model_copy(update={"body_motion": motion})}
    )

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
        range_=range_setup(setup) if with_range else None,
    )
