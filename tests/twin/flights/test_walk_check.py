"""``twin legs check``: a walking policy against its acceptance in the twin's own flight.
The bars, one by one, on a flight's summary (issue 9's walking bars, issue 29's gait and range);
and the command end to end on short scenarios, where the paper-trained policy walks in the
paper's env but not in the twin's flight."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
import yaml
from flights import CHECK, PAPER_TWIN, REPO, run_twin, write_twin_config

from twin.config import load
from twin.errors import InputError
from twin.flights.estimator_check import for_flights, pooled
from twin.flights.walk_check import flight_bars, gait_bars, group_of, range_setup
from twin.onboard.consistency import chi2_mean_interval, inside
from twin.scenario import Scenario
from twin.settings import load_setup

SETUP = load_setup(PAPER_TWIN)
BARS = SETUP.twin.bars.walking
ESTIMATOR = SETUP.twin.bars.estimator
GAIT = SETUP.twin.bars.gait


def _segment(name: str, speed: float, stride: float) -> dict:
    """A walking segment whose every figure holds its bar."""
    return {
        "name": name,
        "speed_mps": speed,
        "window_s": 4.0,
        "steps": 8,
        "stance_foot_speed_median_mps": 0.005,
        "midstance_foot_speed_mean_mps": 0.01,
        "stance_foot_speed_mean_mps": 0.03,
        "airborne_frac": 0.01,
        "duty_left": 0.6,
        "duty_right": 0.6,
        "stride_m": stride,
        "touchdown_ahead_m": 0.05,
        "liftoff_ahead_m": -0.08,
        "airframe_pitch_deg": {"max_abs": 2.0, "std": 0.5},
        "hip_height_error_m": {"p95": 0.01},
        "velocity_rmse_mps": 0.004,
    }


def _natural(seg: dict, swing_m: float, vs_similarity: float, cadence_hz: float) -> dict:
    """``seg`` with the gait figures of issue 29."""
    p10 = 0.8 * swing_m
    return seg | {
        "swing_height_m": {"median": swing_m, "p10": p10},
        "stride_vs_similarity": vs_similarity,
        "cadence_hz": cadence_hz,
    }


def _walking_flight() -> dict:
    speeds = (0.5, 0.75, 1.0)
    segs = [_segment(n, v, 0.1 + v / 5) for n, v in zip(BARS.segments, speeds, strict=True)]
    return {
        "completed": True,
        "lost_at_s": None,
        "lost_reason": None,
        "weight_n": 18.3,
        "peak_tether_load_n": 30.0,
        "end": {"both_feet_down_frac": 1.0},
        "segments": [{"name": "takeoff", "window_s": 2.0, "velocity_rmse_mps": 0.002}, *segs],
        # the estimator over the walking part (twin.flights.estimator_check)
        "estimator": {
            "consistency": {
                "window": "walking",
                "interval_probability": 0.95,
                "velocity_rmse_mps": 0.0016,
                "velocity_lag_ms": 0.1,
                "nees_mean": 0.95,
                "nees_interval": [0.89, 1.12],
                "nees_samples": 600,
                "nis_mean": 3.0,
                "nis_interval": [2.91, 3.09],
                "nis_samples": 2800,
            }
        },
    }


def test_a_flight_that_walks_holds_every_bar() -> None:
    held = flight_bars(_walking_flight(), BARS, ESTIMATOR)
    assert all(held.values()), [k for k, v in held.items() if not v]
    assert len(held) == 1 + 6 * len(BARS.segments) + 4 + 4


@pytest.mark.parametrize(
    ("where", "key", "value", "bar"),
    [
        (1, "airborne_frac", 0.2, "walk_0.50 both feet off"),
        (2, "stance_foot_speed_median_mps", 0.02, "walk_0.75 stance median"),
        (3, "midstance_foot_speed_mean_mps", float("nan"), "walk_1.00 mid-stance mean"),
        (3, "airframe_pitch_deg", {"max_abs": 6.0}, "walk_1.00 pitch"),
        (1, "hip_height_error_m", {"p95": 0.03}, "walk_0.50 hip height p95"),
        (3, "stride_m", 0.1, "stride rises with speed"),
        (2, "stride_m", None, "stride rises with speed"),
        (0, "velocity_rmse_mps", 0.05, "velocity RMSE, every segment"),
    ],
)
def test_each_bar_fails_alone(where, key, value, bar) -> None:
    flight = copy.deepcopy(_walking_flight())
    flight["segments"][where][key] = value
    held = flight_bars(flight, BARS, ESTIMATOR)
    assert [k for k, v in held.items() if not v] == [bar]


@pytest.mark.parametrize(
    ("key", "value", "bar"),
    [
        ("nees_mean", 0.39, "estimator mean NEES inside its 95 % interval"),
        ("nis_mean", 3.2, "estimator mean NIS inside its 95 % interval"),
        ("velocity_lag_ms", 15.0, "estimator |lag| <= 10 ms"),
        ("velocity_rmse_mps", 0.025, "estimator velocity RMSE <= 0.02 m/s"),
    ],
)
def test_each_estimator_bar_fails_alone(key, value, bar) -> None:
    flight = copy.deepcopy(_walking_flight())
    flight["estimator"]["consistency"][key] = value
    held = flight_bars(flight, BARS, ESTIMATOR)
    assert [k for k, v in held.items() if not v] == [bar]
    # a summary that `twin legs check` did not make has no figures: they fail
    flight["estimator"] = {}
    assert sum(not v for v in flight_bars(flight, BARS, ESTIMATOR).values()) == 4


def _consistency(nees: float, nis: float = 3.0, n_eff: float = 176.0) -> dict:
    """A flight's estimator figures (its walking part), its intervals for itself at 95 %."""
    frames = 2800
    return _walking_flight()["estimator"]["consistency"] | {
        "nees_mean": nees,
        "nees_interval": list(chi2_mean_interval(1, n_eff)),
        "nees_samples": 600,
        "nees_effective_samples": n_eff,
        "nis_mean": nis,
        "nis_interval": list(chi2_mean_interval(3, frames)),
        "nis_samples": frames,
    }


def test_the_checks_flights_hold_their_intervals_together() -> None:
    """Sixteen 95 % intervals (NEES and NIS of eight flights) all hold for a consistent filter
    44 % of the time: each of a check's flights has the interval that keeps the family's at
    95 %; the flights pooled are reported, where a filter a little wrong on each shows."""
    flight = _walking_flight()
    # the held-out seed 5's figures (1.224, 176 effective samples): 2.1 sigma over the mean,
    # out of its own 95 % interval, inside the one for eight flights together
    flight["estimator"]["consistency"] = _consistency(1.224)
    alone = flight_bars(flight, BARS, ESTIMATOR)
    assert [k for k, v in alone.items() if not v] == [
        "estimator mean NEES inside its 95 % interval"
    ]
    together = flight_bars(flight, BARS, ESTIMATOR, flights=8)
    assert all(together.values())
    assert "estimator mean NEES inside its 95 % over the check's flights interval" in together
    figs = for_flights(flight["estimator"]["consistency"], 8)
    assert figs["interval_probability"] == pytest.approx(1 - 0.05 / 16)
    assert figs["family_probability"] == 0.95 and figs["flights"] == 8
    # a filter 1.2x overconfident (the NEES 1.44) is caught on the one flight
    flight["estimator"]["consistency"] = _consistency(1.44)
    held = flight_bars(flight, BARS, ESTIMATOR, flights=8)
    assert [k for k, v in held.items() if not v] == [
        "estimator mean NEES inside its 95 % over the check's flights interval"
    ]
    # the flights pooled (reported beside the bars): eight flights as the shipped walker's
    # seeds 0-7 (NEES 0.86-1.22) inside the 95 % interval of all their samples
    seeds = [1.020, 0.856, 1.054, 0.984, 1.025, 1.224, 1.037, 1.090]
    nis = [2.97, 3.02, 2.99, 3.03, 2.98, 2.92, 3.01, 3.00]
    pool = pooled([_consistency(e, s) for e, s in zip(seeds, nis, strict=True)], 0.95)
    assert pool["nees_mean"] == pytest.approx(np.mean(seeds))
    assert pool["nees_samples"] == 8 * 176 and pool["nis_samples"] == 8 * 2800
    assert pool["nees_interval"] == pytest.approx(chi2_mean_interval(1, 8 * 176))
    assert inside(pool["nees_mean"], pool["nees_interval"])
    assert inside(pool["nis_mean"], pool["nis_interval"])
    # a filter 6 % overconfident on every flight (NEES 1.12, each inside even its own 95 %
    # interval) shows there; so does an NIS 2 % low on each
    each = pooled([_consistency(1.12) for _ in seeds], 0.95)
    assert inside(1.12, chi2_mean_interval(1, 176)) and not inside(1.12, each["nees_interval"])
    low = pooled([_consistency(1.0, 2.94) for _ in seeds], 0.95)
    assert inside(2.94, chi2_mean_interval(3, 2800)) and not inside(2.94, low["nis_interval"])
    # a flight that gave no figures leaves none pooled
    assert math.isnan(pooled([_consistency(1.0), {}], 0.95)["nees_mean"])


def test_a_lost_flight_or_a_hard_stop_fails() -> None:
    flight = _walking_flight()
    flight["peak_tether_load_n"] = 2.5 * flight["weight_n"]
    flight["end"] = {"both_feet_down_frac": 0.9}
    held = flight_bars(flight, BARS, ESTIMATOR)
    assert [k for k, v in held.items() if not v] == ["peak tether load", "stop: both feet down"]
    lost = _walking_flight()
    lost["completed"] = False
    lost["segments"] = lost["segments"][:2]  # it came down in the first walking segment
    held = flight_bars(lost, BARS, ESTIMATOR)
    assert not held["completed"] and not held["walk_1.00 flown"]
    assert not held["stop: both feet down"] and not held["stride rises with speed"]


# the range scenario's barred segments: the straight ones rising in speed, then the turns
RANGE = load(PAPER_TWIN.parent / SETUP.twin.bars.range.scenario, Scenario)
RANGE_SEGMENTS = SETUP.twin.bars.range.segments


def _range_flight() -> dict:
    """A flight of the range scenario whose every figure holds its bar: the swing height
    20 mm at 0.25 m/s, 30 mm from 0.5; 0.6 of the similarity stride; the cadence 2 Hz at
    0.25 m/s, rising 0.2 Hz a step, at 1.5 m/s 1.36 times its 0.5 m/s figure."""
    plan = {s.name: s for s in RANGE.segments}
    flight = _walking_flight()
    segs = []
    for i, name in enumerate(RANGE_SEGMENTS):
        v, rate = plan[name].speed_mps, plan[name].yaw_rate_dps
        seg = _segment(name, v, 0.2 + v / 5) | {"yaw_rate_dps": rate}
        cadence = 2.0 + 0.2 * i if not rate else 1.0  # a turn's cadence is not compared
        segs.append(_natural(seg, 0.02 if v < 0.5 else 0.03, 0.6, cadence))
    flight["segments"] = [flight["segments"][0], *segs]
    return flight


def test_a_natural_gait_holds_every_gait_bar() -> None:
    held = gait_bars(_range_flight(), RANGE, RANGE_SEGMENTS, GAIT)
    assert all(held.values()), [k for k, v in held.items() if not v]
    # two bars a segment, the cadence rising, and its ratio (the range has 0.5 and 1.5 m/s)
    assert len(held) == 2 * len(RANGE_SEGMENTS) + 2
    assert "cadence at 1.5 m/s >= 1.2x at 0.5" in held
    # the default scenario has no 1.5 m/s segment: no ratio there
    walk = load(PAPER_TWIN.parent / SETUP.twin.files.scenario, Scenario)
    flight = _walking_flight()
    flight["segments"] = [
        _natural(s, 0.03, 0.6, 2.0 + s.get("speed_mps", 0)) for s in flight["segments"]
    ]
    held = gait_bars(flight, walk, BARS.segments, GAIT)
    assert all(held.values()) and len(held) == 2 * len(BARS.segments) + 1


@pytest.mark.parametrize(
    ("name", "key", "value", "bar"),
    [
        # 15 mm at 0.25 m/s, 25 mm from 0.5 (bars.gait.swing_height_median_m)
        ("walk_0.25", "swing_height_m", {"median": 0.014, "p10": 0.01}, "walk_0.25 swing height"),
        ("walk_0.50", "swing_height_m", {"median": 0.024, "p10": 0.02}, "walk_0.50 swing height"),
        ("turn_right_1.00", "swing_height_m", {"median": None}, "turn_right_1.00 swing height"),
        ("walk_1.25", "stride_vs_similarity", 0.49, "walk_1.25 stride vs similarity"),
        ("turn_left_0.50", "stride_vs_similarity", None, "turn_left_0.50 stride vs similarity"),
        ("walk_0.75", "cadence_hz", 1.0, "cadence rises with speed"),
    ],
)
def test_each_gait_bar_fails_alone(name, key, value, bar) -> None:
    flight = _range_flight()
    (seg,) = [s for s in flight["segments"] if s["name"] == name]
    seg[key] = value
    held = gait_bars(flight, RANGE, RANGE_SEGMENTS, GAIT)
    assert [k for k, v in held.items() if not v] == [bar]


def test_the_cadence_ratio_between_the_slow_and_the_fast_walk() -> None:
    flight = _range_flight()
    segs = {s["name"]: s for s in flight["segments"]}
    # rising, but at 1.5 m/s only 1.19 times the 0.5 m/s cadence
    segs["walk_1.50"]["cadence_hz"] = 1.19 * segs["walk_0.50"]["cadence_hz"]
    for name in ("walk_0.75", "walk_1.00", "walk_1.25"):
        segs[name]["cadence_hz"] = segs["walk_0.50"]["cadence_hz"] + 0.01
    segs["walk_1.00"]["cadence_hz"] += 0.01
    segs["walk_1.25"]["cadence_hz"] += 0.02
    held = gait_bars(flight, RANGE, RANGE_SEGMENTS, GAIT)
    assert [k for k, v in held.items() if not v] == ["cadence at 1.5 m/s >= 1.2x at 0.5"]


def test_a_flight_lost_early_fails_the_gait_of_what_it_did_not_fly() -> None:
    flight = _range_flight()
    flight["completed"] = False
    flight["segments"] = flight["segments"][:3]  # walk_0.25 and walk_0.50 flown
    held = gait_bars(flight, RANGE, RANGE_SEGMENTS, GAIT)
    assert held["walk_0.50 swing height"] and not held["walk_0.75 swing height"]
    assert not held["cadence rises with speed"]
    assert not held["cadence at 1.5 m/s >= 1.2x at 0.5"]


def test_the_range_is_held_to_the_walking_bars_and_its_stride_rises_on_the_straight() -> None:
    held = flight_bars(_range_flight(), BARS, ESTIMATOR, RANGE_SEGMENTS)
    assert all(held.values()), [k for k, v in held.items() if not v]
    assert len(held) == 1 + 6 * len(RANGE_SEGMENTS) + 4 + 4
    # the turns' strides do not enter the rise with speed; a straight segment's does
    flight = _range_flight()
    segs = {s["name"]: s for s in flight["segments"]}
    segs["turn_left_1.00"]["stride_m"] = 0.01
    assert all(flight_bars(flight, BARS, ESTIMATOR, RANGE_SEGMENTS).values())
    segs["walk_1.25"]["stride_m"] = 0.01
    held = flight_bars(flight, BARS, ESTIMATOR, RANGE_SEGMENTS)
    assert [k for k, v in held.items() if not v] == ["stride rises with speed"]


def test_bars_name_their_group() -> None:
    assert group_of("seed 0: walk_0.50 pitch") == "walking"
    assert group_of("paper env return") == "walking"
    assert group_of("range seed 3: turn_left_1.00 both feet off") == "range"
    assert group_of("gait range seed 1: walk_1.50 swing height") == "gait"


def test_a_range_segment_not_in_its_scenario_is_bad_input(tmp_path) -> None:
    import dataclasses

    bad = SETUP.twin.bars.range.model_copy(update={"segments": ["walk_0.25", "walk_9.00"]})
    twin = SETUP.twin.model_copy(update={"bars": SETUP.twin.bars.model_copy(update={"range": bad})})
    with pytest.raises(InputError, match=r"bars\.range\.segments: 'walk_9.00' is not a segment"):
        range_setup(dataclasses.replace(SETUP, twin=twin))
    gone = SETUP.twin.bars.range.model_copy(update={"scenario": "scenarios/nope.yaml"})
    twin = SETUP.twin.model_copy(
        update={"bars": SETUP.twin.bars.model_copy(update={"range": gone})}
    )
    with pytest.raises(InputError, match=r"bars\.range\.scenario: .*nope.yaml not found"):
        range_setup(dataclasses.replace(SETUP, twin=twin))
    assert range_setup(SETUP).scenario.name == "range"


# the bars' three walking segments, short
SCENARIO = CHECK


def test_check_of_the_paper_trained_policy(tmp_path) -> None:
    scen = tmp_path / "check.yaml"
    scen.write_text(yaml.safe_dump(SCENARIO))
    out = tmp_path / "c"
    res = run_twin(
        "legs", "check", "--config", str(PAPER_TWIN), "--scenario", str(scen), "--seeds", "0",
        "--episodes", "1", "--no-range", "--out", str(out), "--json", cwd=tmp_path,
    )  # fmt: skip
    # the shipped policy, trained on the paper's body that cannot be pushed, does not walk in
    # the twin's flight (issue 9): the check says so with exit code 1
    assert res.returncode == 1, res.stderr
    s = json.loads(res.stdout)
    assert s == json.loads((out / "summary.json").read_text())
    assert s["all"] is False
    assert s["bars"]["paper env return"] is True  # it walks where it was trained
    assert s["paper_env"]["return_pct"] >= BARS.paper_return_pct
    # both loops flown, each flight's summary kept; in the measured loop its hip torques tip
    # the airframe over (measured: lost at 2.1 s), in the shadow loop its feet are off the
    # ground most of the time (measured: 70-88 %)
    for loop in ("measured", "shadow"):
        (run,) = s["flights"][loop]
        flight = json.loads((out / f"flight_{loop}_seed0.json").read_text())
        assert run["seed"] == 0 and run["completed"] == flight["completed"]
        assert run["bars"] == flight_bars(flight, BARS, ESTIMATOR)
        # the estimator's figures of the flight, in its summary and the check's row
        assert run["estimator"] == flight["estimator"]["consistency"]
        assert run["estimator"]["nees_samples"] > 0
    shadow = s["flights"]["shadow"][0]
    assert shadow["completed"] and set(shadow["segments"]) == set(BARS.segments)
    assert not shadow["bars"]["walk_0.50 both feet off"]
    # only the measured loop is held to the bars
    measured = s["flights"]["measured"][0]["bars"]
    assert {k for k in s["bars"] if k.startswith("seed")} == {f"seed 0: {k}" for k in measured}
    assert not all(measured.values())


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("--seeds", "0,x"), "--seeds"),
        (("--episodes", "0"), "--episodes"),
        (("--policy", "nope.npz"), "--policy"),
        (("--held-out", "--seeds", "4"), "--held-out"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, says) -> None:
    res = run_twin("legs", "check", *args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert res.returncode == 2
    assert says in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()  # nothing written


def test_the_paper_env_is_the_legs_file_not_the_robots_servos(tmp_path) -> None:
    # a robot whose servos are set soft: its flights fly them, the paper's env stays the
    # paper's; and a legs file that trains on episodes started at speed: the paper's env runs
    # the paper's episodes, from rest
    from legs.evaluate import evaluate
    from legs.export import NumpyPolicy

    legs_yaml = tmp_path / "legs_start.yaml"
    legs_yaml.write_text(
        yaml.safe_dump(
            {
                "base": str(REPO / "configs" / "legs.yaml"),
                "env": {"body_motion": {"start_max_mps": 1.5}},
            }
        )
    )

    def soft_and_started(d: dict) -> None:
        d.update(servo={"kp_nm_per_rad": 10.0})
        d["files"]["legs"] = str(legs_yaml)

    twin_yaml = write_twin_config(tmp_path, soft_and_started)
    scen = tmp_path / "check.yaml"
    scen.write_text(yaml.safe_dump(SCENARIO))
    res = run_twin(
        "legs", "check", "--config", str(twin_yaml), "--scenario", str(scen), "--seeds", "0",
        "--episodes", "1", "--no-range", "--out", str(tmp_path / "c"), "--json", cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 1, res.stderr
    s = json.loads(res.stdout)
    setup = load_setup(PAPER_TWIN)
    want, _ = evaluate(
        NumpyPolicy.load(setup.policy_path), setup.paper_legs,
        speeds_mps=setup.legs.eval.speeds_mps, episodes=1, seed=0,
    )  # fmt: skip
    assert s["paper_env"]["return_pct"] == pytest.approx(want["return_pct"], abs=1e-9)
    assert s["paper_env"]["return_lost_by_speed"] == want["return_lost_by_speed"]
    assert s["paper_env"]["stops"] == want["stops"]


# a range of one straight segment and one turn, short: the check scenario's first walking
# segment, a turn, its stop
_TURN = {"name": "turn_left_0.50", "duration_s": 2.0, "speed_mps": 0.5, "yaw_rate_dps": 20.0}
RANGE_SHORT = CHECK | {
    "name": "range_short",
    "description": "take off, walk at 0.5 m/s, turn left, stop",
    "segments": [*CHECK["segments"][:2], _TURN, CHECK["segments"][-1]],
}


def test_check_flies_the_range_beside_the_default_and_groups_the_bars(tmp_path) -> None:
    # the default twin (the coupled walker, measured loop only) with a short range
    scen, rng = tmp_path / "check.yaml", tmp_path / "range.yaml"
    scen.write_text(yaml.safe_dump(SCENARIO))
    rng.write_text(yaml.safe_dump(RANGE_SHORT))
    names = ["walk_0.50", "turn_left_0.50"]
    twin_yaml = write_twin_config(
        tmp_path,
        lambda d: d["bars"].update(range={"scenario": str(rng), "segments": names}),
        name="twin.yaml",
    )
    out = tmp_path / "c"
    res = run_twin(
        "legs", "check", "--config", str(twin_yaml), "--scenario", str(scen), "--seeds", "0",
        "--episodes", "1", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode in (0, 1), res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["range"]["scenario"] == str(rng)
    (run,) = s["range"]["flights"]["measured"]
    flight = json.loads((out / "range_measured_seed0.json").read_text())
    assert flight["scenario"] == "range_short"
    assert (out / "flight_measured_seed0.json").is_file()  # the default scenario's, as before
    # the range's segments with their gait figures, held to the walking bars
    assert set(run["segments"]) == set(names)
    turn = run["segments"]["turn_left_0.50"]
    assert {"swing_height_median_m", "swing_height_p10_m", "stride_vs_similarity"} <= set(turn)
    # (two measured flights, the estimator's intervals holding for both together)
    assert run["bars"] == flight_bars(flight, BARS, ESTIMATOR, names, 2)
    assert run["estimator"] == for_flights(flight["estimator"]["consistency"], 2)
    assert s["estimator"]["flights"] == 2  # the two pooled, reported
    assert "estimator over the 2 measured flights (reported" in res.stdout
    ranged = {k.removeprefix("range seed 0: ") for k in s["bars"] if group_of(k) == "range"}
    assert ranged == set(run["bars"])
    # the gait of both scenarios, in its own group
    rng_scen = Scenario(**RANGE_SHORT)
    want = gait_bars(flight, rng_scen, names, GAIT)
    assert {k: s["bars"][f"gait range seed 0: {k}"] for k in want} == want
    assert "gait default seed 0: walk_1.00 stride vs similarity" in s["bars"]
    assert list(s["groups"]) == ["walking", "range", "gait"]
    for g, figures in s["groups"].items():
        mine = [v for k, v in s["bars"].items() if group_of(k) == g]
        assert figures == {"all": all(mine), "held": sum(mine), "bars": len(mine)}
    assert s["all"] == all(g["all"] for g in s["groups"].values())
    assert (res.returncode == 0) == s["all"]
    # the table: both scenarios, then each group's line
    for line in ("default scenario:", f"range scenario ({rng}):", "bars, walking", "bars, gait"):
        assert line in res.stdout
    assert " turn_left_0.50 " in res.stdout
