"""`twin aero check --json` and `twin bench aero --json` end to end: one JSON object with the
keys other tools read, plots and summary in the run folder."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml

from .conftest import CONFIG_PATH

TWIN = str(Path(sys.executable).parent / "twin")  # the console script of this venv


def _twin(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([TWIN, *args], capture_output=True, text=True, timeout=600)


def test_aero_check_json(tmp_path: Path) -> None:
    out = tmp_path / "run"
    r = _twin("aero", "check", "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert {
        "hover",
        "thrust_to_weight",
        "attitude_step",
        "velocity_step",
        "load_step",
        "forward_flight",
        "gust",
        "pass",
    } <= set(s)
    assert [h["mass_kg"] for h in s["hover"]] == [1.28, 1.87]
    for h in s["hover"]:
        assert {"mass_kg", "throttle", "rotor_speed_rpm", "thrust_per_rotor_n"} <= set(h)
        assert h["power_w"] > 0 and h["flight_time_min"] > 0
    for k in ("attitude_step", "velocity_step"):
        assert {"rise_time_s", "overshoot_pct", "settling_time_s"} <= set(s[k])
    assert {"peak_height_error_m", "steady_height_error_m"} <= set(s["load_step"])
    assert [f["speed_mps"] for f in s["forward_flight"]] == [0.5, 1.0, 1.8]
    for f in s["forward_flight"]:
        assert {"speed_mps", "pitch_deg", "height_error_m", "power_w"} <= set(f)
    assert {"max_deviation_m", "recovery_time_s", "recovery_after_gust_s"} <= set(s["gust"])
    # measured from the end of the gust, recovery is shorter by at most the gust's length
    g = s["gust"]
    assert 0.0 <= g["recovery_after_gust_s"] < g["recovery_time_s"]
    tw = s["thrust_to_weight_detail"]
    assert tw["thrust_to_weight"] == s["thrust_to_weight"]  # the bar figure, at tw["soc"]
    assert tw["soc"] == 0.5 and tw["thrust_to_weight_full_soc"] > s["thrust_to_weight"]
    assert "consistency check" in tw["expected_source"]
    # issue 12: the published figures, the top speed within 10 % of 16 m/s, descent thrust
    assert abs(s["top_speed_mps"] / 16.0 - 1.0) <= 0.10
    assert s["top_speed_mps"] == s["top_speed"]["top_speed_mps"]
    for mode in ("jsbsim", "host"):
        assert s["descent_thrust"][mode]["descent_thrust_ratio"] > 1.0
    assert {"climb", "descent"} <= set(s["vertical_speed"])
    rows = {r["figure"]: r for r in s["published"]}
    assert {"mass_kg", "top_speed_mps", "climb_mps", "descent_mps", "hover_time_min"} <= set(rows)
    for r in rows.values():
        assert r["ratio"] == r["model"] / r["published"]
    assert rows["hover_time_min"]["model"] == s["hover"][0]["flight_time_min"]
    for bar in ("top_speed", "climb", "descent", "descent_thrust"):
        assert s["pass"][bar] is True
    assert s["pass"]["all"] is True
    assert json.loads((out / "summary.json").read_text()) == s
    assert {
        "attitude_step.png",
        "velocity_step.png",
        "load_step.png",
        "forward_flight.png",
        "gust.png",
        "top_speed.png",
    } <= {p.name for p in out.iterdir()}


def test_bench_aero_json(tmp_path: Path) -> None:
    r = _twin("bench", "aero", "--json", "--seconds", "0.2", "--out", str(tmp_path / "b"))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for k in ("raw_jsbsim_steps_per_s", "wrapped_steps_per_s", "realtime_factor"):
        assert s[k] > 0
    # no wall-clock bars in tests, but an ordering that holds on any machine: the loop with
    # the wrapper and the controller does all of raw JSBSim's work and more
    assert s["wrapped_steps_per_s"] < s["wrapper_only_steps_per_s"] * 1.05
    assert s["wrapped_steps_per_s"] < s["raw_jsbsim_steps_per_s"]
    assert s["controller_us"] > 0
    assert s["steps"] == 200  # 0.2 s at the configured 1 kHz


def _config_with_seed(tmp_path: Path, seed: int) -> Path:
    data = yaml.safe_load(CONFIG_PATH.read_text())
    data["vehicle"]["seed"] = seed
    p = tmp_path / "aero.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_seed_comes_from_the_config_unless_given(tmp_path: Path) -> None:
    p = _config_with_seed(tmp_path, 7)
    common = ("bench", "aero", "--json", "--seconds", "0.1", "--config", str(p))
    r = _twin(*common, "--out", str(tmp_path / "a"))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["seed"] == 7
    r = _twin(*common, "--seed", "5", "--out", str(tmp_path / "b"))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["seed"] == 5


def test_bad_seed_is_a_one_line_input_error(tmp_path: Path) -> None:
    r = _twin("aero", "check", "--seed", "-3", "--out", str(tmp_path / "c"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--seed" in lines[0] and "-3" in lines[0]
    # in the config file, the key is named
    p = _config_with_seed(tmp_path, -3)
    r = _twin("aero", "check", "--config", str(p), "--out", str(tmp_path / "d"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "vehicle.seed" in lines[0] and "-3" in lines[0]
    assert not (tmp_path / "c").exists() and not (tmp_path / "d").exists()
