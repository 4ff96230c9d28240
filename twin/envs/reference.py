"""A scripted reference gait for the coupled env: what a gait at the policy's rate can do on the
coupled body when it knows the plant's state.

Not a policy the robot could run: it reads the plant's hip and the world positions where its
feet landed (privileged state).  It measures the plant instead: run through
``twin legs eval --env coupled --policy reference`` it gives the same figures as a trained
policy, so that a design change (the servos' stiffness, the walking mode's share) can be judged
before any training, and it can demonstrate a gait to start one from.

The gait: each leg in turn is on the ground for ``duty`` of a stride of ``period_s`` (or of
the env's gait clock, in its phase: the similarity clock's cadence), the legs half a stride
apart.  On the ground the foot stays where it landed (its target: that point, ``press_m``
below the ground under the measured hip); in the air it swings from behind the hip to ahead
of it on a half-sine of height ``lift_m``.  The stride is the distance the body covers while a
foot stands, ``v * duty * period_s`` (a cycle covers ``v * period_s``: with the similarity
clock, dynamic similarity's stride).  At a setpoint below ``STAND_MPS`` both legs hold the zero
posture.  Targets are two-link inverse kinematics (the legs' link length and zero
posture, ``configs/legs.yaml``), commanded once per policy step like a policy's.
"""

from __future__ import annotations

import math

import numpy as np

from legs.config import LegsConfig
from twin.envs.config import ReferenceGaitConfig

STAND_MPS = 0.05  # below this setpoint the gait stands (choice: slower, a stride is under 2 cm)


class ReferenceGait:
    """The gait as a policy-like object: ``attach(env)`` once per env, ``act(obs)`` each step
    (the observation is ignored: the gait reads the env's plant)."""

    def __init__(self, legs: LegsConfig, cfg: ReferenceGaitConfig):
        self.cfg = cfg
        # the env it drives observes the gait clock where the gait follows it
        self.observation = "extended+body" + ("+clock" if cfg.period_s is None else "")
        self.link_m = legs.model.link_length_m
        self.lean_rad = legs.model.zero_posture_lean_rad
        self.foot_radius_m = legs.model.foot_radius_m  # the foot's centre is this above ground
        self.meta = {"policy": "reference gait", **cfg.model_dump()}
        self.env = None

    def attach(self, env) -> None:
        """Drive ``env`` (a :class:`twin.envs.coupled.PseudoLocomotionCoupledEnv`) from now."""
        self.env = env
        self._phase = 0.0
        self._planted: list[float | None] = [None, None]

    def ik(self, x_m: float, z_m: float) -> tuple[float, float]:
        """Hip and knee angles that put the foot at (x forward, z up) from the hip; beyond the
        leg's reach, the straight leg toward it."""
        link = self.link_m
        d = min(math.hypot(x_m, z_m), 2.0 * link * (1.0 - 1e-9))
        half_bend = math.acos(d / (2.0 * link))
        toward = math.atan2(x_m, -z_m)  # from straight down, forward positive
        thigh, shin = toward - half_bend, toward + half_bend
        return thigh + self.lean_rad, shin - thigh - 2.0 * self.lean_rad

    def act(self, obs: np.ndarray) -> np.ndarray:
        env, cfg = self.env, self.cfg
        if env is None:
            raise RuntimeError("ReferenceGait.attach(env) first")
        hip = env.plant.data.sensordata[env.plant.idx.hip_pos]
        v = env.v_setpoint_mps
        dt = env.dt
        r_foot = self.foot_radius_m
        ride = env.ride_height_m - r_foot  # the foot's centre under the hip at the ride height
        hip_x = hip[0] + v * dt  # where the hip will be when these targets hold
        walking = v > STAND_MPS
        if cfg.period_s is None:  # the env's gait clock, the phase the policy observes
            self._phase, hz = env.clock_now()
            stride = max(v, 0.0) * cfg.duty / hz if hz > 0.0 else 0.0
        else:
            stride = max(v, 0.0) * cfg.duty * cfg.period_s
            self._phase = (self._phase + dt / cfg.period_s) % 1.0 if walking else 0.0
        if not walking:  # the twin's stand: the zero posture
            self._planted = [None, None]
            return env.obs.targets_to_action(np.zeros(4))
        targets = []
        for leg in range(2):
            ph = (self._phase + 0.5 * leg) % 1.0
            if ph < cfg.duty:  # on the ground, where it landed
                if self._planted[leg] is None:
                    self._planted[leg] = hip_x + stride / 2.0 * (1.0 - 2.0 * ph / cfg.duty)
                x, z = self._planted[leg] - hip_x, r_foot - hip[2] - cfg.press_m
            else:  # swinging from behind the hip to ahead of it
                self._planted[leg] = None
                u = (ph - cfg.duty) / (1.0 - cfg.duty)
                x = stride * (u - 0.5)
                z = -ride + cfg.lift_m * math.sin(math.pi * u)
            targets += self.ik(x, z)
        return env.obs.targets_to_action(np.array(targets))
