"""The left-right mirror and the policy that is symmetric by construction (train.symmetric)."""

import numpy as np
import pytest

from legs.env import BODY_STATE, OBSERVATIONS, PseudoLocomotionEnv, observation_parts
from legs.export import NumpyPolicy, from_sb3
from legs.symmetry import mirror_for
from legs.train import make_ppo, make_vec_env


@pytest.mark.parametrize("kind", OBSERVATIONS)
def test_mirror_swaps_the_legs_and_is_its_own_inverse(legs_cfg, kind):
    m = mirror_for(kind)
    env = PseudoLocomotionEnv(config=legs_cfg, observation=kind)
    n = env.observation_space.shape[0]
    o = np.arange(1.0, n + 1)
    np.testing.assert_array_equal(m.obs(m.obs(o)), o)
    mo = m.obs(o)
    assert mo[0] == o[0]  # the body's velocity
    np.testing.assert_array_equal(mo[1:5], o[[3, 4, 1, 2]])  # hip_L <-> hip_R, knee_L <-> knee_R
    if kind.startswith("extended"):
        np.testing.assert_array_equal(mo[5:9], o[[7, 8, 5, 6]])  # joint velocities
        np.testing.assert_array_equal(mo[9:13], o[[11, 12, 9, 10]])  # previous action
    _, body, clock = observation_parts(kind)
    if clock:
        # the right foot's stance is the left's half a cycle later: the clock turns half over
        np.testing.assert_array_equal(mo[-2:], -o[-2:])
    if body:
        end = n - (2 if clock else 0)
        got = mo[end - len(BODY_STATE) : end] / o[end - len(BODY_STATE) : end]
        signs = dict(zip(BODY_STATE, got, strict=True))
        assert signs == {
            "hip_height_error_m": 1.0,
            "vertical_speed_mps": 1.0,
            "pitch_rad": 1.0,
            "pitch_rate_radps": 1.0,
            "heading_error_rad": -1.0,
            "yaw_rate_radps": -1.0,
        }
    np.testing.assert_array_equal(m.act(np.array([1.0, 2.0, 3.0, 4.0])), [3.0, 4.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="observation must be one of"):
        mirror_for("extended+roll")


def _symmetric_model(legs_cfg):
    import torch

    train = legs_cfg.train.model_copy(update={"symmetric": True, "n_envs": 1})
    cfg = legs_cfg.model_copy(update={"train": train})
    venv = make_vec_env(cfg, seed=0)
    model = make_ppo(cfg, venv, seed=0, log_dir=None)
    # perturbed weights, so that symmetry is not SB3's near-zero action head
    with torch.no_grad():
        for p in model.policy.parameters():
            p.add_(torch.randn_like(p) * 0.5)
        model.policy.log_std.copy_(torch.tensor([-1.0, -2.0, 0.0, 0.5]))
    return model, venv


def test_symmetric_policy_acts_the_mirror_in_the_mirror_world(legs_cfg, tmp_path):
    import torch

    model, venv = _symmetric_model(legs_cfg)
    m = mirror_for(legs_cfg.train.observation)
    rng = np.random.default_rng(0)
    space = venv.observation_space
    obs = rng.uniform(space.low, space.high, size=(256, *space.shape)).astype(np.float32)
    a, _ = model.predict(obs, deterministic=True)
    am, _ = model.predict(m.obs(obs).astype(np.float32), deterministic=True)
    np.testing.assert_allclose(am, m.act(a), atol=1e-6)
    assert np.abs(a[:, 0] - a[:, 2]).max() > 0.1  # not symmetric by doing the same with both legs
    policy = model.policy
    with torch.no_grad():
        t = torch.as_tensor(obs)
        tm = torch.as_tensor(m.obs(obs).astype(np.float32))
        np.testing.assert_allclose(policy.predict_values(tm), policy.predict_values(t), atol=1e-5)
        d, dm = policy.get_distribution(t), policy.get_distribution(tm)
        std = d.distribution.stddev.numpy()
        np.testing.assert_allclose(dm.distribution.stddev.numpy(), m.act(std), atol=1e-6)
        np.testing.assert_allclose(std[:, 0], std[:, 2])  # one noise for both hips
        acts = d.sample()
        _, logp, _ = policy.evaluate_actions(t, acts)
        _, logp_m, _ = policy.evaluate_actions(tm, torch.as_tensor(m.act(acts.numpy())))
        np.testing.assert_allclose(logp_m.numpy(), logp.numpy(), rtol=1e-5)
    # the export computes the same mean, and the saved model loads with its mirror
    path = tmp_path / "sym.npz"
    from_sb3(model, {"observation": legs_cfg.train.observation}).save(path)
    pol = NumpyPolicy.load(path)
    assert pol.mirror == m
    np.testing.assert_allclose(pol.act(obs), a, atol=1e-5)
    from stable_baselines3 import PPO

    model.save(tmp_path / "sym.zip")
    back = PPO.load(tmp_path / "sym.zip", device="cpu")
    np.testing.assert_allclose(back.predict(obs, deterministic=True)[0], a, atol=1e-6)
    venv.close()


def test_plain_export_has_no_mirror(tmp_path):
    p = NumpyPolicy([np.eye(2)], [np.zeros(2)], "tanh", {"observation": "paper"})
    p.save(tmp_path / "p.npz")
    assert NumpyPolicy.load(tmp_path / "p.npz").mirror is None


def test_a_mirror_of_another_observation_is_refused(legs_cfg):
    train = legs_cfg.train.model_copy(update={"symmetric": True, "n_envs": 1})
    cfg = legs_cfg.model_copy(update={"train": train})
    venv = make_vec_env(cfg, seed=0)
    with pytest.raises(
        ValueError, match=r"'extended\+body' observation has 19 values, the env gives 13"
    ):
        make_ppo(cfg, venv, seed=0, log_dir=None, observation="extended+body")
    venv.close()


def test_fine_tuning_a_plain_model_symmetric_keeps_its_weights_under_the_mirror(legs_cfg, tmp_path):
    from pathlib import Path

    from stable_baselines3 import PPO

    from legs.symmetric_policy import SymmetricActorCriticPolicy
    from legs.train import train

    shipped = Path(__file__).resolve().parents[2] / "legs" / "policies" / "walker_sb3.zip"
    small = {"symmetric": True, "n_envs": 1, "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    cfg = legs_cfg.model_copy(update={"train": legs_cfg.train.model_copy(update=small)})
    cfg = cfg.model_copy(update={"train": cfg.train.model_copy(update={"learning_rate": 1e-12})})
    run = tmp_path / "ft"
    run.mkdir()
    train(cfg, run, seed=0, total_timesteps=64, fine_tune=shipped, progress=False)
    model = PPO.load(run / "model.zip", device="cpu")
    assert isinstance(model.policy, SymmetricActorCriticPolicy)
    assert (model.n_steps, model.learning_rate) == (64, 1e-12)  # the config's, not the saved
    # the plain policy's mean averaged with its mirror image (the learning rate ~0 keeps them)
    plain = NumpyPolicy.load(shipped.with_name("walker.npz"))
    sym = NumpyPolicy.load(run / "policy.npz")
    m = mirror_for(cfg.train.observation)
    obs = np.random.default_rng(1).uniform(-0.5, 0.5, size=(64, len(m.obs_perm)))
    want = np.clip(0.5 * (plain._mean(obs) + m.act(plain._mean(m.obs(obs)))), -1.0, 1.0)
    np.testing.assert_allclose(sym.act(obs), want, atol=1e-6)


@pytest.mark.parametrize("wide_kind", ["extended+body", "extended+body+clock"])
def test_fine_tuning_onto_a_wider_observation_starts_as_the_saved_policy(
    legs_cfg, tmp_path, wide_kind
):
    """The shipped policy (``extended``) fine-tuned onto ``extended+body`` (and the gait
    clock): the new inputs start at zero weight, so the new policy acts as the symmetrised
    shipped one whatever the body state and the clock, and learns from there; with
    ``train.fine_tune_log_std`` it explores with that noise."""
    from pathlib import Path

    from legs.env import PseudoLocomotionEnv
    from legs.train import train

    shipped = Path(__file__).resolve().parents[2] / "legs" / "policies" / "walker_sb3.zip"
    small = {"symmetric": True, "n_envs": 1, "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    small |= {"learning_rate": 1e-12, "fine_tune_log_std": -3.0}
    cfg = legs_cfg.model_copy(update={"train": legs_cfg.train.model_copy(update=small)})
    run = tmp_path / "wide"
    run.mkdir()

    def make(rank: int = 0):
        return PseudoLocomotionEnv(config=cfg, observation=wide_kind)

    train(
        cfg, run, seed=0, total_timesteps=64, fine_tune=shipped, progress=False,
        make_env=make, observation=wide_kind,
    )  # fmt: skip
    from stable_baselines3 import PPO

    np.testing.assert_allclose(
        PPO.load(run / "model.zip", device="cpu").policy.log_std.detach().numpy(), -3.0, atol=1e-6
    )
    plain = NumpyPolicy.load(shipped.with_name("walker.npz"))
    wide = NumpyPolicy.load(run / "policy.npz")
    m, m_wide = mirror_for("extended"), mirror_for(wide_kind)
    rng = np.random.default_rng(2)
    obs = rng.uniform(-0.5, 0.5, size=(64, len(m_wide.obs_perm)))
    base = obs[:, : len(m.obs_perm)]
    want = np.clip(0.5 * (plain._mean(base) + m.act(plain._mean(m.obs(base)))), -1.0, 1.0)
    np.testing.assert_allclose(wide.act(obs), want, atol=1e-6)


@pytest.mark.parametrize("symmetric", [False, True])
def test_an_untrained_policy_starts_in_the_zero_posture_when_asked(legs_cfg, symmetric):
    """``train.start_posture: zero_pose``: before training the policy's mean action commands the
    legs' zero posture (their standing posture); ``range_mid`` the middle of the joints' ranges."""
    env = PseudoLocomotionEnv(config=legs_cfg, observation=legs_cfg.train.observation)
    zero = env.obs.targets_to_action(np.zeros(4))
    obs = np.random.default_rng(3).uniform(-0.5, 0.5, size=(32, env.observation_space.shape[0]))
    for posture, want in (("zero_pose", zero), ("range_mid", np.zeros(4))):
        t = legs_cfg.train.model_copy(
            update={"start_posture": posture, "symmetric": symmetric, "n_envs": 1}
        )
        cfg = legs_cfg.model_copy(update={"train": t})
        venv = make_vec_env(cfg, 0)
        model = make_ppo(cfg, venv, seed=0, log_dir=None)
        act, _ = model.predict(obs.astype(np.float32), deterministic=True)
        venv.close()
        np.testing.assert_allclose(act, np.tile(want, (32, 1)), atol=0.05)
    assert np.all(np.abs(zero) > 0.1)  # the two start apart
