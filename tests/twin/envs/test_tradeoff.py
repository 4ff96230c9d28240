"""``twin legs tradeoff`` (twin/envs/tradeoff.py): a walker's servo targets scaled about the zero
posture, flown at constant speeds for each walking share, one row each."""

from __future__ import annotations

import json

import numpy as np
import pytest
from flights import REPO, run_twin

from legs.export import NumpyPolicy
from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.envs.tradeoff import ScaledPolicy, with_share
from twin.envs.training import load_training

WALKER = REPO / "legs" / "policies" / "walker.npz"


def test_a_scaled_policy_runs_between_the_zero_posture_and_itself() -> None:
    training = load_training(REPO / "configs" / "train_walking.yaml")
    policy = NumpyPolicy.load(WALKER)
    env = PseudoLocomotionCoupledEnv(
        config=training.coupled,
        setup=training.setup,
        observation=policy.observation,
        body_state=False,
        clock=False,
    )
    obs, _ = env.reset(seed=0)
    zero = env.obs.targets_to_action(np.zeros(4))
    acts = {}
    for k in (0.0, 0.5, 1.0):
        scaled = ScaledPolicy(policy, k)
        with pytest.raises(RuntimeError, match="attach"):
            scaled.act(obs)
        scaled.attach(env)
        acts[k] = scaled.act(obs)
    np.testing.assert_allclose(acts[0.0], zero)
    np.testing.assert_allclose(acts[1.0], policy.act(obs))
    np.testing.assert_allclose(acts[0.5], (acts[0.0] + acts[1.0]) / 2)
    # a share at every speed in place of the twin's schedule
    shared = with_share(training, 0.9).setup.twin.autopilot.weight_support
    assert shared.share_at(0.2) == shared.share_at(1.5) == 0.9
    assert with_share(training, None) is training


def test_the_command_gives_a_row_for_each_share_scale_and_speed(tmp_path) -> None:
    res = run_twin(
        "legs", "tradeoff", "--scales", "0,0.5", "--shares", "schedule,0.9", "--speeds", "0.5",
        "--json", "--out", str(tmp_path / "t"), cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    rows = json.loads(res.stdout)["rows"]
    assert [(r["vehicle_share"], r["scale"]) for r in rows] == [
        (None, 0.0), (None, 0.5), (0.9, 0.0), (0.9, 0.5),
    ]  # fmt: skip
    # the zero posture held walks the window (its feet dragged): its figures are there
    held = rows[0]
    assert held["fell_at_x_m"] is None and 0.0 < held["airframe_pitch_max_deg"] < 45.0
    for args, says in [
        (["--shares", "0.9,most"], "--shares: '0.9,most' is not a comma-separated list"),
        (["--scales", "-1"], "--scales: '-1': give one or more numbers in [0, 2]"),
    ]:
        bad = run_twin("legs", "tradeoff", *args, "--out", str(tmp_path / "b"), cwd=tmp_path)
        assert bad.returncode == 2 and says in bad.stderr, bad.stderr
        assert not (tmp_path / "b").exists()
