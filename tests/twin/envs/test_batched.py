"""The batched coupled env (``train.vec_env: batched``) is the DummyVecEnv of the same envs, to
the bit: observations, rewards, ends and info, through falls, time limits and resets, in one
process and over worker processes; and a robot's reset leaves the others' physics alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from legs.train import make_vec_env
from twin.envs.batched import CoupledBatchVecEnv, SubprocBatchVecEnv
from twin.envs.training import load_training

SEED = 3
N_ENVS = 3  # two coupled robots and the walking recipe's paper env
EPISODE_STEPS = 25  # short: the run goes through time limits as well as falls


def _venv(vec_env: str, workers: int = 1):
    training = load_training(
        Path("configs/train_walking.yaml"), {"n_envs": N_ENVS, "vec_env": vec_env}
    )
    batch = training.coupled.batch.model_copy(update={"workers": workers})
    training = training.__class__(
        training.coupled.model_copy(update={"batch": batch, "paper_envs": 1}),
        training.setup,
        training.legs.model_copy(
            update={"env": training.legs.env.model_copy(update={"episode_steps": EPISODE_STEPS})}
        ),
        training.source,
    )
    return make_vec_env(
        training.legs, SEED, training.make_env_factory(SEED), training.batched_vec_env
    )


def _same_info(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key, va in a.items():
        vb = b[key]
        if key == "episode":  # VecMonitor's: its wall time "t" is the clock's
            assert (va["r"], va["l"]) == (vb["r"], vb["l"])
        elif isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=key)
        elif isinstance(va, dict):
            _same_info(va, vb)
        else:
            assert va == vb or (va != va and vb != vb), key  # NaN is NaN


def _run(venv, actions: np.ndarray) -> list:
    out = [venv.reset()]
    for a in actions:
        out.append(venv.step(a))
    venv.close()
    return out


@pytest.mark.parametrize("workers", [1, 2], ids=["one-process", "two-workers"])
def test_the_batched_env_is_the_dummy_vec_env_to_the_bit(workers: int) -> None:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (60, N_ENVS, 4))
    batched = _venv("batched", workers)
    kind = CoupledBatchVecEnv if workers == 1 else SubprocBatchVecEnv
    assert isinstance(batched.venv, kind)
    got = _run(batched, actions)
    want = _run(_venv("dummy"), actions)
    np.testing.assert_array_equal(got[0], want[0])
    ends = 0
    for (obs, rew, done, infos), (obs_w, rew_w, done_w, infos_w) in zip(
        got[1:], want[1:], strict=True
    ):
        np.testing.assert_array_equal(obs, obs_w)
        np.testing.assert_array_equal(rew, rew_w)
        np.testing.assert_array_equal(done, done_w)
        for a, b in zip(infos, infos_w, strict=True):
            _same_info(a, b)
        ends += int(done[:2].sum())
    # the coupled robots' episodes ended (falls and time limits) and went on from resets
    assert ends >= 4
    assert any(i.get("TimeLimit.truncated") for step in got[1:] for i in step[3][:2])
    assert any(i.get("fell") for step in got[1:] for i in step[3][:2])


def test_a_reset_robot_leaves_the_others_physics_alone() -> None:
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.3, 0.3, (12, N_ENVS, 4))  # gentle: nobody falls
    runs = []
    for reset_one in (False, True):
        venv = _venv("batched").venv
        assert isinstance(venv, CoupledBatchVecEnv)
        venv.reset()
        rows = []
        for k, a in enumerate(actions):
            if reset_one and k == 4:
                venv.envs[1].reset(seed=99)  # robot 1 alone, out of the batch, then back
                venv.batch.take(1)
            obs, _, done, _ = venv.step(a)
            assert not done.any()
            rows.append(obs)
        venv.close()
        runs.append(np.array(rows))
    calm, with_reset = runs
    np.testing.assert_array_equal(with_reset[:, 0], calm[:, 0])
    assert not np.array_equal(with_reset[4:, 1], calm[4:, 1])
