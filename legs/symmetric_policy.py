"""An SB3 actor-critic that is left-right symmetric by construction (``train.symmetric``).

The action's mean is ``(f(o) + M_a f(M_o o)) / 2``, where ``f`` is the usual actor MLP and
``M_o``, ``M_a`` are the mirror (:mod:`legs.symmetry`); so ``mean(M_o o) = M_a mean(o)`` holds
exactly, for any weights.  The two legs share one action noise (the mean of their log-stds), and
the value is averaged over the two worlds in the same way (the reward is mirror-symmetric).  The
NumPy export (:func:`legs.export.from_sb3`) carries the mirror and computes the same mean.

Imported by training only (it needs PyTorch; the twin runs the export).
"""

from __future__ import annotations

import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy

from legs.symmetry import Mirror


class SymmetricActorCriticPolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` with the mirror of :mod:`legs.symmetry` (``mirror``: its
    :meth:`Mirror.to_meta` dict, so that the model saves and loads as SB3 models do)."""

    def __init__(self, *args, mirror: dict, **kwargs):
        super().__init__(*args, **kwargs)
        if not isinstance(self.action_dist, DiagGaussianDistribution):
            raise ValueError("a symmetric policy needs a Box action space (diagonal Gaussian)")
        self.mirror = Mirror.from_meta(mirror)
        self._mirror_meta = dict(mirror)
        m = self.mirror
        self.register_buffer("_obs_perm", th.tensor(m.obs_perm, dtype=th.long), persistent=False)
        self.register_buffer("_obs_sign", th.tensor(m.obs_sign), persistent=False)
        self.register_buffer("_act_perm", th.tensor(m.act_perm, dtype=th.long), persistent=False)
        self.register_buffer("_act_sign", th.tensor(m.act_sign), persistent=False)

    def _get_constructor_parameters(self) -> dict:
        return super()._get_constructor_parameters() | {"mirror": self._mirror_meta}

    def _both_worlds(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """The symmetric mean action and value of a batch of observations."""
        obs = obs.float()
        mirrored = obs[:, self._obs_perm] * self._obs_sign
        features = self.extract_features(th.cat([obs, mirrored]))
        if self.share_features_extractor:
            latent_pi, latent_vf = self.mlp_extractor(features)
        else:
            pi_features, vf_features = features
            latent_pi = self.mlp_extractor.forward_actor(pi_features)
            latent_vf = self.mlp_extractor.forward_critic(vf_features)
        n = obs.shape[0]
        mean = self.action_net(latent_pi)
        mean = 0.5 * (mean[:n] + mean[n:][:, self._act_perm] * self._act_sign)
        value = self.value_net(latent_vf)
        return mean, 0.5 * (value[:n] + value[n:])

    def _dist(self, mean: th.Tensor):
        log_std = 0.5 * (self.log_std + self.log_std[self._act_perm])
        return self.action_dist.proba_distribution(mean, log_std)

    def forward(self, obs: th.Tensor, deterministic: bool = False):
        mean, values = self._both_worlds(obs)
        distribution = self._dist(mean)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob

    def evaluate_actions(self, obs: th.Tensor, actions: th.Tensor):
        mean, values = self._both_worlds(obs)
        distribution = self._dist(mean)
        return values, distribution.log_prob(actions), distribution.entropy()

    def get_distribution(self, obs: th.Tensor):
        return self._dist(self._both_worlds(obs)[0])

    def predict_values(self, obs: th.Tensor) -> th.Tensor:
        return self._both_worlds(obs)[1]
