"""Sweeps of a pipeline (twin/envs/sweep.py, ``twin legs sweep``): two workers started at the
same moment on one fresh SQLite storage both land their trials, none twice; a worker killed in
its trial has that trial retried by the next worker, with the same settings, in its folder,
resumed at its checkpoint; ``--report`` prints the table; the objective."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import yaml
from flights import REPO, run_twin

from twin.envs.pipeline import checkpoints, saved_whole
from twin.envs.sweep import objective

SMOKE = REPO / "configs" / "pipeline_smoke.yaml"
ENV = os.environ | {"PYTHONPATH": str(REPO)}


def _pipeline(tmp: Path, samples: int, **sweep) -> Path:
    """The smoke pipeline's first stage, of ``samples``, with its sweep section (``sweep`` over
    it), its configs named absolutely."""
    data = yaml.safe_load(SMOKE.read_text())
    data["eval"]["config"] = str(REPO / "configs" / "train_walking.yaml")
    data["stages"] = data["stages"][:1]
    data["stages"][0] |= {
        "config": str(REPO / "configs" / "train_walking.yaml"),
        "samples": samples,
    }
    data["sweep"] |= sweep
    path = tmp / "pipeline.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _worker(tmp: Path, pipeline: Path, url: str, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "twin", "legs", "sweep", "--pipeline", str(pipeline),
           "--storage", url, "--study", "s", "--trials", "1", "--out", str(tmp / "study"),
           "--json", *extra]  # fmt: skip
    return subprocess.Popen(cmd, cwd=tmp, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip


def test_two_workers_started_together_on_a_fresh_file_land_both_trials_once(tmp_path) -> None:
    url, pipeline = f"sqlite:///{tmp_path / 'sweep.db'}", _pipeline(tmp_path, 512)
    procs = [_worker(tmp_path, pipeline, url), _worker(tmp_path, pipeline, url)]
    outs = [p.communicate() for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [err[-1500:] for _, err in outs]
    study = optuna.load_study(study_name="s", storage=url)
    trials = study.get_trials()
    assert sorted(t.number for t in trials) == [0, 1]  # both landed, none twice
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    # each worker ran one of them, in its own folder
    ran = sorted(r["number"] for out, _ in outs for r in json.loads(out)["trials"])
    assert ran == [0, 1]
    for t in trials:
        run = tmp_path / "study" / f"trial-{t.number:04d}"
        assert t.user_attrs["run"] == str(run)
        summary = json.loads((run / "summary.json").read_text())
        assert summary["params"] == {k: v for k, v in t.params.items() if k != "seed"}
        assert summary["seed"] == t.params["seed"]
        # the objective (the file's: eval) is the last stage's evaluation
        assert t.value == pytest.approx(summary["stages"][-1]["eval"]["return_pct"])
        assert t.user_attrs["eval_return_pct"] == [m["eval"]["return_pct"]
                                                   for m in summary["stages"]]  # fmt: skip
        # the setting the trial drew is the one its first stage trained with
        hip = t.params["stages.scratch.coupled.reward_terms.hip_torque"]
        coupled = yaml.safe_load((run / "01-scratch/config/coupled.yaml").read_text())
        assert coupled["reward_terms"]["hip_torque"] == hip and 0.25 <= hip <= 1.0
    res = run_twin("legs", "sweep", "--report", "--storage", url, "--study", "s", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert lines[0].split()[:3] == ["trial", "state", "value"] and len(lines) == 3
    assert all(" COMPLETE " in line for line in lines[1:])


def test_a_killed_workers_trial_is_retried_in_its_folder(tmp_path) -> None:
    # long enough to be killed in; a heartbeat a second, stale after one
    pipeline = _pipeline(tmp_path, 3072, heartbeat_s=1, grace_s=1)
    url = f"sqlite:///{tmp_path / 'sweep.db'}"
    first = _worker(tmp_path, pipeline, url)
    stage = tmp_path / "study" / "trial-0000" / "01-scratch"
    while first.poll() is None and len(checkpoints(stage)) < 2:
        time.sleep(0.005)
    first.send_signal(signal.SIGKILL)  # the worker dies mid-trial: its heartbeat stops
    first.communicate()
    assert first.returncode == -signal.SIGKILL
    # the latest checkpoint written whole (the kill may land while one is written)
    at = max(n for n, ckpt in checkpoints(stage) if saved_whole(ckpt))
    time.sleep(2.5)  # past the grace period (1 s) of its last heartbeat
    second = _worker(tmp_path, pipeline, url)
    out, err = second.communicate()
    assert second.returncode == 0, err[-1500:]
    study = optuna.load_study(study_name="s", storage=url)
    dead, retry = study.get_trials()
    assert dead.state == optuna.trial.TrialState.FAIL
    assert retry.state == optuna.trial.TrialState.COMPLETE
    assert retry.system_attrs["failed_trial"] == 0 and retry.params == dead.params
    assert retry.user_attrs["run"] == str(stage.parent)  # the first try's folder
    man = json.loads((stage / "manifest.json").read_text())
    assert man["resumed_at"] == [at] and man["samples"] == 3072
    assert "retrying trial 0" in err
    rows = json.loads(out)["trials"]
    assert [(r["number"], r["retry_of"]) for r in rows] == [(1, 0)]


def test_the_objective_counts_bars_first() -> None:
    def summary(held: int, pct: float) -> dict:
        return {"stages": [{"eval": {"return_pct": pct}}], "check": {"held": held, "of": 93}}

    assert objective(summary(92, 80.0), "eval") == 80.0
    # one more bar beats any score; at the same bars the score decides
    assert objective(summary(92, 100.0), "check") < objective(summary(93, -100.0), "check")
    assert objective(summary(93, 10.0), "check") < objective(summary(93, 20.0), "check") < 94


def test_bad_input_is_one_line_and_exit_2(tmp_path) -> None:
    url = f"sqlite:///{tmp_path / 'x.db'}"
    for args, says in [
        (["--pipeline", str(SMOKE), "--study", "s"], "--storage: give"),
        (["--report", "--storage", url, "--study", "nope"], "--study: nope: no such study"),
        (
            ["--pipeline", str(REPO / "configs" / "legs.yaml"), "--storage", url, "--study", "s"],
            "unknown key",
        ),  # fmt: skip
    ]:
        res = run_twin("legs", "sweep", *args, cwd=tmp_path)
        assert res.returncode == 2 and says in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1
