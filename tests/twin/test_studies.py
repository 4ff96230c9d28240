"""Optuna storages (twin/studies.py): workers that open one fresh SQLite file at the same
moment all get it (the schema's creation raced: "table ... already exists"), bad URLs are one
line of bad input, and ``twin estimator tune`` workers started together on a fresh file both
land their trials."""

from __future__ import annotations

import os
import subprocess
import sys

import optuna
import pytest
from flights import REPO

from twin.errors import InputError
from twin.studies import open_storage

SAMPLE = REPO / "tests" / "data" / "motive_sample_take.csv"
WORKERS = 4  # processes per fresh file
ROUNDS = 3  # fresh files


# a worker: waits for the go file, then opens the storage and its study
_WORKER = """
import sys, time
from pathlib import Path
import optuna
from twin.studies import open_storage
url, go = sys.argv[1], Path(sys.argv[2])
while not go.exists():
    time.sleep(0.001)
optuna.create_study(study_name="s", storage=open_storage(url), load_if_exists=True)
"""


def test_workers_that_open_a_fresh_sqlite_file_together_all_get_it(tmp_path) -> None:
    # without the retry, 3 of 4 such workers failed in each of 3 rounds ("table studies
    # already exists", a duplicate schema-version row)
    env = os.environ | {"PYTHONPATH": str(REPO)}
    for r in range(ROUNDS):
        url, go = f"sqlite:///{tmp_path / f'fresh{r}.db'}", tmp_path / f"go{r}"
        procs = [
            subprocess.Popen(
                [sys.executable, "-c", _WORKER, url, str(go)],
                env=env,
                stderr=subprocess.PIPE,
                text=True,
            )  # fmt: skip
            for _ in range(WORKERS)
        ]
        go.touch()  # all of them at once
        errs = [p.communicate()[1] for p in procs]
        assert [p.returncode for p in procs] == [0] * WORKERS, [e[-300:] for e in errs]
        assert optuna.get_all_study_names(url) == ["s"]


def test_a_bad_storage_is_one_line_of_bad_input(tmp_path) -> None:
    with pytest.raises(InputError, match=r"^--storage: nosuch://x: cannot open \(") as err:
        open_storage("nosuch://x")
    assert "\n" not in str(err.value)
    with pytest.raises(InputError, match="journal:PATH"):
        open_storage("journal:")
    journal = open_storage(f"journal:{tmp_path / 'j.log'}")
    study = optuna.create_study(storage=journal, study_name="j")
    study.optimize(lambda t: t.suggest_float("x", 0, 1), n_trials=2)
    assert len(optuna.load_study(study_name="j", storage=journal).trials) == 2


def test_two_estimator_tune_workers_started_together_on_a_fresh_file_both_run(tmp_path):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    cmd = [sys.executable, "-m", "twin", "estimator", "tune", str(SAMPLE), "--trials", "2",
           "--storage", url, "--json"]  # fmt: skip
    procs = [
        subprocess.Popen(
            [*cmd, "--out", str(tmp_path / f"w{i}")],
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        for i in range(2)
    ]
    outs = [p.communicate() for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [err[-400:] for _, err in outs]
    study = optuna.load_study(study_name="twin-estimator-tune", storage=url)
    assert len(study.trials) == 4 and len({t.number for t in study.trials}) == 4
