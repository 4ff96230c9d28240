"""The velocity estimator's bars in a flight (``twin.flights.estimator_check``): each bar on its
own figures, and ``twin fly --check`` end to end on a short flight, where the summary's
figures are those of the flight's record and a bar that fails exits 1."""

from __future__ import annotations

import copy
import json
import math

import pytest
from flights import PAPER_TWIN, fly_short, write_twin_config

from twin.flights.estimator_check import consistency_line, estimator_bars
from twin.onboard.consistency import inside
from twin.settings import load_setup

BARS = load_setup(PAPER_TWIN).twin.bars.estimator

GOOD = {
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


def test_the_bars_are_the_configs() -> None:
    assert BARS.interval_probability == 0.95
    assert BARS.velocity_lag_ms == 10.0 and BARS.velocity_rmse_mps == 0.02
    held = estimator_bars(GOOD, BARS)
    assert len(held) == 4 and all(held.values()), held


@pytest.mark.parametrize(
    ("key", "value", "bar"),
    [
        ("nees_mean", 0.39, "NEES"),  # main's filter on the default flight: conservative
        ("nees_mean", 1.2, "NEES"),
        ("nees_mean", None, "NEES"),  # no samples (summary.json writes NaN as null)
        ("nis_mean", 2.82, "NIS"),
        ("nis_interval", [None, None], "NIS"),
        ("velocity_rmse_mps", 0.021, "RMSE"),
        ("velocity_lag_ms", -10.5, "lag"),  # early counts as much as late
        ("velocity_lag_ms", 12.0, "lag"),
        ("velocity_lag_ms", math.nan, "lag"),  # a lag that could not be told fails
    ],
)
def test_each_bar_fails_alone(key, value, bar) -> None:
    figs = copy.deepcopy(GOOD)
    figs[key] = value
    failed = [k for k, ok in estimator_bars(figs, BARS).items() if not ok]
    assert len(failed) == 1 and bar in failed[0], failed


def test_the_line_the_tables_print() -> None:
    line = consistency_line(GOOD)
    assert line.startswith("estimator (walking, 600 estimates, 2800 frames)")
    for part in ("RMSE 0.0016 m/s", "lag 0.1 ms", "NEES 0.95 [0.89, 1.12]", "NIS 3.00 [2.91, 3.09]",
                 "(95 %)"):  # fmt: skip
        assert part in line
    lost = GOOD | {"velocity_lag_ms": None, "nees_mean": math.nan}
    assert "lag - ms" in consistency_line(lost) and "NEES - [" in consistency_line(lost)


def test_a_summary_without_the_figures_fails_them() -> None:
    held = estimator_bars({}, BARS)
    assert len(held) == 4 and not any(held.values())


def test_fly_check_holds_the_estimator_to_its_bars(tmp_path) -> None:
    res = fly_short(tmp_path, tmp_path / "run", "--check")
    s = json.loads(res.stdout)
    figs = s["estimator"]["consistency"]
    # the figures over the flight's walking part, as the summary's `flight` has them
    assert figs["window"] == "walking" and figs["interval_probability"] == 0.95
    flight = s["flight"]
    for key in ("velocity_rmse_mps", "velocity_lag_ms", "nees_mean", "nis_mean"):
        assert figs[key] == pytest.approx(flight[key], rel=1e-9), key
    assert figs["nees_interval"] == pytest.approx(flight["nees_interval_95"])
    assert figs["nis_interval"] == pytest.approx(flight["nis_interval_95"])
    # the walk segment: 2.5 s of estimates at 20 Hz and of frames at 100 Hz, less the lost
    assert 40 <= figs["nees_samples"] <= 50 and 200 <= figs["nis_samples"] <= 250
    held = estimator_bars(figs, BARS)
    assert {k: s["bars"][k] for k in held} == held
    assert held[next(k for k in held if "NEES" in k)] == inside(
        figs["nees_mean"], figs["nees_interval"]
    )
    assert res.returncode == (0 if all(s["bars"].values()) else 1), res.stderr


def test_fly_check_fails_on_a_bar_it_misses(tmp_path) -> None:
    def edit(d: dict) -> None:
        d["bars"]["estimator"]["velocity_lag_ms"] = 1e-6

    cfg = write_twin_config(tmp_path, edit, name="twin.yaml")
    res = fly_short(tmp_path, tmp_path / "run", "--check", "--config", str(cfg))
    assert res.returncode == 1, res.stderr
    s = json.loads(res.stdout)
    assert s["bars"]["estimator |lag| <= 1e-06 ms"] is False
    assert s["bars"]["the flight completed"] is True
