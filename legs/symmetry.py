"""The legs' left-right mirror: how an observation and an action look in the mirror world.

The robot is symmetric about its sagittal plane (configs/legs.yaml: two equal legs, their
hinges parallel to the body's lateral axis), and so is Algorithm 1's reward.  A walking gait is
then symmetric too: what the left leg does in a state, the right leg does in the mirrored state.
A policy that keeps this by construction (:mod:`legs.symmetric_policy`, Abdolhosseini, Ling,
Xie, van de Panne and Yin, "On Learning Symmetric Locomotion", MIG 2019: the network
architecture approach) cannot settle on a one-legged gait; one trained without it on the coupled
body did (issue 9: the right foot on the ground 32-58 % of the time, the left 0-2 %).

The mirror swaps the legs (``legs.model.JOINTS``: hip_L, knee_L, hip_R, knee_R): the hinges are
parallel, so a joint's angle keeps its sign.  Of the body state (``legs.env.BODY_STATE``) the
heading error and the yaw rate change sign; height, vertical speed, pitch and pitch rate keep it.
The gait clock (``legs.env.CLOCK``) gives the right foot the left's stance half a cycle later
(``env.gait_clock``), so in the mirror world the clock is half a cycle on: its sine and cosine
change sign.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legs.env import BODY_STATE, CLOCK, observation_parts
from legs.model import JOINTS

# the joint each joint becomes in the mirror world
_SWAP = {"hip_L": "hip_R", "knee_L": "knee_R", "hip_R": "hip_L", "knee_R": "knee_L"}
JOINT_PERM = tuple(JOINTS.index(_SWAP[j]) for j in JOINTS)
# the body state's lateral quantities, which turn the other way in the mirror world
_BODY_FLIPPED = ("heading_error_rad", "yaw_rate_radps")


@dataclass(frozen=True)
class Mirror:
    """``obs(o)[i] = o[obs_perm[i]] * obs_sign[i]``, the same for actions."""

    obs_perm: tuple[int, ...]
    obs_sign: tuple[float, ...]
    act_perm: tuple[int, ...]
    act_sign: tuple[float, ...]

    def obs(self, o: np.ndarray) -> np.ndarray:
        """The mirrored observation (or batch of them, observations along the last axis)."""
        return np.asarray(o)[..., list(self.obs_perm)] * np.asarray(self.obs_sign)

    def act(self, a: np.ndarray) -> np.ndarray:
        """The mirrored action (or batch)."""
        return np.asarray(a)[..., list(self.act_perm)] * np.asarray(self.act_sign)

    def to_meta(self) -> dict:
        return {k: list(getattr(self, k)) for k in ("obs_perm", "obs_sign", "act_perm", "act_sign")}

    @classmethod
    def from_meta(cls, meta: dict) -> Mirror:
        return cls(
            tuple(int(i) for i in meta["obs_perm"]),
            tuple(float(s) for s in meta["obs_sign"]),
            tuple(int(i) for i in meta["act_perm"]),
            tuple(float(s) for s in meta["act_sign"]),
        )


def mirror_for(observation: str) -> Mirror:
    """The mirror of an observation kind (``legs.env.OBSERVATIONS``) and of the action."""
    base, body_state, clock = observation_parts(observation)
    n = len(JOINTS)
    # the layout of legs.env.Observation.build: velocity, joint angles, [joint velocities,
    # previous action], [body state], [gait clock]
    blocks = 3 if base == "extended" else 1
    perm = [0] + [1 + b * n + j for b in range(blocks) for j in JOINT_PERM]
    sign = [1.0] * len(perm)
    if body_state:
        start = len(perm)
        perm += [start + i for i in range(len(BODY_STATE))]
        sign += [-1.0 if name in _BODY_FLIPPED else 1.0 for name in BODY_STATE]
    if clock:
        start = len(perm)
        perm += [start + i for i in range(len(CLOCK))]
        sign += [-1.0] * len(CLOCK)
    return Mirror(tuple(perm), tuple(sign), JOINT_PERM, (1.0,) * n)
