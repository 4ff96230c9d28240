"""`twin legs ...` and `twin bench legs` as a user runs them: JSON keys, exit codes, files."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

EVAL_KEYS = {
    "speed_mps",
    "stance_foot_speed_mean_mps",
    "stance_foot_speed_median_mps",
    "stance_foot_speed_p95_mps",
    "midstance_foot_speed_mean_mps",
    "slip_per_step_m",
    "stride_m",
    "cadence_hz",
    "duty_factor",
    "airborne_frac",
}


def twin(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "twin", *args], capture_output=True, text=True, cwd=cwd or REPO
    )


def test_eval_json_has_the_keys_other_tools_read(tmp_path):
    out = tmp_path / "run"
    r = twin("legs", "eval", "--json", "--episodes", "2", "--speeds", "0.5,1.0", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert {"return_mean", "return_pct", "episodes", "speeds"} <= set(s)
    assert s["episodes"] == 2 and [row["speed_mps"] for row in s["speeds"]] == [0.5, 1.0]
    for row in s["speeds"]:
        assert EVAL_KEYS <= set(row)
    assert json.loads((out / "summary.json").read_text())["return_mean"] == s["return_mean"]
    assert (out / "foot_trajectories.png").stat().st_size > 0
    assert (out / "foot_speed.png").stat().st_size > 0
    assert (out / "config.yaml").exists()
    # the physics-step recordings behind the figures, one CSV per speed
    rows = (out / "feet_0.5mps.csv").read_text().splitlines()
    assert rows[0].startswith("t_s,body_x_m,foot_L_x_m") and len(rows) > 5000  # 10 s at 1 kHz


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "legs.yaml"
    bad.write_text(
        (REPO / "configs" / "legs.yaml").read_text().replace("friction: 1.0", "friction: x")
    )
    import numpy as np

    from legs.export import NumpyPolicy

    # a +clock policy trained on another clock than legs.yaml's (4 Hz)
    clock = tmp_path / "clock3.npz"
    meta = {"observation": "extended+clock", "gait_clock": {"frequency_hz": 3.0, "duty": 0.6}}
    NumpyPolicy([np.zeros((4, 15))], [np.zeros(4)], "tanh", meta).save(clock)
    for args in (
        ["legs", "eval", "--policy", str(clock)],
        ["legs", "eval", "--config", str(bad)],
        ["legs", "eval", "--speeds", "fast"],
        ["legs", "eval", "--speeds", "3.0"],  # the ramp would not end before the window
        ["legs", "eval", "--speeds", "nan"],
        ["legs", "eval", "--policy", str(tmp_path / "missing.npz")],
        ["legs", "eval", "--policy", str(bad)],  # not a policy file
        ["legs", "eval", "--seed", "abc"],  # a usage error: one line too, not a box
        ["legs", "evl"],
        ["legs", "train", "--resume", str(REPO / "legs" / "policies" / "walker.npz")],
        ["bench", "legs", "--config", str(bad)],
    ):
        r = twin(*args, "--out", str(tmp_path / "o"))
        assert r.returncode == 2, (args, r.stderr)
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    r = twin("legs", "eval", "--config", str(bad))
    assert "contact.friction" in r.stderr and str(bad) in r.stderr


def test_out_never_overwrites_an_earlier_run(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    r = twin("legs", "eval", "--episodes", "1", "--speeds", "0.5", "--out", str(out))
    assert r.returncode == 2 and "not empty" in r.stderr
    assert (out / "summary.json").read_text() == "{}"
    r = twin("legs", "eval", "--out", str(out / "summary.json"))
    assert r.returncode == 2 and "is a file" in r.stderr


def test_train_smoke_writes_model_export_and_curve(tmp_path):
    cfg = tmp_path / "legs.yaml"
    text = (REPO / "configs" / "legs.yaml").read_text()
    cfg.write_text(
        text.replace("n_steps: 2048", "n_steps: 250").replace("batch_size: 64", "batch_size: 250")
    )
    out = tmp_path / "train"
    r = twin(
        "legs",
        "train",
        "--config",
        str(cfg),
        "--timesteps",
        "1000",
        "--n-envs",
        "2",
        "--json",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["samples"] >= 1000
    for f in ("model.zip", "policy.npz", "learning_curve.csv", "learning_curve.png"):
        assert (out / f).exists(), f
    assert list((out / "logs").glob("progress.csv"))  # SB3's CSV log
    assert list((out / "logs").glob("events.out.tfevents.*"))  # and TensorBoard's
    assert (out / "config.yaml").exists()
    # any checkpoint exports to NumPy; a wrong observation kind is bad input
    r = twin(
        "legs",
        "export",
        "--model",
        str(out / "model.zip"),
        "--out",
        str(tmp_path / "p.npz"),
        "--config",
        str(cfg),
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p.npz").exists()
    r = twin(
        "legs",
        "export",
        "--model",
        str(out / "model.zip"),
        "--out",
        str(tmp_path / "q.npz"),
        "--observation",
        "paper",
        "--config",
        str(cfg),
    )
    assert r.returncode == 2 and "takes 13" in r.stderr
    model = str(out / "model.zip")
    r = twin(
        "legs", "export", "--model", model, "--out", str(tmp_path / "p.npz"), "--config", str(cfg)
    )
    assert r.returncode == 2 and "--force" in r.stderr  # an existing file is not overwritten
    # resume continues the sample count
    out2 = tmp_path / "resumed"
    r = twin(
        "legs",
        "train",
        "--config",
        str(cfg),
        "--timesteps",
        "500",
        "--n-envs",
        "2",
        "--resume",
        str(out / "model.zip"),
        "--json",
        "--out",
        str(out2),
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["samples"] > s["samples"]
    # fine-tuning starts a new count, and may run another number of envs than the model's
    out3 = tmp_path / "tuned"
    r = twin(
        "legs", "train", "--config", str(cfg), "--timesteps", "300", "--n-envs", "1",
        "--fine-tune", str(out / "model.zip"), "--json", "--out", str(out3),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    tuned = json.loads(r.stdout)
    assert 300 <= tuned["samples"] < s["samples"]
    # the run's own samples (its pace's), not less the loaded model's count
    assert tuned["samples_this_run"] == tuned["samples"]
    assert tuned["samples_per_s"] > 0


def test_bench_legs_json(tmp_path):
    r = twin("bench", "legs", "--json", "--seconds", "0.3", "--out", str(tmp_path / "b"))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for k in (
        "raw_mujoco_steps_per_s",
        "env_steps_per_s",
        "frame_skip",
        "env_vs_raw",
        "ppo_steps_per_s",
    ):
        assert s[k] > 0
    assert s["frame_skip"] == 50


def test_eval_check_exits_1_when_a_bar_fails(tmp_path):
    import numpy as np

    from legs.export import NumpyPolicy

    # A policy that holds one posture: the feet are dragged, so the bars cannot hold.
    still = NumpyPolicy([np.zeros((4, 5))], [np.full(4, -0.2)], "tanh", {"observation": "paper"})
    still.save(tmp_path / "still.npz")
    args = [
        "legs",
        "eval",
        "--policy",
        str(tmp_path / "still.npz"),
        "--episodes",
        "1",
        "--speeds",
        "0.5",
        "--json",
    ]
    r = twin(*args, "--check", "--out", str(tmp_path / "a"))
    assert r.returncode == 1, r.stderr
    assert not all(json.loads(r.stdout)["pass"].values())
    assert twin(*args, "--out", str(tmp_path / "b")).returncode == 0  # without --check: a report


def test_export_labels_a_clock_policy_with_its_runs_clock(tmp_path):
    import yaml
    from stable_baselines3 import PPO

    from legs.config import LegsConfig
    from legs.env import PseudoLocomotionEnv
    from legs.export import NumpyPolicy
    from twin.config import load

    # a run trained on a 5 Hz clock (legs.yaml's is 4 Hz), its checkpoint under checkpoints/
    cfg = load(REPO / "configs" / "legs.yaml", LegsConfig)
    data = cfg.model_dump()
    data["env"]["gait_clock"]["frequency_hz"] = 5.0
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "config.yaml").write_text(yaml.safe_dump({"legs": data}))
    env = PseudoLocomotionEnv(config=LegsConfig.model_validate(data), observation="extended+clock")
    model = run / "checkpoints" / "ppo_1000_steps.zip"
    PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu").save(model)
    args = ["legs", "export", "--model", str(model), "--observation", "extended+clock"]
    r = twin(*args, "--out", str(tmp_path / "p.npz"))
    assert r.returncode == 0, r.stderr
    meta = NumpyPolicy.load(tmp_path / "p.npz").meta
    assert meta["gait_clock"] == {"cadence": "fixed", "frequency_hz": 5.0, "duty": 0.6}
    # a legs config on another clock would mislabel it: bad input, nothing written
    legs = str(REPO / "configs" / "legs.yaml")
    r = twin(*args, "--out", str(tmp_path / "q.npz"), "--config", legs)
    assert r.returncode == 2 and "gait_clock" in r.stderr and "config.yaml" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "q.npz").exists()
