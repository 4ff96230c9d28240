"""``twin legs check``: a walking policy against issue 9's acceptance in the twin's own flight.
The bars, one by one, on a flight's summary; and the command end to end on a short scenario,
where the paper-trained policy walks in the paper's env but not in the twin's flight."""

from __future__ import annotations

import copy
import json

import pytest
import yaml
from flights import PAPER_TWIN, run_twin, write_twin_config

from twin.flights.walk_check import flight_bars
from twin.settings import load_setup

BARS = load_setup(PAPER_TWIN).twin.bars.walking
ESTIMATOR = load_setup(PAPER_TWIN).twin.bars.estimator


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


# the bars' three walking segments, short
SCENARIO = {
    "name": "check",
    "description": "take off, walk at the bars' three speeds, stop",
    "accel_mps2": 0.5,
    "climb_mps": 0.05,
    "settle_s": 0.5,
    "segments": [
        {"name": "takeoff", "duration_s": 1.0, "speed_mps": 0.0, "legs": "stand"},
        {"name": "walk_0.50", "duration_s": 2.0, "speed_mps": 0.5},
        {"name": "walk_0.75", "duration_s": 1.5, "speed_mps": 0.75},
        {"name": "walk_1.00", "duration_s": 1.5, "speed_mps": 1.0},
        {"name": "stop", "duration_s": 2.0, "speed_mps": 0.0, "legs": "stand"},
    ],
}


def test_check_of_the_paper_trained_policy(tmp_path) -> None:
    scen = tmp_path / "check.yaml"
    scen.write_text(yaml.safe_dump(SCENARIO))
    out = tmp_path / "c"
    res = run_twin(
        "legs", "check", "--config", str(PAPER_TWIN), "--scenario", str(scen), "--seeds", "0",
        "--episodes", "1", "--out", str(out), "--json", cwd=tmp_path,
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
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, says) -> None:
    res = run_twin("legs", "check", *args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert res.returncode == 2
    assert says in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()  # nothing written


def test_the_paper_env_is_the_legs_file_not_the_robots_servos(tmp_path) -> None:
    # a robot whose servos are set soft: its flights fly them, the paper's env stays the paper's
    from legs.evaluate import evaluate
    from legs.export import NumpyPolicy

    twin_yaml = write_twin_config(tmp_path, lambda d: d.update(servo={"kp_nm_per_rad": 10.0}))
    scen = tmp_path / "check.yaml"
    scen.write_text(yaml.safe_dump(SCENARIO))
    res = run_twin(
        "legs", "check", "--config", str(twin_yaml), "--scenario", str(scen), "--seeds", "0",
        "--episodes", "1", "--out", str(tmp_path / "c"), "--json", cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 1, res.stderr
    s = json.loads(res.stdout)
    setup = load_setup(PAPER_TWIN)
    want, _ = evaluate(
        NumpyPolicy.load(setup.policy_path), setup.paper_legs,
        speeds_mps=setup.legs.eval.speeds_mps, episodes=1, seed=0,
    )  # fmt: skip
    assert s["paper_env"]["return_pct"] == pytest.approx(want["return_pct"], abs=1e-9)
