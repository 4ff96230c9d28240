"""Run folders: unique names, rows on disk as they are written, nothing overwritten."""

import json

import numpy as np
import pytest

from twin import runs
from twin.errors import InputError
from twin.runs import RunDir


def test_default_folders_are_unique_and_named_for_the_command(tmp_path, monkeypatch):
    monkeypatch.setattr(runs, "DEFAULT_RUNS_DIR", tmp_path / "runs")
    a = RunDir.create("legs eval")
    b = RunDir.create("legs eval")
    assert a.path != b.path
    assert a.path.name.endswith("-legs-eval") and a.path.parent == tmp_path / "runs"


def test_series_rows_are_on_disk_before_close(tmp_path):
    run = RunDir.create("x", tmp_path / "run")
    ts = run.series("t", ["t_s", "v"])
    ts.write([0.0, 1.5])
    ts.write([0.001, np.float64(2.0)])
    # a run killed now still leaves the rows written so far
    assert (tmp_path / "run" / "t.csv").read_text().splitlines() == ["t_s,v", "0,1.5", "0.001,2"]
    with pytest.raises(ValueError, match="expected 2"):
        ts.write([1.0])
    ts.close()


def test_summary_takes_numpy_values(tmp_path):
    run = RunDir.create("x", tmp_path / "run")
    run.write_summary({"a": np.float64(1.5), "b": np.array([1, 2]), "c": (np.int64(3),)})
    assert json.loads((tmp_path / "run" / "summary.json").read_text()) == {
        "a": 1.5,
        "b": [1, 2],
        "c": [3],
    }


def test_an_earlier_run_is_never_overwritten(tmp_path):
    run = RunDir.create("x", tmp_path / "run")
    run.write_summary({"a": 1})
    with pytest.raises(InputError, match="not empty"):
        RunDir.create("x", tmp_path / "run")
    assert json.loads((run.path / "summary.json").read_text()) == {"a": 1}


def test_json_has_null_where_a_figure_is_not_finite(tmp_path):
    summary = {
        "nan": float("nan"),
        "inf": np.float32("inf"),
        "array": np.array([1.0, np.nan, -np.inf]),
        "nested": {"seg": [{"v": np.float64("nan")}], "t": (1.5, float("-inf"))},
        "scalar_array": np.array(np.nan),
        "ok": np.int64(3),
        "flag": np.bool_(True),
    }
    expected = {
        "nan": None,
        "inf": None,
        "array": [1.0, None, None],
        "nested": {"seg": [{"v": None}], "t": [1.5, None]},
        "scalar_array": None,
        "ok": 3,
        "flag": True,
    }

    def strict(text):  # a standard JSON reader: NaN and Infinity are not JSON
        def refuse(c):
            raise ValueError(c)

        return json.loads(text, parse_constant=refuse)

    run = RunDir.create("x", tmp_path / "run")
    run.write_summary(summary)
    assert strict((tmp_path / "run" / "summary.json").read_text()) == expected
    line = runs.dumps_summary(summary)
    assert "\n" not in line and strict(line) == expected


def test_config_keeps_yaml_infinity(tmp_path):
    # YAML has .inf: the resolved config loads back as the same config, not with nulls
    import yaml

    run = RunDir.create("x", tmp_path / "run")
    run.write_config({"limit": float("inf"), "gain": np.float64(2.0)})
    assert yaml.safe_load((tmp_path / "run" / "config.yaml").read_text()) == {
        "limit": float("inf"),
        "gain": 2.0,
    }


def test_arrays_go_in_one_npz(tmp_path):
    run = RunDir.create("x", tmp_path / "run")
    p = run.write_arrays("physics", dt_s=0.001, hip_pos_m=np.ones((3, 2)))
    assert p == tmp_path / "run" / "physics.npz"
    with np.load(p) as z:
        assert float(z["dt_s"]) == 0.001 and z["hip_pos_m"].shape == (3, 2)
