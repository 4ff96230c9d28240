"""Body-motion sources: where the legs' base goes (DESIGN.md, Body-motion sources for the legs).

The env asks its source for the body velocity of each policy step and never needs to know which
source it has. ``paper`` is Algorithm 2; ``constant`` is the evaluation's steady speed; ``replay``
and ``coupled`` (later work) implement the same protocol.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from legs.config import PaperMotionConfig


class BodyMotion(Protocol):
    """Gives the forward body velocity (m/s) for each policy step of an episode."""

    def reset(self, rng: np.random.Generator) -> float:
        """Start an episode; returns the velocity of the first policy step."""
        ...

    def step(self, rng: np.random.Generator) -> float:
        """Advance one policy step; returns the velocity for the next one."""
        ...


class PaperMotion:
    """Algorithm 2 of the paper: a randomly changing body velocity.

    Reading of the pseudo-code (it is ambiguous): at policy step ``i``, if ``i mod k == 0`` the
    velocity takes a uniform jump ``X ~ U(a, b)``, else a small Gaussian jitter ``c * Y`` with
    ``Y ~ N(mu, sigma^2)``. X and Y are drawn afresh each time they are used: the pseudo-code
    writes the draws once, above the loop, but drawn once per episode they would be constants,
    and the velocity a deterministic ramp by X every k steps plus a fixed drift c*Y per step,
    which is not the "randomly changing v_body" the paper's text describes. The C-style reading
    ``if (i mod k)`` puts the large uniform jump on k-1 of every k steps: the velocity becomes a
    fast random walk (0.17 m/s rms per 50 ms) pinned at the clip bounds, and the steady speeds
    of the paper's own evaluation (Fig. 5) would never occur in training. The clip to ``[0,
    v_max]`` is applied after both branches, so the velocity is never negative (the pseudo-code
    clips only after X, which lets the jitter push it below zero). The episode starts at rest
    (``v = 0``), so the first step's jump starts it moving; with ``start_max_mps`` (not the
    paper's) it starts at a speed drawn uniformly up to that, and the jump follows.
    """

    def __init__(self, cfg: PaperMotionConfig):
        self.cfg = cfg
        self._sigma = float(np.sqrt(cfg.sigma2))
        self._i = 0
        self._v = 0.0

    def _advance(self, rng: np.random.Generator) -> float:
        c = self.cfg
        if self._i % c.k == 0:
            self._v += rng.uniform(c.a, c.b)
        else:
            self._v += c.c * rng.normal(c.mu, self._sigma)
        self._v = float(np.clip(self._v, 0.0, c.v_max_mps))
        self._i += 1
        return self._v

    def reset(self, rng: np.random.Generator) -> float:
        top = self.cfg.start_max_mps
        # no draw at 0: the paper's episodes, and every run before the option, stay bit for bit
        self._i, self._v = 0, (float(rng.uniform(0.0, top)) if top > 0 else 0.0)
        return self._advance(rng)

    def step(self, rng: np.random.Generator) -> float:
        return self._advance(rng)


class ConstantMotion:
    """Start at rest, ramp at ``accel_mps2`` to ``speed_mps`` and hold it (the paper's Fig. 5)."""

    def __init__(self, speed_mps: float, accel_mps2: float, policy_dt_s: float):
        if speed_mps < 0 or accel_mps2 <= 0:
            raise ValueError("speed_mps must be >= 0 and accel_mps2 > 0")
        self.speed_mps = speed_mps
        self._dv = accel_mps2 * policy_dt_s
        self._v = 0.0

    def reset(self, rng: np.random.Generator) -> float:
        self._v = 0.0
        return self.step(rng)

    def step(self, rng: np.random.Generator) -> float:
        self._v = min(self.speed_mps, self._v + self._dv)
        return self._v


def make_motion(cfg: PaperMotionConfig) -> BodyMotion:
    """The source named in the config."""
    if cfg.source == "paper":
        return PaperMotion(cfg)
    raise ValueError(f"unknown body-motion source {cfg.source!r}")
