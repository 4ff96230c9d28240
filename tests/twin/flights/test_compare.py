"""``twin legs compare``: walkers side by side from their checks' folders, each cell the range of
a figure over the seeds flown, a lost flight's unflown segments counted as lost."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml
from flights import CHECK, run_twin

from twin.flights.compare import FIGURES, compare, load_check, segment_cell, span


@pytest.fixture(scope="module")
def check(tmp_path_factory) -> Path:
    """A real check of the default walker: the short check scenario, seed 0, no range."""
    tmp = tmp_path_factory.mktemp("compare")
    scen = tmp / "check.yaml"
    scen.write_text(yaml.safe_dump(CHECK))
    out = tmp / "default"
    res = run_twin(
        "legs", "check", "--scenario", str(scen), "--seeds", "0", "--episodes", "1",
        "--no-range", "--out", str(out), cwd=tmp,
    )  # fmt: skip
    assert res.returncode in (0, 1), res.stderr
    return out


def _two_seeds(summary: dict, off_by: float) -> dict:
    """``summary`` with a second measured flight, seed 0's with both feet off ``off_by`` more."""
    s = copy.deepcopy(summary)
    (run,) = s["flights"]["measured"]
    other = copy.deepcopy(run) | {"seed": 1}
    for g in other["segments"].values():
        g["airborne_frac"] += off_by
    s["flights"]["measured"].append(other)
    return s


def test_each_cell_is_the_checks_figures_over_its_seeds(check: Path) -> None:
    s = load_check(check)
    (run,) = s["flights"]["measured"]
    table = compare({"one": s, "two": _two_seeds(s, 0.02)})
    rows = {r[0]: r[1:] for r in table["rows"]}
    assert table["columns"] == ["one", "two"]
    for g, x in s["groups"].items():
        assert rows[f"{g} bars held"] == [f"{x['held']} of {x['bars']}"] * 2
    assert rows["paper env return"] == [f"{s['paper_env']['return_pct']:.1f} %"] * 2
    assert rows["default scenario: flights completed"] == ["1 of 1", "2 of 2"]
    assert not any(k.startswith("range") for k in rows)  # not flown
    assert [k.removeprefix("default ") for k in rows if k.startswith("default walk")] == list(
        run["segments"]
    )
    for name, g in run["segments"].items():
        one, two = rows[f"default {name}"]
        # one seed: each figure as the flight gave it, in FIGURES' order ("-" where a short
        # segment's steady part has none, e.g. no swing between two steps of a foot)
        want = [
            span([scale * g[k]], d) + unit if g.get(k) is not None else "-"
            for k, scale, d, unit in FIGURES
        ]
        assert want[0] != "-"  # both feet off: every segment flown has it
        assert one == " / ".join(want)
        # two seeds: both feet off spans them, the rest agree
        off = f"{g['airborne_frac']:.2f}-{g['airborne_frac'] + 0.02:.2f}"
        assert two == " / ".join([off, *want[1:]])


def test_a_segment_a_lost_flight_never_reached_counts_as_lost(check: Path) -> None:
    s = _two_seeds(load_check(check), 0.0)
    lost = s["flights"]["measured"][1]
    lost |= {"completed": False, "segments": {"walk_0.50": lost["segments"]["walk_0.50"]}}
    rows = {r[0]: r[1:] for r in compare({"w": s})["rows"]}
    assert rows["default scenario: flights completed"] == ["1 of 2"]
    runs = s["flights"]["measured"]
    assert rows["default walk_0.50"] == [segment_cell(runs[:1], "walk_0.50")]
    assert rows["default walk_1.00"][0].endswith(" (1 of 2 lost before it)")
    assert segment_cell([lost], "walk_1.00") == "lost"


def test_the_command_prints_the_table_and_its_json(check: Path, tmp_path) -> None:
    res = run_twin("legs", "compare", str(check), str(check / "summary.json"), "--names",
                   "a,b", "--json", cwd=tmp_path)  # fmt: skip
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    s = load_check(check)
    assert got == json.loads(json.dumps(compare({"a": s, "b": s})))
    res = run_twin("legs", "compare", str(check), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[2] == "|  | default |"  # the column named by its folder
    assert "| default walk_0.50 | " in res.stdout


def test_a_pipelines_run_folder_reads_as_its_exports_check(check: Path, tmp_path) -> None:
    run = tmp_path / "gait_s0"
    (run / "check").mkdir(parents=True)
    (run / "run.json").write_text("{}")
    (run / "summary.json").write_text(json.dumps({"stages": []}))  # the pipeline's own
    (run / "check" / "summary.json").write_text((check / "summary.json").read_text())
    assert load_check(run) == load_check(check)


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("nowhere",), "no summary.json"),
        (("{check}", "{check}"), "two checks of one name"),
        (("{check}", "--names", "a,b"), "--names"),
        (("{bad}",), "groups: missing"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(check: Path, tmp_path, args, says) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"flights": {}}))
    given = [a.format(check=check, bad=bad) for a in args]
    res = run_twin("legs", "compare", *given, cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert says in res.stderr and len(res.stderr.strip().splitlines()) == 1
