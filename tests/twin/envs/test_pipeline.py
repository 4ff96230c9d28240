"""The training pipeline (twin/envs/pipeline.py, ``twin legs train --pipeline``): the smoke
pipeline end to end (its stages' folders, manifests, resolved configs, evaluation, export), a
run killed in a stage resumed at its last checkpoint, done stages skipped, the best checkpoint,
bad input before anything trains, the committed pipelines valid as written, and each ablation
the gait pipeline's first stage less one ingredient."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from flights import CHECK, REPO, run_twin

from twin.envs.pipeline import (
    best_checkpoint,
    checkpoints,
    load_pipeline,
    saved_whole,
    validate_pipeline,
)
from twin.errors import InputError

SMOKE = REPO / "configs" / "pipeline_smoke.yaml"
WALKING = REPO / "configs" / "pipeline_walking.yaml"
TINY = {"n_envs": 2, "vec_env": "dummy", "n_steps": 128, "batch_size": 128, "n_epochs": 1}


def _manifest(run: Path, folder: str) -> dict:
    return json.loads((run / folder / "manifest.json").read_text())


def _curve(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> tuple[Path, dict, subprocess.CompletedProcess]:
    """The smoke pipeline, run once through the command line."""
    tmp = tmp_path_factory.mktemp("smoke")
    # the run folder named as a user would, relative to where the command runs
    res = run_twin(
        "legs", "train", "--pipeline", str(SMOKE), "--seed", "0", "--out", "run", "--json",
        cwd=tmp,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    return tmp / "run", json.loads(res.stdout), res


def test_the_smoke_pipeline_runs_every_stage_into_one_folder(smoke_run) -> None:
    out, summary, _ = smoke_run
    assert summary == json.loads((out / "summary.json").read_text())
    pipe = load_pipeline(SMOKE).file
    folders = ["01-scratch", "02-terms", "03-clock"]
    mans = [_manifest(out, f) for f in folders]
    assert [m["stage"] for m in summary["stages"]] == [s.name for s in pipe.stages]
    # each stage trained its samples (whole rollouts of 2 x 128) from where the file says
    assert [m["samples"] for m in mans] == [s.samples for s in pipe.stages] == [1024, 512, 512]
    assert summary["samples"] == 2048
    assert mans[0]["start"] == {"from": "scratch", "mode": None, "model": None}
    # resumed: the same model, counting on
    assert mans[1]["start"] == {"from": "final", "mode": "resume", "model": "01-scratch/model.zip"}
    assert mans[1]["samples_total"] == 1536
    # fine-tuned from the best checkpoint, widened onto the clock
    assert mans[2]["start"]["model"] == mans[1]["best"]["model"]
    assert mans[2]["start"]["mode"] == "fine_tune" and mans[2]["samples_total"] == 512
    assert [m["observation"] for m in mans] == ["extended+body"] * 2 + ["extended+body+clock"]
    for m, f in zip(mans, folders, strict=True):
        assert m["status"] == "done" and len(m["commit"]) == 40 and m["seed"] == 0
        assert m["train_wall_s"] > 0 and m["wall_s"] >= m["train_wall_s"]
        assert (out / f / "learning_curve.png").is_file() and (out / f / "logs").is_dir()
        assert [n for n, _ in checkpoints(out / f)] and (out / f / "model.zip").is_file()
        # the stage's evaluation on the coupled env, as its eval.json has it
        ev = json.loads((out / f / "eval.json").read_text())
        assert m["eval"]["return_pct"] == pytest.approx(ev["return_pct"], abs=0.01)
        assert m["eval"]["episodes"] == 1 and ev["speeds"][0]["speed_mps"] == 0.5
        assert ev["config"] == str(SMOKE.parent / "train_walking.yaml")
        assert not (out / f / "state.json").exists()


def test_each_stage_trains_on_its_resolved_configs(smoke_run) -> None:
    out, _, _ = smoke_run
    ramp = [yaml.safe_load((out / f"02-terms/config/part{k}/coupled.yaml").read_text())
            for k in (1, 2)]  # fmt: skip
    assert [c["reward_terms"]["feet_off"] for c in ramp] == [1.0, 2.0]
    assert _manifest(out, "02-terms")["ramp"]["values"] == [1.0, 2.0]
    clock = out / "03-clock" / "config"
    twin = yaml.safe_load((clock / "twin.yaml").read_text())
    assert twin["autopilot"]["weight_support"]["vehicle_share"] == 0.70
    assert twin["files"]["legs"] == "legs.yaml"  # its own, beside it
    coupled = yaml.safe_load((clock / "coupled.yaml").read_text())
    assert coupled["train"]["learning_rate"] == 1e-4 and coupled["env"]["clock"] is True
    from twin.envs.training import load_training

    tr = load_training(clock / "coupled.yaml")
    assert tr.setup.twin.autopilot.weight_support.vehicle_share == 0.70
    assert tr.legs.train.n_steps == 128 and tr.coupled.reward_terms.clock == 4.0


def test_the_export_acts_as_the_last_model_and_says_where_it_came_from(smoke_run) -> None:
    from stable_baselines3 import PPO

    from legs.export import NumpyPolicy

    out, summary, _ = smoke_run
    policy = NumpyPolicy.load(out / "policy.npz")
    assert policy.observation == "extended+body+clock"
    model = PPO.load(out / "policy_sb3.zip", device="cpu")
    obs = np.random.default_rng(0).uniform(-1, 1, model.observation_space.shape).astype("f4")
    want, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(policy.act(obs), np.clip(want, -1, 1), atol=1e-5)
    prov = json.loads((out / "policy.json").read_text())
    assert prov["command"] == f"twin legs train --pipeline {SMOKE} --seed 0"
    assert [s["samples"] for s in prov["stages"]] == [1024, 512, 512]
    assert prov["eval"]["coupled"] == summary["stages"][-1]["eval"]
    assert prov["eval"]["twin"] is None  # the smoke file has no check
    # the run's learning curve: every stage's episodes, end to end in the run's samples
    rows = _curve(out / "learning_curve.csv")
    per_stage = [len(_curve(out / f / "learning_curve.csv")) for f in
                 ("01-scratch", "02-terms", "03-clock")]  # fmt: skip
    assert len(rows) == sum(per_stage) and all(per_stage)
    samples = [int(r["samples"]) for r in rows]
    assert samples == sorted(samples) and 0 < samples[-1] <= 2048
    assert [r["stage"] for r in rows][per_stage[0]] == "terms"


def test_the_run_table_shows_the_stages_side_by_side(smoke_run, tmp_path) -> None:
    out, summary, res = smoke_run
    from twin.envs.pipeline import table

    text = table(summary)
    head, *rows = text.splitlines()
    assert head.split() == ["scratch", "terms", "clock"]
    eval_row = next(r for r in rows if r.startswith("eval return"))
    want = [f"{m['eval']['return_pct']:.1f}" for m in summary["stages"]]
    assert eval_row.split()[-3:] == want
    # the same command on the same folder: every stage done, skipped; nothing retrained
    before = {f: (out / f / "manifest.json").read_text() for f in ("01-scratch", "02-terms")}
    again = run_twin("legs", "train", "--pipeline", str(SMOKE), "--seed", "0", "--out", str(out),
                     cwd=tmp_path)  # fmt: skip
    assert again.returncode == 0, again.stderr[-2000:]
    assert again.stderr.count("done, skipped") == 3 and "samples in" not in again.stderr
    assert before == {f: (out / f / "manifest.json").read_text() for f in before}
    assert "eval return" in again.stdout


def _derived(tmp_path: Path, edit) -> Path:
    """The smoke pipeline with ``edit(data)`` applied, its configs named absolutely."""
    data = yaml.safe_load(SMOKE.read_text())
    data["eval"]["config"] = str(REPO / "configs" / "train_walking.yaml")
    for st in data["stages"]:
        st["config"] = str(REPO / "configs" / st["config"])
    data.pop("sweep")
    edit(data)
    path = tmp_path / "pipeline.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_run_killed_in_a_stage_resumes_at_its_last_checkpoint(tmp_path) -> None:
    def edit(d):
        # two stages; the second long enough to be killed in (checkpoints every 256)
        d["stages"] = d["stages"][:2]
        d["stages"][1].pop("ramp")
        d["stages"][1]["samples"] = 3072

    path, out = _derived(tmp_path, edit), tmp_path / "run"
    cmd = [sys.executable, "-m", "twin", "legs", "train", "--pipeline", str(path), "--seed", "3",
           "--out", str(out)]  # fmt: skip
    env = os.environ | {"PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stderr=subprocess.DEVNULL)
    stage = out / "02-terms"
    while proc.poll() is None and len(checkpoints(stage)) < 2:
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)  # a crash, mid-stage: no manifest, no model of its own
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (stage / "manifest.json").exists()
    # the latest checkpoint written whole (the kill may land while one is written)
    at = max(n for n, ckpt in checkpoints(stage) if saved_whole(ckpt))
    first = (out / "01-scratch" / "manifest.json").read_text()
    res = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "scratch: done, skipped" in res.stderr and f"resuming at {at} samples" in res.stderr
    assert (out / "01-scratch" / "manifest.json").read_text() == first
    man = _manifest(out, "02-terms")
    assert man["resumed_at"] == [at] and man["samples"] == 3072
    assert man["samples_total"] == 1024 + 3072
    # the learning curve goes on from the checkpoint: no episode of the lost part is kept
    rows = _curve(stage / "learning_curve.csv")
    samples = [int(r["samples"]) for r in rows]
    assert samples == sorted(samples) and samples[-1] <= 1024 + 3072
    # the killed attempt's training to the checkpoint counts in the stage's wall time, beside
    # the attempt that finished it (each attempt's wall_s in the curve counts from its start)
    killed = max(float(r["wall_s"]) for r in rows if int(r["samples"]) <= at)
    finished = max(float(r["wall_s"]) for r in rows if int(r["samples"]) > at)
    assert killed > 0 and man["train_wall_s"] >= killed + finished - 0.1


def test_the_final_check_flies_the_export_and_goes_in_its_provenance(tmp_path) -> None:
    from twin.envs.pipeline import PipelineRun

    scenario = tmp_path / "check.yaml"
    scenario.write_text(yaml.safe_dump(CHECK))

    def edit(d):
        d["stages"] = d["stages"][:1]
        d["stages"][0]["samples"] = 256
        d["check"] = {"config": str(REPO / "configs" / "twin.yaml"), "seeds": [0],
                      "episodes": 1, "scenario": str(scenario), "range": False}  # fmt: skip

    pipe = load_pipeline(_derived(tmp_path, edit))
    run = PipelineRun.open(pipe, tmp_path / "run", 0, progress=False)
    summary = run.run()
    check = summary["check"]
    assert check["of"] == len(check["bars"]) and check["held"] == sum(check["bars"].values())
    assert check["policy"] == str((run.path / "01-scratch" / "policy.npz").resolve())
    assert [r["seed"] for r in check["flights"]["measured"]] == [0]
    assert (run.path / "check" / "flight_measured_seed0.json").is_file()
    twin = json.loads((run.path / "policy.json").read_text())["eval"]["twin"]
    assert twin["bars"] == f"{check['held']} of {check['of']}"
    # 256 samples do not walk: the check says which bars fail
    assert twin["failing"] and set(twin["failing"]) <= set(check["bars"])
    # done once: a rerun keeps it
    again = PipelineRun.open(pipe, tmp_path / "run", 0, progress=False).run()
    assert again["check"] == check


def test_the_best_checkpoint_is_after_the_best_window_of_the_curve(tmp_path) -> None:
    (tmp_path / "checkpoints").mkdir()
    for n in (100, 200, 300):
        (tmp_path / "checkpoints" / f"ppo_{n}_steps.zip").write_bytes(b"")
    rows = [(50, -10), (90, -20), (150, 5), (190, 7), (250, 1), (390, 6), (400, 6)]
    with (tmp_path / "learning_curve.csv").open("w", newline="") as fh:
        csv.writer(fh).writerows([("samples", "return", "length", "wall_s")] +
                                 [(n, r, 10, 0) for n, r in rows])  # fmt: skip
    final = (400, tmp_path / "model.zip")
    best = best_checkpoint(tmp_path, 100, final)
    # windows (n - 100, n]: 100 -> -15, 200 -> 6, 300 -> 1, 400 (final) -> 6: the later of 6
    assert best == {"samples": 400, "model": str(final[1]), "curve_score": 6.0}
    assert best_checkpoint(tmp_path, 100, (350, final[1]))["samples"] == 200
    (tmp_path / "learning_curve.csv").write_text("samples,return,length,wall_s\n")
    assert best_checkpoint(tmp_path, 100, final)["curve_score"] is None


@pytest.mark.parametrize(
    ("edit", "says"),
    [
        (lambda d: d["stages"][0].update(sampels=1), "stages.0.sampels: unknown key"),
        (lambda d: d["stages"][1].update(samples=0), "stages.1.samples: Input should be"),
        (lambda d: d["stages"][0].update(start="final"), "the first stage starts from scratch"),
        (lambda d: d["stages"][2].update(name="terms"), "stage names must differ"),
        (
            lambda d: d["stages"][2]["twin"]["autopilot"]["weight_support"].update(
                vehicle_shar=0.7
            ),
            "stages.2 (clock): twin: autopilot.weight_support.vehicle_shar: unknown key",
        ),
        (
            lambda d: d["stages"][0]["coupled"]["reward_terms"].update(pitch=-1),
            "stages.0 (scratch): coupled: reward_terms.pitch: Input should be",
        ),
        (
            lambda d: d["stages"][0]["train"].update(batch_size=0),
            "stages.0 (scratch): train: batch_size: Input should be",
        ),
        # a setting the training checks against another file's, named by its section
        (
            lambda d: d["stages"][0]["coupled"].update(paper_start_max_mps=5.0),
            "stages.0 (scratch): coupled: paper_start_max_mps: 5.0 is beyond the paper motion's "
            "v_max_mps 1.8",
        ),
        (
            lambda d: d["stages"][1]["ramp"].update(key="train.learning_rate"),
            "stages.1.ramp.key: Value error, must be coupled.<key>",
        ),
        # a checkpoint whose observation does not fit the next stage's
        (
            lambda d: d["stages"][2]["coupled"].update(env={"body_state": False}),
            "stages.2 (clock): start best: stage 'terms''s checkpoint takes extended+body "
            "(19 values), this stage's env gives extended+clock (15 values)",
        ),
        (
            lambda d: d["stages"][2].update(mode="resume"),
            "(21 values) (mode resume cannot widen it; fine_tune can)",
        ),
        (
            lambda d: d["stages"][1]["train"].update(learning_rate=1e-4),
            "stages.1 (terms): mode resume keeps the saved model's train.learning_rate",
        ),
        (
            lambda d: d["stages"][1].update(config="nope.yaml"),
            "nope.yaml: config file not found",
        ),
        # the final check's robot, found bad before the stages train, not after
        (
            lambda d: d.update(check={"config": "nope.yaml", "seeds": [0]}),
            ": check: ",
        ),
        # its legs, which must run the clock the last stage's export observes
        (
            lambda d: (
                d["stages"][2].update(legs={"env": {"gait_clock": {"stand_below_mps": 0.1}}}),
                d.update(check={"config": str(REPO / "configs" / "twin.yaml"), "seeds": [0]}),
            ),
            "twin.yaml: its legs do not run the last stage's gait clock (the policy was trained "
            "on the gait clock",
        ),
    ],
)
def test_a_bad_pipeline_is_one_line_before_anything_trains(tmp_path, edit, says) -> None:
    path = _derived(tmp_path, edit)
    with pytest.raises(InputError) as err:
        validate_pipeline(load_pipeline(path))
    assert says in str(err.value) and "\n" not in str(err.value)
    assert str(err.value).startswith(str(path)) or "nope.yaml" in says


def test_the_command_refuses_bad_input_with_exit_2_and_writes_nothing(tmp_path) -> None:
    path = _derived(tmp_path, lambda d: d["stages"][0].update(sampels=1))
    out = tmp_path / "o"
    for args, says in [
        (["--pipeline", str(path)], "stages.0.sampels: unknown key"),
        (["--pipeline", str(SMOKE), "--timesteps", "5"], "--pipeline: --timesteps"),
        (["--dry-run"], "--dry-run: only with --pipeline"),
    ]:
        res = run_twin("legs", "train", *args, "--out", str(out), cwd=tmp_path)
        assert res.returncode == 2 and says in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1
        assert not out.exists()


def test_a_folder_of_another_run_is_not_resumed(smoke_run, tmp_path) -> None:
    out, _, _ = smoke_run
    res = run_twin("legs", "train", "--pipeline", str(SMOKE), "--seed", "1", "--out", str(out),
                   cwd=tmp_path)  # fmt: skip
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert f"--out: {out}: a run of another seed" in res.stderr


def test_the_walking_pipeline_is_valid_as_committed() -> None:
    from twin.envs.sweep import check_search_space

    pipe = load_pipeline(WALKING)
    parts = validate_pipeline(pipe)
    stages = pipe.file.stages
    assert stages[0].start == "scratch" and stages[0].config == "train_walking.yaml"
    assert sum(s.samples for s in stages) == 8_700_000  # walker_coupled.json's samples
    # it ends on the robot the walker ships on (configs/twin.yaml, as train_walking.yaml names
    # it), the gait clock observed, and checks the export there
    last = parts[-1][-1].training
    from twin.envs.training import load_training

    shipped = load_training(REPO / "configs" / "train_walking.yaml")
    assert last.setup.twin.autopilot == shipped.setup.twin.autopilot
    assert last.legs.servo == shipped.legs.servo
    assert last.coupled.reward_terms == shipped.coupled.reward_terms
    assert parts[-1][-1].observation == "extended+body+clock"
    assert pipe.file.check is not None and pipe.file.check.seeds == [0, 1, 2, 3]
    check_search_space(WALKING, {})
    res = run_twin("legs", "train", "--pipeline", str(WALKING), "--dry-run", "--json", cwd=REPO)
    assert res.returncode == 0, res.stderr
    assert [s["samples"] for s in json.loads(res.stdout)["stages"]] == [s.samples for s in stages]


def test_a_pipeline_may_run_the_stages_of_the_one_beside_it_first(tmp_path) -> None:
    first = _derived(tmp_path, lambda d: None)
    base = yaml.safe_load(first.read_text())
    more = dict(base, stages=[dict(base["stages"][-1], name="more")], stages_from=first.name)
    then = tmp_path / "then.yaml"
    then.write_text(yaml.safe_dump(more, sort_keys=False))
    pipe = load_pipeline(then)
    names = [s.name for s in pipe.file.stages]
    assert names == [s["name"] for s in base["stages"]] + ["more"]
    validate_pipeline(pipe)  # the stages chain across the files
    # a run resumes only while neither file has changed
    assert first.read_text() in pipe.text and then.read_text() in pipe.text
    for name, says in [
        ("nope.yaml", "stages_from: nope.yaml: not a pipeline file beside this one"),
        (str(first), "not a pipeline file beside this one"),  # a path, not a neighbour's name
        (then.name, "takes stages from another (one level)"),
    ]:
        bad = tmp_path / "bad.yaml"
        bad.write_text(yaml.safe_dump(dict(more, stages_from=name), sort_keys=False))
        with pytest.raises(InputError, match=r"bad\.yaml: stages_from: ") as err:
            load_pipeline(bad)
        assert says in str(err.value)


def test_a_changed_file_resumes_from_its_first_changed_stage(tmp_path) -> None:
    def two_stages(d):
        d["stages"] = d["stages"][:2]
        d.pop("check", None)

    path = _derived(tmp_path, two_stages)
    out = tmp_path / "run"
    res = run_twin("legs", "train", "--pipeline", str(path), "--out", str(out), cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    first = (out / "01-scratch" / "manifest.json").read_text()
    second = _manifest(out, "02-terms")
    # the second stage longer: refused as it was, unless asked to go on from the change
    data = yaml.safe_load(path.read_text())
    data["stages"][1]["samples"] = 768
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    res = run_twin("legs", "train", "--pipeline", str(path), "--out", str(out), cwd=tmp_path)
    assert res.returncode == 2 and "--from-changed to keep its stages" in res.stderr
    moved = tmp_path / "moved"  # a run folder may move
    out.rename(moved)
    res = run_twin("legs", "train", "--pipeline", str(path), "--out", str(moved),
                   "--from-changed", "--json", cwd=tmp_path)  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert "stage 1/2 scratch: done, skipped" in res.stderr
    assert (moved / "01-scratch" / "manifest.json").read_text() == first  # kept as it was
    again = _manifest(moved, "02-terms")
    assert again["samples"] >= 768 > second["samples"]
    run = json.loads((moved / "run.json").read_text())
    (change,) = run["superseded"]
    assert change["kept"] == 1 and change["moved"] == ["02-terms"]
    aside = moved / change["folder"]
    assert _manifest(aside, "02-terms") == second  # the old stage kept aside, not lost
    assert "samples: 512" in (aside / "pipeline.yaml").read_text()
    assert run["pipeline_text"] == path.read_text()


def test_a_checkout_moved_elsewhere_keeps_its_runs_stages(tmp_path, monkeypatch) -> None:
    """A run's resolved configs name the repository's files relatively, so that a run
    committed with its checkout, or cloned to another place, reads them there and compares
    the same on a changed file; an older run, which named them absolutely, compares the same
    as its configs written now."""
    import shutil

    from twin.config import load
    from twin.envs import pipeline as pl
    from twin.envs.training import load_training
    from twin.flights.walk_check import range_setup
    from twin.scenario import Scenario
    from twin.settings import load_setup

    here = tmp_path / "here"
    shutil.copytree(REPO / "configs", here / "configs")
    monkeypatch.setattr(pl, "REPO_ROOT", here)
    run = here / "runs" / "r"
    pl.resolve(load_pipeline(here / "configs" / "pipeline_smoke.yaml"), run, {})
    folders = ["01-scratch", "02-terms", "03-clock"]
    written = {f: pl._config_files(run / f) for f in folders}
    assert set(written["02-terms"]) == {f"part{k}/{n}.yaml" for k in (1, 2)
                                        for n in ("coupled", "twin", "legs")}  # fmt: skip
    for texts in written.values():
        for text in texts.values():
            assert str(tmp_path) not in text  # no place on this machine
    # the checkout moved (or cloned elsewhere), its run with it
    there = tmp_path / "there"
    here.rename(there)
    monkeypatch.setattr(pl, "REPO_ROOT", there)
    moved = there / "runs" / "r"
    tr = load_training(moved / "01-scratch" / "config" / "coupled.yaml")  # reads there
    assert tr.coupled.paper_envs == 1
    # and its twin flies `twin legs check`'s range scenario by itself
    twin = moved / "03-clock" / "config" / "twin.yaml"
    flown = range_setup(load_setup(twin)).scenario
    assert flown == load(there / "configs" / "scenarios" / "range.yaml", Scenario)
    pl.resolve(load_pipeline(there / "configs" / "pipeline_smoke.yaml"), moved, {})
    for f in folders:
        assert pl._config_files(moved / f) == written[f]  # written the same there
        now = pl._placeless(pl._config_files(moved / f), moved / f)
        assert pl._placeless(written[f], moved / f) == now

    # an older run of the same stages, its configs naming every file at its old place
    def absolute(texts: dict[str, str], stage: Path, aero: str | None = None) -> dict[str, str]:
        out = {}
        for rel, text in texts.items():
            d, folder = yaml.safe_load(text), stage / "config" / Path(rel).parent
            if "twin" in d:
                d["twin"] = os.path.normpath(folder / d["twin"])
            if "files" in d:
                d["files"] = {k: v if k == "policy" else os.path.normpath(folder / v)
                              for k, v in d["files"].items()}  # fmt: skip
                if aero is not None:
                    d["files"]["aero"] = aero
            out[rel] = yaml.safe_dump(d, sort_keys=False)
        return out

    old = {f: absolute(written[f], run / f) for f in folders}
    assert str(here) in old["02-terms"]["part2/twin.yaml"]
    for f in folders:
        now = pl._placeless(pl._config_files(moved / f), moved / f)
        assert pl._placeless(old[f], moved / f) == now
        # another file named in its place is a change
        other = absolute(written[f], run / f, aero=str(here / "configs" / "estimation.yaml"))
        assert pl._placeless(other, moved / f) != now


def test_configs_edited_while_a_run_trains_do_not_reach_it(tmp_path) -> None:
    from twin.envs.pipeline import PipelineRun

    evaluated = tmp_path / "eval.yaml"
    evaluated.write_text(
        f"base: {REPO / 'configs' / 'train_walking.yaml'}\ntwin: {REPO / 'configs' / 'twin.yaml'}\n"
    )
    path = _derived(tmp_path, lambda d: d["eval"].update(config=str(evaluated)))
    run = PipelineRun.open(load_pipeline(path), tmp_path / "run", 0)
    evaluated.write_text("reward_terms: {pitch: nope}\n")  # edited after the run began
    tr = run._eval_training(0)  # what each stage's evaluation flies on
    assert tr.coupled.reward_terms.pitch == 10.0  # train_walking.yaml's, as it was


def test_each_stage_is_evaluated_on_the_clock_it_trained_on(tmp_path) -> None:
    """The evaluation flies the eval config's robot and env for every stage, each on the gait
    clock its stage trained on (a stage that changes what its clock reads is evaluated on it,
    not refused after its training)."""
    from twin.envs.pipeline import PipelineRun

    stand = {"env": {"gait_clock": {"stand_below_mps": 0.1}}}
    path = _derived(tmp_path, lambda d: d["stages"][2].update(legs=stand))
    run = PipelineRun.open(load_pipeline(path), tmp_path / "run", 0)
    before, after = run._eval_training(1), run._eval_training(2)
    assert after.source == before.source == REPO / "configs" / "train_walking.yaml"
    assert after.coupled == before.coupled and after.setup.twin == before.setup.twin
    assert before.legs.env.gait_clock.stand_below_mps == 0.0
    for legs in (after.legs, after.setup.legs, after.setup.paper_legs):
        assert legs.env.gait_clock == run.parts[2][-1].legs.env.gait_clock
        assert legs.env.gait_clock.stand_below_mps == 0.1
    clock = after.legs.env.gait_clock
    assert after.legs.model_copy(update={"env": before.legs.env.model_copy(
        update={"gait_clock": clock})}) == after.legs  # fmt: skip


def test_the_gait_pipeline_is_valid_as_committed() -> None:
    pipe = load_pipeline(REPO / "configs" / "pipeline_gait.yaml")
    parts = validate_pipeline(pipe)
    first = parts[0][0]
    assert pipe.file.stages[0].start == "scratch"
    # it trains on the similarity clock at 0.6 of its stride, observed, with the gait's terms
    gc = first.legs.env.gait_clock
    assert (gc.cadence, gc.stride_share) == ("similarity", 0.6)
    assert first.observation == "extended+body+clock"
    terms = first.training.coupled.reward_terms
    assert terms.periodic > 0 and terms.swing_height > 0 and terms.feet_off == 0
    assert first.training.coupled.env.turns is not None
    # and checks the export on the robot with the last stage's legs: its clock stands below
    # a crawl, reading (0, 0) there
    from twin.settings import load_setup

    checked = load_setup(REPO / "configs" / pipe.file.check.config)
    end = parts[-1][0].legs.env.gait_clock
    assert checked.legs.env.gait_clock == end
    assert (end.cadence, end.stride_share) == ("similarity", 0.6)
    assert gc.stand_below_mps == 0.0 and end.stand_below_mps > 0.0
    # the first stages fly the bolted inertia's softer rate loop, the last and the check the
    # whole robot's, as the walker walks
    assert first.training.setup.twin.autopilot.walk_inertia == "bolted"
    last = parts[-1][0]
    assert last.training.setup.twin.autopilot.walk_inertia == "composite"
    # its episodes start at speed, the first stage's at rest as the paper's
    assert first.legs.env.body_motion.start_max_mps == 0.0
    assert last.legs.env.body_motion.start_max_mps == 1.5
    assert checked.twin.autopilot.walk_inertia == "composite"
    # the last stage and the check tick the autopilot at 500 Hz (a natural step's reaction gets
    # through a 200 Hz rate loop), the stages before at the walking robot's 200 Hz
    assert first.training.setup.twin.rates.autopilot_hz == 200
    assert parts[-2][0].training.setup.twin.rates.autopilot_hz == 200
    assert last.training.setup.twin.rates.autopilot_hz == 500
    assert checked.twin.rates == last.training.setup.twin.rates


def _settings_apart(a: object, b: object, at: str = "") -> dict[str, tuple]:
    """Where two dumped settings differ: dotted path -> (a's, b's); the files' and scenarios'
    paths left out (a config in another folder names the same files by other relative paths)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out: dict[str, tuple] = {}
        for k in a.keys() | b.keys():
            if k not in ("files", "scenario"):
                out |= _settings_apart(a.get(k), b.get(k), f"{at}.{k}" if at else k)
        return out
    return {} if a == b else {at: (a, b)}


@pytest.mark.parametrize(
    ("name", "left_out"),
    [
        ("no_heading", {"coupled.reward_terms.heading": (10.0, 0.0)}),
        ("no_periodic", {"coupled.reward_terms.periodic": (4.0, 0.0)}),
        ("no_swing", {"coupled.reward_terms.swing_height": (2.0, 0.0)}),
        ("no_turns", {"coupled.env.turns": ("set", None)}),
        ("share1", {"legs.env.gait_clock.stride_share": (0.6, 1.0)}),
    ],
)
def test_an_ablation_is_the_gait_pipelines_first_stage_less_one_ingredient(
    name: str, left_out: dict[str, tuple]
) -> None:
    from twin.settings import load_setup

    gait = validate_pipeline(load_pipeline(REPO / "configs" / "pipeline_gait.yaml"))[0][0]
    path = REPO / "configs" / "ablations" / f"gait_{name}.yaml"
    pipe = load_pipeline(path)
    parts = validate_pipeline(pipe)
    assert len(parts) == 1 and len(parts[0]) == 1
    ablated = parts[0][0]
    assert (ablated.stage.start, ablated.stage.samples) == ("scratch", gait.stage.samples)
    assert ablated.observation == gait.observation
    dumps = {
        "coupled": (gait.training.coupled, ablated.training.coupled),
        "legs": (gait.legs, ablated.legs),
        "twin": (gait.training.setup.twin, ablated.training.setup.twin),
        "train": (gait.legs.train, ablated.legs.train),
    }
    apart: dict[str, tuple] = {}
    for key, (a, b) in dumps.items():
        # (the coupled file's twin: the path of the one compared here, in each run's folder)
        da, db = (m.model_dump(exclude={"twin"} if key == "coupled" else None) for m in (a, b))
        apart |= _settings_apart(da, db, key)
    apart = {k: ("set" if isinstance(v[0], dict) else v[0], v[1]) for k, v in apart.items()}
    assert apart == left_out
    # checked on a robot whose legs are the ones it trained with
    checked = load_setup(path.parent / pipe.file.check.config)
    assert checked.legs.env.gait_clock == ablated.legs.env.gait_clock
    assert checked.twin.autopilot == gait.training.setup.twin.autopilot


def test_a_stage_killed_twice_counts_both_attempts_wall_time(tmp_path) -> None:
    from twin.envs.pipeline import _truncate_curve

    # a finished part to 10 samples (4 s), then two attempts killed (9 s to 30, 7 s to 40),
    # each attempt's wall_s counting from its start; resumed at the checkpoint at 40
    rows = [(10, 4), (20, 6), (30, 9), (35, 3), (40, 7), (50, 1)]
    curve = tmp_path / "learning_curve.csv"
    with curve.open("w", newline="") as fh:
        csv.writer(fh).writerows(
            [("samples", "return", "length", "wall_s")] + [(n, 0, 1, w) for n, w in rows]
        )
    assert _truncate_curve(curve, 40, since=10) == pytest.approx(9 + 7)
    assert [int(r["samples"]) for r in _curve(curve)] == [10, 20, 30, 35, 40]
    # a stage killed before its first episode ended: its curve a header, nothing trained
    curve.write_text("samples,return,length,wall_s,train_return\n")
    assert _truncate_curve(curve, 8_512_656, since=8_512_656) == 0.0
    assert _curve(curve) == []
