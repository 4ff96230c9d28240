"""Gymnasium envs whose body is the twin's plant (DESIGN.md, Body-motion sources: ``coupled``).

Importing this package registers ``PseudoLocomotionCoupled-v0``.
"""

import gymnasium as gym

ENV_ID = "PseudoLocomotionCoupled-v0"

if ENV_ID not in gym.registry:
    from legs.env import default_config

    # the episode length belongs to the TimeLimit wrapper, as for PseudoLocomotion-v0: the
    # paper's 500 steps (configs/legs.yaml, env.episode_steps)
    gym.register(
        id=ENV_ID,
        entry_point="twin.envs.coupled:PseudoLocomotionCoupledEnv",
        max_episode_steps=default_config().env.episode_steps,
    )
