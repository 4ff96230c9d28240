"""Training on the coupled env with the legs' machinery: a smoke run of a few hundred samples,
resume, the export, the learning curve's score; ``twin legs train --env coupled``'s bad input;
``twin bench train``'s figures (a short smoke run: the rates themselves are the machine's)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from flights import PAPER_TWIN

from legs.export import NumpyPolicy
from legs.train import train
from twin.envs.training import load_training
from twin.settings import load_setup

REPO = Path(__file__).resolve().parents[3]
SMALL = {"n_envs": 1, "n_steps": 64, "batch_size": 32, "n_epochs": 1}


def _twin(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = os.environ | {"PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "twin", *args], capture_output=True, text=True, cwd=cwd, env=env
    )


def test_a_short_training_run_exports_a_policy_that_acts_as_sb3(tmp_path) -> None:
    from dataclasses import replace

    from stable_baselines3 import PPO

    tr = load_training(None, SMALL)  # one env: on the coupled body only
    tr = replace(tr, coupled=tr.coupled.model_copy(update={"paper_envs": 0}))
    run = tmp_path / "run"
    run.mkdir()
    summary = train(
        tr.legs,
        run,
        seed=0,
        total_timesteps=256,
        progress=False,
        make_env=tr.make_env_factory(0),
        score_key="episode_score",
        extra_meta=tr.meta(),
        observation=tr.meta()["observation"],
    )
    assert summary["samples"] == 256
    policy = NumpyPolicy.load(run / "policy.npz")
    assert policy.observation == "extended+body"
    assert policy.meta["env"] == "PseudoLocomotionCoupled-v0"
    model = PPO.load(run / "model.zip", device="cpu")
    env = tr.make_env_factory(5)()
    # env rank r of a vector env gets seed + r, built in this process or in a subprocess
    assert [tr.make_env_factory(5)(r).plant.aero_config.seed for r in (1, 0)] == [6, 5]
    obs, _ = env.reset(seed=5)
    for _ in range(3):
        want, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(policy.act(obs), np.clip(want, -1, 1), atol=1e-5)
        obs, *_ = env.step(want)
    # the learning curve's return is Algorithm 1's score (here equal to the training return:
    # the optional terms are off)
    rows = list(csv.DictReader((run / "learning_curve.csv").open()))
    assert rows and set(rows[0]) == {"samples", "return", "length", "wall_s", "train_return"}
    assert all(float(r["return"]) == pytest.approx(float(r["train_return"])) for r in rows)
    assert all(-500.0 <= float(r["return"]) <= 500.0 for r in rows)
    # resume goes on counting; TensorBoard logs are written
    again = tmp_path / "again"
    again.mkdir()
    summary = train(
        tr.legs,
        again,
        seed=0,
        total_timesteps=64,
        resume=run / "model.zip",
        progress=False,
        make_env=tr.make_env_factory(0),
        score_key="episode_score",
        extra_meta=tr.meta(),
    )
    assert summary["samples"] == 320
    assert any((again / "logs").glob("events.out.tfevents.*"))


def test_train_coupled_refuses_a_model_of_another_observation(tmp_path) -> None:
    """A model whose observation is not the first values of the env's (here Acrobot's six)
    cannot start a run; the shipped policy's (the first 13 of the 19) can (train.widen_into)."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    from twin.cli.legs import _train_coupled
    from twin.errors import InputError

    other = tmp_path / "acrobot.zip"
    PPO("MlpPolicy", gym.make("Acrobot-v1"), n_steps=16, batch_size=16, device="cpu").save(other)
    out = tmp_path / "t"
    with pytest.raises(InputError) as err:
        _train_coupled(None, out, 0, False, None, {}, None, other)
    line = str(err.value)
    assert "--fine-tune" in line and "(6,)" in line and "(19,)" in line
    assert "\n" not in line
    assert not out.exists()  # checked before the run folder is made
    res = _twin("legs", "train", "--env", "walking", cwd=tmp_path)
    assert res.returncode == 2 and "--env" in res.stderr


def test_bench_train_prints_both_envs_and_their_ratios(tmp_path) -> None:
    out = tmp_path / "b"
    res = _twin(
        "bench", "train", "--json", "--seconds", "0.1", "--n-steps", "16", "--n-envs", "2",
        "--vec-env", "subproc", "--batch-sizes", "1,2", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s == json.loads((out / "summary.json").read_text())
    for k in ("paper_env_steps_per_s", "coupled_env_steps_per_s", "coupled_ppo_samples_per_s",
              "batched_env_steps_per_s", "batched_ppo_samples_per_s"):  # fmt: skip
        assert s[k] > 0
    # the batched env against its sizes, the one training uses (--n-envs) among them
    assert set(s["batched_env_steps_per_s_by_n"]) == {"1", "2"}
    assert s["batched_env_steps_per_s"] == s["batched_env_steps_per_s_by_n"]["2"]
    assert s["batched_n_envs"] == 2 and s["batched_threads"] >= 1
    assert s["batched_ppo_vs_paper"] == pytest.approx(
        s["batched_ppo_samples_per_s"] / s["paper_ppo_samples_per_s"], rel=1e-2
    )
    assert s["coupled_env_vs_paper"] == pytest.approx(
        s["coupled_env_steps_per_s"] / s["paper_env_steps_per_s"], rel=1e-2
    )
    assert s["coupled_minutes_per_1m_samples"] == pytest.approx(
        1e6 / s["coupled_ppo_samples_per_s"] / 60, rel=1e-2
    )
    assert s["ppo_samples_per_rollout"] == 32
    # the coupled env's PPO in subprocesses, the paper's baseline as legs.yaml trains it
    assert (s["ppo_n_envs"], s["ppo_vec_env"]) == (2, "subproc")
    own = load_setup(PAPER_TWIN).legs.train
    assert (s["paper_ppo_n_envs"], s["paper_ppo_vec_env"]) == (own.n_envs, own.vec_env)


def test_eval_coupled_prints_the_acceptance_figures(tmp_path) -> None:
    # a policy that holds the zero posture, exported as training would export one
    hold = (0.0 - 0.25) / 1.25
    pol = NumpyPolicy(
        [np.zeros((4, 19))], [np.full(4, hold)], "tanh", {"observation": "extended+body"}
    )
    pol.save(tmp_path / "hold.npz")
    out = tmp_path / "e"
    res = _twin(
        "legs", "eval", "--env", "coupled", "--policy", str(tmp_path / "hold.npz"), "--speeds",
        "0.5", "--episodes", "1", "--json", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["env"] == "coupled" and s["episodes"] == 1
    row = s["speeds"][0]
    for key in (
        "airframe_pitch_deg",
        "hip_height_error_m",
        "both_feet_off_frac",
        "velocity_rmse_mps",
    ):
        assert key in row
    assert set(row["airframe_pitch_deg"]) == {"max_abs", "std"}
    assert (out / "summary.json").is_file()


def test_paper_envs_train_beside_the_coupled_ones_and_a_symmetric_policy_exports(tmp_path):
    """``paper_envs``: the last ranks are the paper's env, with the coupled env's observation;
    the learning curve logs the coupled episodes only.  ``train.symmetric`` on the coupled
    body's observation (extended+body) exports with its mirror."""
    from dataclasses import replace

    from legs.config import LegsConfig
    from legs.env import PseudoLocomotionEnv
    from legs.symmetry import mirror_for
    from twin.config import load
    from twin.envs.coupled import PseudoLocomotionCoupledEnv

    tr = load_training(None, SMALL | {"n_envs": 2, "symmetric": True})
    env = tr.legs.env.model_copy(update={"episode_steps": 20})
    tr = replace(
        tr,
        coupled=tr.coupled.model_copy(update={"paper_envs": 1}),
        legs=tr.legs.model_copy(update={"env": env}),
    )
    make = tr.make_env_factory(0)
    coupled, paper = make(0), make(1)
    assert isinstance(coupled, PseudoLocomotionCoupledEnv)
    assert isinstance(paper, PseudoLocomotionEnv)
    assert paper.observation_space == coupled.observation_space
    assert paper.cfg == load(REPO / "configs" / "legs.yaml", LegsConfig)  # as written
    run = tmp_path / "run"
    run.mkdir()
    train(
        tr.legs,
        run,
        seed=0,
        total_timesteps=128,
        progress=False,
        make_env=make,
        score_key="episode_score",
        extra_meta=tr.meta(),
        observation=tr.meta()["observation"],
    )
    rows = list(csv.DictReader((run / "learning_curve.csv").open()))
    assert len(rows) >= 64 // 20 and all(int(r["length"]) <= 20 for r in rows)
    policy = NumpyPolicy.load(run / "policy.npz")
    assert policy.meta["paper_envs"] == 1
    assert policy.mirror == mirror_for("extended+body")


def test_paper_envs_must_leave_a_coupled_env(tmp_path) -> None:
    from twin.errors import InputError

    text = (REPO / "configs" / "train_coupled.yaml").read_text()
    cfg = tmp_path / "train_coupled.yaml"
    cfg.write_text(text.replace("twin: twin_paper.yaml", f"twin: {PAPER_TWIN}") + "paper_envs: 4\n")
    tr = load_training(cfg)
    with pytest.raises(InputError, match=r"paper_envs: 4 leaves none of train.n_envs \(4\)"):
        tr.make_env_factory(0)


def test_the_paper_envs_can_train_on_the_papers_episodes_from_rest(tmp_path) -> None:
    """``paper_start_max_mps``: the paper envs' episodes start where it says, whatever the legs
    file trains the coupled envs on; the export records it; beyond Algorithm 2's top speed it
    is bad input, named."""
    import numpy as np

    from twin.errors import InputError

    text = (REPO / "configs" / "train_coupled.yaml").read_text()
    text = text.replace("twin: twin_paper.yaml", f"twin: {PAPER_TWIN}")
    cfg = tmp_path / "train_coupled.yaml"
    cfg.write_text(text)
    written = load_training(cfg, SMALL | {"n_envs": 2})
    assert written.paper_legs == written.setup.paper_legs
    assert "paper_start_max_mps" not in written.meta()
    cfg.write_text(text + "paper_start_max_mps: 0.0\n")
    tr = load_training(cfg, SMALL | {"n_envs": 2})
    fast = written.setup.paper_legs.env.body_motion.model_copy(update={"start_max_mps": 1.5})
    legs = tr.setup.paper_legs.model_copy(
        update={"env": tr.setup.paper_legs.env.model_copy(update={"body_motion": fast})}
    )
    from dataclasses import replace

    tr = replace(tr, setup=replace(tr.setup, paper_legs=legs))
    paper = tr.make_env_factory(0)(1)
    assert paper.cfg.env.body_motion.start_max_mps == 0.0
    assert paper.cfg.env.body_motion.v_max_mps == fast.v_max_mps
    # from rest: the first step's speed is Algorithm 2's first jump alone, at most b
    firsts = []
    for s in range(8):
        paper.reset(seed=s)
        firsts.append(paper._v)
    assert max(firsts) <= fast.b + 1e-9 and np.ptp(firsts) > 0
    assert tr.meta()["paper_start_max_mps"] == 0.0
    cfg.write_text(text + "paper_start_max_mps: 9.0\n")
    with pytest.raises(InputError, match=r"paper_start_max_mps: 9.0 is beyond the paper mot"):
        load_training(cfg)


def test_the_walking_recipe_is_the_coupled_training_on_the_walking_robot() -> None:
    from twin.envs.training import load_training

    base = load_training(REPO / "configs" / "train_coupled.yaml")
    walking = load_training(REPO / "configs" / "train_walking.yaml")
    servo = walking.setup.legs.servo
    assert (servo.kp_of("knee_L"), servo.kp_of("hip_R")) == (10.0, 12.5)
    # the walking robot (twin.yaml) leaves more of the weight to the legs than twin_paper.yaml's
    # walking mode the faster it walks
    support = (
        walking.setup.twin.autopilot.weight_support,
        base.setup.twin.autopilot.weight_support,
    )
    assert [support[0].share_at(v) for v in (0.0, 0.5, 1.0)] == pytest.approx([0.75, 0.75, 0.55])
    assert support[1].by_speed is None and support[1].vehicle_share == 0.75
    terms = walking.coupled.reward_terms
    weights = (terms.hip_torque, terms.ground_force, terms.action_rate, terms.pitch_rate)
    extra = (terms.pitch, terms.flight, terms.feet_off, terms.clock)
    assert (*weights, *extra) == (0.5, 0.5, 0.02, 0.05, 10.0, 2.0, 2.0, 4.0)
    assert (walking.legs.train.start_posture, walking.legs.train.log_std_init) == ("zero_pose", -2)
    assert walking.setup.twin.policy.targets == "ramp"
    start = {"start_posture": "zero_pose", "log_std_init": -2.0, "fine_tune_log_std": -3.0}
    # and PPO's minibatch by the learning curve (docs/runs/minibatch_study.md)
    start["batch_size"] = 1024
    # on the batched env (twin/envs/batched.py): 16 envs, the rollout of 4 x 2048, a quarter of
    # them the paper's env as one of the base's four, a worker process a core
    start |= {"vec_env": "batched", "n_envs": 16, "n_steps": 512}
    assert walking.coupled.train == base.coupled.train | start
    assert walking.legs.train.batch_size == 1024
    rollout = walking.legs.train.n_steps * walking.legs.train.n_envs
    assert rollout == base.legs.train.n_steps * base.legs.train.n_envs
    assert walking.coupled.paper_envs / 16 == base.coupled.paper_envs / base.legs.train.n_envs
    assert (walking.coupled.batch.workers, walking.coupled.batch.threads) == (2, 1)
    # the policy observes the gait clock (legs.yaml env.gait_clock)
    assert walking.coupled.env == base.coupled.env.model_copy(update={"clock": True})
    same = {
        "env": base.coupled.env,
        "twin": base.coupled.twin,
        "reward_terms": base.coupled.reward_terms,
        "train": base.coupled.train,
        "paper_envs": base.coupled.paper_envs,
        "batch": base.coupled.batch,
    }
    assert walking.coupled.model_copy(update=same) == base.coupled
    want = base.legs.model_copy(
        update={"servo": walking.legs.servo, "train": base.legs.train.model_copy(update=start)}
    )
    assert walking.legs == want
