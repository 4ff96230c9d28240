"""The policy as plain NumPy weights, with an inference function that needs no PyTorch.

The twin runs the policy from these files (DESIGN.md: no PyTorch at run time). The forward pass
is the deterministic one of SB3's ``ActorCriticPolicy``: the actor MLP, the action head (the mean
of the Gaussian), then the clip to the action space that ``model.predict`` applies.  A policy
trained symmetric (``train.symmetric``, :mod:`legs.symmetric_policy`) carries its mirror in
``meta["mirror"]`` and averages the two worlds' means as it did in training.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from legs.symmetry import Mirror

_ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0)}


@dataclass(frozen=True)
class NumpyPolicy:
    """An exported policy: ``act(obs) -> action`` in [-1, 1]."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    activation: str
    meta: dict

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic action for one observation (n_obs,) or a batch (n, n_obs)."""
        x = np.asarray(obs, dtype=np.float64)
        mean = self._mean(x)
        if self.mirror is not None:
            mean = 0.5 * (mean + self.mirror.act(self._mean(self.mirror.obs(x))))
        return np.clip(mean, -1.0, 1.0)

    def _mean(self, x: np.ndarray) -> np.ndarray:
        f = _ACTIVATIONS[self.activation]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w.T + b
            if i < last:
                x = f(x)
        return x

    @cached_property
    def mirror(self) -> Mirror | None:
        """The left-right mirror of a policy trained symmetric, else None."""
        return Mirror.from_meta(self.meta["mirror"]) if "mirror" in self.meta else None

    @property
    def observation(self) -> str:
        """Which observation the policy was trained on ("paper" or "extended")."""
        return self.meta["observation"]

    def save(self, path: Path) -> None:
        arrays = {f"w{i}": w for i, w in enumerate(self.weights)}
        arrays |= {f"b{i}": b for i, b in enumerate(self.biases)}
        meta = self.meta | {"activation": self.activation}
        np.savez(path, meta=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path: Path) -> NumpyPolicy:
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            n = sum(1 for k in z.files if k.startswith("w"))
            weights = [z[f"w{i}"] for i in range(n)]
            biases = [z[f"b{i}"] for i in range(n)]
        return cls(weights, biases, meta.pop("activation"), meta)


def from_sb3(model, meta: dict) -> NumpyPolicy:
    """Read the actor of an SB3 PPO model (MLP policy) into a :class:`NumpyPolicy`."""
    import torch

    policy = model.policy
    layers = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    layers.append(policy.action_net)
    act = type(policy.mlp_extractor.policy_net[1]).__name__.lower()
    activation = {"tanh": "tanh", "relu": "relu"}[act]
    weights = [lay.weight.detach().cpu().numpy().astype(np.float64) for lay in layers]
    biases = [lay.bias.detach().cpu().numpy().astype(np.float64) for lay in layers]
    mirror = getattr(policy, "mirror", None)  # legs.symmetric_policy
    extra = {"mirror": mirror.to_meta()} if mirror is not None else {}
    return NumpyPolicy(weights, biases, activation, dict(meta) | extra)
