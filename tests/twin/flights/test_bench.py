"""``twin bench``: the whole twin against the raw engines, in one run; a short smoke run (the
figures themselves are the machine's and are not asserted)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "configs" / "twin_paper.yaml"  # the shadow loop, whose parts are timed apart


def test_bench_prints_the_ratios_and_records_what_ran(tmp_path) -> None:
    env = os.environ | {"PYTHONPATH": str(REPO)}
    out = tmp_path / "bench"
    res = subprocess.run(
        [sys.executable, "-m", "twin", "bench", "--config", str(PAPER), "--json"]
        + ["--seconds", "0.2", "--out", str(out)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    both = summary["raw_both_steps_per_s"]
    raw_j, raw_m = summary["raw_jsbsim_steps_per_s"], summary["raw_mujoco_steps_per_s"]
    assert both == 1.0 / (1.0 / raw_j + 1.0 / raw_m)
    assert summary["fraction_of_raw"] == summary["twin_steps_per_s"] / both > 0
    assert summary["policy_loop"] == "shadow"
    # the step taken apart: the engines as the twin calls them, and the rest
    parts = summary["step_us"]
    assert set(parts) == {"twin", "plant_mujoco", "jsbsim_force_model", "shadow_mujoco",
                          "controller", "rest"}  # fmt: skip
    assert all(parts[k] > 0 for k in parts if k != "rest")
    assert sum(v for k, v in parts.items() if k != "twin") == pytest.approx(parts["twin"])
    assert summary["budget_at_0_6_us"] == pytest.approx(1e6 / (0.6 * both))
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["aero"]["payload"]["point_mass"] is False  # the quadrotor as the plant runs it
