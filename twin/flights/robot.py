"""The twin's run loop: one master clock in integer microseconds that steps JSBSim and MuJoCo in
lockstep at the physics rate and runs mocap, estimator and policy at their own rates.

One physics step, at time t (both engines at t):
1. read the quadrotor (JSBSim) and set the leg base, which carries the airframe's replica, to its
   state and the forces it feels;
2. mocap captures the CG at its rate; frames that have arrived (latency) update the filter;
3. at the policy rate the policy reads the estimated forward velocity and sets the servo targets
   (from the NumPy export, no PyTorch): of the twin's servos, or of its shadow model, whose joint
   angles the twin's servos then follow every step;
4. MuJoCo steps to t + dt; the force between the replica and the rest is the legs' load;
5. the flight controller reads the vehicle at t, and JSBSim steps to t + dt with the load at the
   attachment point (``Quadrotor.step_with_load``: in this same step, not the next).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from aero.controller import FlightController, Mode, Setpoint
from aero.frames import (
    flu_to_frd,
    frd_to_flu,
    ned_to_world,
    quat_ned_to_world,
    quat_to_rotmat,
    world_to_ned,
    yaw_ned_to_world,
    yaw_world_to_ned,
)
from aero.quadrotor import G0_MPS2, Quadrotor
from legs.env import Observation
from legs.export import NumpyPolicy
from legs.model import JOINTS, LegModel
from twin.cosim.scene import Airframe, CoupledLegs
from twin.onboard.estimator import VelocityEstimator
from twin.onboard.mocap import MocapModel
from twin.settings import Setup


@dataclass
class StepRecord:
    """What one physics step leaves for the recorders (views, valid until the next step)."""

    time_us: int
    hip_pos_m: np.ndarray  # world, the attachment point (JSBSim truth)
    hip_vel_mps: np.ndarray
    cg_pos_m: np.ndarray  # world, the airframe's CG: what mocap tracks
    cg_vel_mps: np.ndarray
    yaw_rad: float  # world, counter-clockwise from x
    load_world_n: np.ndarray  # the legs' force on the airframe


class Twin:
    """The co-simulated robot.  Build it from a :class:`twin.settings.Setup`, then call
    :meth:`step` once per physics step with the flight controller's setpoint."""

    def __init__(self, setup: Setup, *, seed: int = 0, policy: NumpyPolicy | None = None):
        self.setup = setup
        c = setup.twin.coupling
        aero_cfg = setup.aero
        start = aero_cfg.start.model_copy(update={"spin_up_s": 0.0})  # a standing start
        aero_cfg = aero_cfg.model_copy(
            update={
                "seed": seed,
                "payload": aero_cfg.payload.model_copy(update={"point_mass": False}),
                "start": start,
            }
        )
        quad = Quadrotor(aero_cfg, single_step_integrators=True)
        # the hip at ride height with the body level: the CG stands the lever above it
        self.lever_m = float(quad._attach_from_cg_frd_m[2])
        start = start.model_copy(update={"height_m": c.ride_height_m + self.lever_m})
        quad.config = aero_cfg.model_copy(update={"start": start})
        quad.reset()
        self.quad = quad
        self.dt_us = setup.dt_us
        self.dt_s = self.dt_us * 1e-6
        self.h0_m = start.height_m  # world z of the NED origin (the CG at the start)

        cg_flu = frd_to_flu(-quad._attach_from_cg_frd_m)
        rotors = tuple(
            tuple(float(v) for v in frd_to_flu(np.array(r) - quad._attach_from_cg_frd_m))
            for r in quad.rotor_hubs_frd_m()
        )
        airframe = Airframe(
            tuple(float(v) for v in cg_flu),
            rotors,
            quad.params.prop_diameter_m / 2,
            quad.params.mass_kg,
            quad.params.inertia_kgm2,
        )
        self.legs = CoupledLegs(setup.legs, c, airframe)
        self.mass_kg = quad.params.mass_kg + self.legs.mass_kg
        # The controller knows the robot's whole mass (its thrust feed-forward) but the inertia
        # of the bolted parts only (airframe, connector, hip servos).  The legs hang on servos:
        # at the attitude loop's upper frequencies the airframe turns without them, and gains
        # scaled to the composite inertia (3x the airframe's in pitch) saturate the mixer, which
        # then gives up collective and the robot sinks.  On the default flight, seeds 0-3, the
        # composite inertia lost 1 of 4 flights, the bolted parts' none.
        self.legs.place(np.zeros(3), (1.0, 0.0, 0.0, 0.0), np.zeros(len(JOINTS)))
        _, inertia = self.legs.composite_inertia(rigid_only=True)
        loaded = dataclasses.replace(
            quad.params, mass_kg=self.mass_kg, inertia_kgm2=tuple(float(v) for v in inertia)
        )
        self.fc = FlightController(aero_cfg.controller, loaded, quad.dt)
        rng = np.random.default_rng(seed)
        est_cfg = setup.estimation
        self.mocap = MocapModel(est_cfg.mocap, rng)
        self.estimator = VelocityEstimator(est_cfg.estimator)
        self.policy = policy if policy is not None else NumpyPolicy.load(setup.policy_path)
        self.shadow_mode = setup.twin.policy.joint_angles == "shadow"
        # the policy's own legs: the twin's (measured) or a copy of its training model (shadow)
        self.shadow = LegModel(setup.legs) if self.shadow_mode else None
        self.policy_legs = self.shadow if self.shadow is not None else self.legs.legs
        self.obs = Observation(setup.legs, self.policy.observation, self.policy_legs)
        self.policy_ticks = setup.ticks(setup.twin.rates.policy_hz, "rates.policy_hz")
        self.mocap_ticks = setup.ticks(est_cfg.mocap.rate_hz, "mocap.rate_hz")
        self.zero_pose = np.zeros(len(JOINTS))
        self._shadow_step = mujoco.mj_step
        self.reset()

    def reset(self) -> None:
        """Standing start: the legs in the zero posture with the feet on the ground, the hip at
        the ride height, the rotors still."""
        self.tick = 0
        self.time_us = 0
        self.quad.reset()
        r = self.quad.fast_readings()
        self.fc.arm(r)
        pos, _, q = self._attachment(r)
        self.legs.place(pos, q, self.zero_pose)
        if self.shadow is not None:
            self.shadow.reset(self.zero_pose)
        self.prev_action = self.obs.targets_to_action(self.zero_pose)
        self.v_forward_est = 0.0
        self.v_forward_std = float("inf")
        self.load_world_n = np.zeros(3)
        self.load_frd = (np.zeros(3), np.zeros(3))
        self._sp = Setpoint(mode=Mode.POSITION)

    # --- frames ------------------------------------------------------------------------------
    def _attachment(self, r: tuple[float, ...]):
        pos_ned, vel_ned, q = self.quad.attachment_from_readings(r)
        pos = ned_to_world(pos_ned)
        pos[2] += self.h0_m
        return pos, ned_to_world(vel_ned), quat_ned_to_world(q)

    def world_to_setpoint_ned(self, hip_world_m: np.ndarray) -> tuple[float, float, float]:
        """The CG position setpoint (NED) that puts the hip at ``hip_world_m`` with the body
        level."""
        n, e, d = world_to_ned(hip_world_m)
        return (float(n), float(e), float(d + self.h0_m - self.lever_m))

    # --- the loop ----------------------------------------------------------------------------
    def step(
        self,
        hip_ref_m: np.ndarray,
        vel_ref_mps: np.ndarray,
        yaw_ref_rad: float,
        *,
        stand: bool = False,
    ) -> StepRecord:
        """One physics step with the hip's reference (world) and heading; ``stand`` holds the
        zero posture instead of running the policy."""
        quad, legs, t = self.quad, self.legs, self.time_us
        r = quad.fast_readings()
        pos, vel, q = self._attachment(r)
        rot = quat_to_rotmat(q)  # body FLU -> world; its transpose takes world to FLU
        f_own, m_own = quad.own_loads_frd()
        # JSBSim moves the airframe by the velocity a step began with, MuJoCo by the one it ends
        # with: MuJoCo's base stands one step's travel ahead, or each step's re-sync would pull
        # it back by a dt^2 against the stiff foot contacts (it made standing feet chatter)
        legs.drive(
            pos + vel * self.dt_s,
            q,
            vel,
            frd_to_flu(r[9:12]),
            rot @ frd_to_flu(f_own),
            rot @ frd_to_flu(m_own),
        )
        yaw = yaw_ned_to_world(r[8])

        # the mocap rigid body's pivot is the airframe's CG (its markers are on the airframe);
        # the CG is also the point whose forward velocity the policy reads as the body's
        cg = ned_to_world(r[0:3])
        cg[2] += self.h0_m
        cg_vel = ned_to_world(r[3:6])
        if self.tick % self.mocap_ticks == 0:
            self.mocap.capture(t, cg, yaw)
        est = self.estimator
        for frame in self.mocap.poll(t):
            est.update(frame)

        shadow = self.shadow
        if self.tick % self.policy_ticks == 0:
            e = est.estimate(t)
            self.v_forward_est = e.forward_velocity(est.yaw_rad) if e.initialised else 0.0
            self.v_forward_std = e.forward_velocity_std(est.yaw_rad) if e.initialised else 0.0
            if stand:
                targets = self.zero_pose
                self.prev_action = self.obs.targets_to_action(targets)
            else:
                # the policy's range of body speeds is its training range (clipped in build)
                obs = self.obs.build(self.v_forward_est, self.prev_action)
                self.prev_action = self.policy.act(obs)
                targets = self.obs.action_to_targets(self.prev_action)
            if shadow is None or stand:
                legs.data.ctrl[:] = targets
            if shadow is not None:
                # standing, the shadow stands still too: its feet stay planted for the first
                # step, and the estimate's noise does not drag them
                shadow.data.ctrl[:] = targets
                shadow.set_body_velocity(0.0 if stand else max(self.v_forward_est, 0.0))

        if shadow is not None and not stand:
            # the servos follow the shadow's joint angles, streamed every physics step
            self._shadow_step(shadow.model, shadow.data)
            legs.data.ctrl[:] = shadow.data.qpos[shadow.idx.joint_qpos]

        legs.step()
        f_world, m_world = legs.load_on_airframe()
        f_frd = flu_to_frd(rot.T @ f_world)
        m_frd = flu_to_frd(rot.T @ m_world)
        self.load_world_n = f_world
        self.load_frd = (f_frd, m_frd)

        sp = self._sp
        sp.position_ned_m = self.world_to_setpoint_ned(hip_ref_m)
        v = world_to_ned(vel_ref_mps)
        sp.velocity_ned_mps = (float(v[0]), float(v[1]), float(v[2]))
        sp.yaw_rad = yaw_world_to_ned(yaw_ref_rad)
        quad.set_esc(self.fc.update(r, sp))
        quad.step_with_load(f_frd, m_frd)
        self.tick += 1
        self.time_us += self.dt_us
        return StepRecord(t, pos, vel, cg, cg_vel, yaw, f_world)

    # --- readings ----------------------------------------------------------------------------
    def weight_n(self) -> float:
        """The whole robot's weight (airframe in JSBSim + legs in MuJoCo)."""
        return self.mass_kg * G0_MPS2

    def ground_force_n(self) -> float:
        """Vertical force of the ground on the feet now (N), from MuJoCo's contacts."""
        m, d = self.legs.model, self.legs.data
        total = 0.0
        f6 = np.zeros(6)
        for i in range(d.ncon):
            mujoco.mj_contactForce(m, d, i, f6)
            frame = d.contact[i].frame.reshape(3, 3)
            total += float((frame.T @ f6[:3])[2])
        return abs(total)
