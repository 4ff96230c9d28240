"""``PseudoLocomotionCoupled-v0``: the paper's leg-training task on the coupled plant.

The physics is the twin's (:mod:`twin.cosim`: MuJoCo and JSBSim in lockstep, the autopilot of
:mod:`aero.controller` flying it), the motion capture and estimator are the robot's
(:mod:`twin.onboard`); this module holds only the task: Algorithm 2 driving the autopilot's
velocity setpoint, the observation, Algorithm 1's reward and the optional training terms.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from aero.controller import FlightController, Mode, Setpoint
from aero.frames import world_to_ned
from aero.quadrotor import Quadrotor
from legs.env import Observation, observation_name, observation_parts
from legs.model import JOINTS
from legs.motion import BodyMotion, PaperMotion
from legs.reward import reward_terms_mean
from twin.cosim.plant import Plant
from twin.envs.config import CoupledFile, RandomisationConfig, load_coupled
from twin.envs.randomise import Randomiser
from twin.onboard.estimator import VelocityEstimator
from twin.onboard.imu import IMU_STREAM, ImuBlock, ImuModel
from twin.onboard.loop import body_state
from twin.onboard.mocap import MocapModel
from twin.settings import Setup, load_setup

EXTRA_TERMS = (
    "hip_torque",
    "ground_force",
    "action_rate",
    "pitch_rate",
    "pitch",
    "flight",
    "feet_off",
    "clock",
)


class PseudoLocomotionCoupledEnv(gym.Env):
    """Make the legs walk under a quadrotor that really carries them (issue 9).

    **Description.** The twin's robot (``configs/twin.yaml``): a JSBSim Phantom-3-class
    quadrotor with two servo legs in MuJoCo, one integrator for all bodies.  The autopilot
    flies it along x in its walking mode (``autopilot.weight_support``: the vehicle carries a
    share of the weight, a soft height spring-damper, the legs the rest).  Each policy step the
    paper's Algorithm 2 gives a forward velocity; the autopilot's setpoint follows it at
    ``setpoint_accel_mps2`` (the velocity and the position it integrates to).  With
    ``stand_prob`` an Algorithm-2 jump is a standing phase instead: the setpoint goes to 0 m/s
    for the next k steps and Algorithm 1 asks for both feet down.

    **Action space.** ``Box(-1, 1, (4,))``, as ``PseudoLocomotion-v0``: servo targets mapped
    onto the joint range; hip_L, knee_L, hip_R, knee_R.

    **Observation space.** As ``PseudoLocomotion-v0`` (``paper`` or ``extended``), index 0 the
    forward velocity the robot knows: the Kalman estimate from the mocap model
    (``velocity_source: estimator``) or the truth (``truth``).  The joint angles are the joint
    sensors' (the twin's ``measured`` loop).  With ``body_state`` six values follow:

    ===== ================================================ =====
    index meaning                                          unit
    ===== ================================================ =====
    +0    hip height minus the ride height                 m
    +1    vertical speed of the airframe's CG (up)         m/s
    +2    airframe pitch (nose up)                         rad
    +3    airframe pitch rate (FRD q)                      rad/s
    +4    heading error (NED yaw less the one held)        rad
    +5    yaw rate (FRD r)                                 rad/s
    ===== ================================================ =====

    (what the real robot gets from mocap and the autopilot's telemetry), clipped to bounds.
    With ``clock`` the gait clock's sine and cosine follow (``legs.env.CLOCK``; the legs'
    ``env.gait_clock``, its phase 0 at the first policy step): what the robot's computer
    counts for itself.

    **Rewards.** Algorithm 1 (``alive``, ``foot_speed``, ``no_support``), averaged over the
    policy step's physics steps (``reward_sampling: interval``) or at its last one
    (``instant``), with ``v_body`` the autopilot's velocity setpoint (the task's phase; the
    body's own velocity never is below epsilon).  Optional terms (``reward_terms``, weight 0 =
    off): ``hip_torque``, ``ground_force``, ``action_rate``, ``pitch_rate``, ``pitch``,
    ``flight``, ``feet_off``, ``clock`` (the share of the step and the feet whose contact is
    not the gait clock's pattern, while the body moves).  The reward is the sum of the terms in
    ``info``; ``info["score"]`` is Algorithm 1's part, and
    ``info["episode_score"]`` its running sum, the figure reported.

    **Starting state.** The robot standing at the ride height in the zero posture (plus
    ``reset_noise_rad``), the autopilot armed in walking mode and given ``settle_s`` to carry
    its share before the first step; randomised figures drawn afresh (when enabled).

    **Episode end.** Terminates when the robot falls (tilt beyond ``fall_tilt_deg``, hip beyond
    ``fall_height_error_m`` from the ride height, or the heading beyond ``fall_heading_deg``
    from the one the vehicle holds: walking sideways is not walking), the episode's remaining
    steps scored as ``no_support`` in that last step (-beta each, so that a fall never pays:
    without it, ending a run of -1 steps early would be the best a poor policy could do);
    truncated by ``TimeLimit`` after ``env.episode_steps`` (500).

    **Info.** The eight terms, ``score``, ``episode_score``, ``v_setpoint_mps``,
    ``v_observed_mps``, ``v_true_mps``, ``contact``, ``foot_speed_mps``, ``pitch_deg``,
    ``hip_height_error_m``, ``thrust_n``, ``thrust_margin`` (1 - the step's peak collective
    thrust / the rotors' ceiling at the step's end), ``ground_force_n``, ``fell``, and each
    optional term's cost before its weight (``hip_torque_cost``, ... , whatever the weight).

    **Arguments** (keyword-only): ``config`` (a :class:`CoupledFile` or a path, default
    ``configs/train_coupled.yaml``), ``setup`` (the twin's, default the one it names),
    ``observation`` and ``reward_sampling`` (default the legs' ``train`` section),
    ``velocity_source``, ``body_state``, ``clock``, ``randomise`` (override the config; evaluation
    passes ``randomise=False``), ``plant_seed`` (JSBSim's turbulence seed), ``body_motion``
    (another source of the velocity command than Algorithm 2, e.g. the evaluation's
    ``legs.motion.ConstantMotion``; no standing phases then), ``record_substeps`` (``info
    ["substeps"]``: per physics step feet, hip, pitch, true and set velocity, contacts,
    ground force; row i the state at the start of physics step i).

    **Version history.** v0: first version.
    """

    metadata = {"render_modes": [], "render_fps": 20}

    def __init__(
        self,
        *,
        config: CoupledFile | Path | str | None = None,
        setup: Setup | None = None,
        observation: str | None = None,
        reward_sampling: str | None = None,
        velocity_source: str | None = None,
        body_state: bool | None = None,
        clock: bool | None = None,
        randomise: bool | None = None,
        plant_seed: int = 0,
        body_motion: BodyMotion | None = None,
        record_substeps: bool = False,
    ):
        if isinstance(config, CoupledFile):
            cfg, twin_path = config, None
        else:
            cfg, twin_path = load_coupled(None if config is None else Path(config))
        self.cfg = cfg
        if setup is None:
            setup = load_setup(twin_path)
        self.setup = setup
        legs_cfg = setup.legs
        task = cfg.env
        self.velocity_source = velocity_source or task.velocity_source
        if self.velocity_source not in ("estimator", "truth"):
            raise ValueError("velocity_source must be 'estimator' or 'truth'")
        # the base kind, or a policy's name for its observation (its export: +body, +clock)
        base, has_body, has_clock = observation_parts(observation or legs_cfg.train.observation)
        self.observation_kind = base
        if has_body and body_state is None:
            body_state = True
        if has_clock and clock is None:
            clock = True
        self.body_state = task.body_state if body_state is None else body_state
        self.clock = task.clock if clock is None else clock
        self.reward_sampling = reward_sampling or legs_cfg.train.reward_sampling
        if self.reward_sampling not in ("instant", "interval"):
            raise ValueError("reward_sampling must be 'instant' or 'interval'")
        ws = setup.twin.autopilot.weight_support
        if ws is None:
            raise ValueError(f"{setup.source}: autopilot.weight_support: needed by the coupled env")
        self.weight_support = ws

        # the robot, built as the twin builds it (twin/flights/robot.py)
        self.plant = plant = Plant(setup.aero, legs_cfg, setup.twin.coupling, seed=plant_seed)
        ap = setup.twin.autopilot
        inertia = {
            "bolted": plant.bolted_inertia_kgm2(),
            "composite": plant.composite_inertia_kgm2(),
        }
        self._walk_inertia = inertia[ap.walk_inertia]
        self._stand_inertia = inertia[ap.stand_inertia]
        self._stand_ground_contact = ap.stand_ground_contact
        import dataclasses

        vehicle = dataclasses.replace(
            plant.quad.params, mass_kg=plant.mass_kg, inertia_kgm2=self._walk_inertia
        )
        self.fc = FlightController(setup.aero.controller, vehicle, plant.dt_s)
        mx, my, mz = plant.hanging_moment_frd_nm()
        self.fc.torque_feedforward_frd_nm = (-mx, -my, -mz)
        self.fc.set_weight_support(ws.vehicle_share, ws.pos_p_z, ws.vel_p_z)
        self.sp = Setpoint(mode=Mode.POSITION, weight_support=True, yaw_rad=0.0)

        self.frame_skip = setup.ticks(setup.twin.rates.policy_hz, "rates.policy_hz")
        # the onboard loop's servo targets between policy steps (configs/twin.yaml,
        # policy.targets): held, or ramped from the last step's, reached at the step's end
        self._ramp = (
            None
            if setup.twin.policy.targets == "hold"
            else np.arange(1, self.frame_skip + 1)[:, None] / self.frame_skip
        )
        self.dt = self.frame_skip * plant.dt_s
        if abs(self.dt - legs_cfg.sim.policy_dt_s) > 1e-9:
            raise ValueError(
                f"{setup.source}: rates.policy_hz gives {self.dt} s, legs sim.policy_dt_s is "
                f"{legs_cfg.sim.policy_dt_s} s"
            )
        self.mocap_ticks = setup.ticks(setup.estimation.mocap.rate_hz, "mocap.rate_hz")
        # the accelerometer's readings since the estimator last needed them, as the twin's
        # onboard loop collects them (twin/flights/robot.py)
        self._imu_block = ImuBlock(
            self.frame_skip, len(plant.imu_row), plant.imu_row_force_at, plant.dt_us
        )
        # the hip's setpoint and the height the body state is measured from: the walking
        # mode's rig height (the plant starts standing at the ride height)
        self.ride_height_m = setup.twin.coupling.ride_height_m + ws.height_offset_m
        # the setpoint walks along world x at the ride height: in NED, an origin (the CG the
        # lever above the hip) and a direction, converted once
        n0, e0, d0 = world_to_ned(np.array([0.0, 0.0, self.ride_height_m]))
        self._sp_origin_ned = (float(n0), float(e0), float(d0 - plant.lever_m))
        self._forward_ned = tuple(float(c) for c in world_to_ned(np.array([1.0, 0.0, 0.0])))
        self._thrust_peak = 0.0
        # Algorithm 2 with the standing phases, or another source (the evaluation's constant
        # speed), which then has none
        self._paper_motion = body_motion is None
        self.motion = PaperMotion(legs_cfg.env.body_motion) if body_motion is None else body_motion
        self.record_substeps = record_substeps
        self._k = legs_cfg.env.body_motion.k
        self._dv_max = task.setpoint_accel_mps2 * plant.dt_s
        self._settle_ticks = round(task.settle_s / plant.dt_s)
        self._fall_cos = math.cos(math.radians(task.fall_tilt_deg))
        self._fall_dz = task.fall_height_error_m
        self._fall_heading = math.radians(task.fall_heading_deg)
        self._rcfg = legs_cfg.env.reward
        self._episode_steps = legs_cfg.env.episode_steps
        self._terms_w = cfg.reward_terms
        self._stall = legs_cfg.servo.stall_torque_nm
        self._legs_share_n = (1.0 - ws.vehicle_share) * plant.weight_n()
        self._share_by_speed = ws.by_speed is not None
        self._weight_n = plant.weight_n()

        kind = observation_name(self.observation_kind, self.body_state, self.clock)
        self.obs = Observation(legs_cfg, kind, plant.legs)
        # the gait clock's phase at each physics step of a policy step, from the step's start,
        # for the clock term (its weight needs the legs' env.gait_clock)
        gc = legs_cfg.env.gait_clock
        if cfg.reward_terms.clock > 0.0 and gc is None:
            raise ValueError(f"{setup.source}: reward_terms.clock needs the legs' env.gait_clock")
        self._clock = gc
        hz = gc.frequency_hz if gc is not None else 0.0
        self._clock_sub = np.arange(self.frame_skip) * plant.dt_s * hz
        self._clock_step = self.dt * hz
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(len(JOINTS),), dtype=np.float32)
        self.observation_space = gym.spaces.Box(self.obs.low, self.obs.high, dtype=np.float32)

        rnd: RandomisationConfig = cfg.randomisation
        enabled = rnd.enabled if randomise is None else randomise
        self.randomiser = Randomiser(rnd, plant, setup.estimation.mocap, enabled=enabled)
        idx = plant.idx
        self._s_touch, self._s_footvel = idx.touch, idx.foot_vel
        servo0 = idx.servos.start
        self._hips = np.array([servo0 + JOINTS.index("hip_L"), servo0 + JOINTS.index("hip_R")])
        n = self.frame_skip
        self._touch_buf = np.zeros((n, 2))
        self._footvel_buf = np.zeros((n, 6))
        self._hip_torque_buf = np.zeros((n, 2))
        self._sub = {
            "foot_pos_m": np.zeros((n, 2, 3)),
            "hip_pos_m": np.zeros((n, 3)),
            "pitch_rad": np.zeros(n),
            "v_true_mps": np.zeros(n),
            "v_setpoint_mps": np.zeros(n),
        }
        self._s_footpos, self._s_hippos = idx.foot_pos, idx.hip_pos
        self._prev_action = np.zeros(len(JOINTS))
        self._reset_state()

    # --- accessors: the robot now -------------------------------------------------------------
    def _readings(self) -> np.ndarray:
        return self.plant.readings()

    @property
    def v_setpoint_mps(self) -> float:
        """The forward velocity setpoint now (Algorithm 1's ``v_body``), before the coming
        step ramps it toward the task's command."""
        return self._v_ref

    def hip_height_error_m(self, r: np.ndarray) -> float:
        """The hip's height above the ride height, from the autopilot's readings (NED CG)."""
        return float(body_state(r, self.plant.lever_m, self.ride_height_m, self.sp.yaw_rad)[0])

    def forward_velocity_true(self, r: np.ndarray) -> float:
        """The CG's velocity along the heading, from the NED readings: what the estimate is
        taken along (``twin.flights.fly.forward_speed``; the walking direction, world x, when
        the vehicle holds its heading)."""
        return float(r[3] * math.cos(r[8]) + r[4] * math.sin(r[8]))

    # --- task ---------------------------------------------------------------------------------
    def _reset_state(self) -> None:
        self._v_cmd = 0.0
        self._v_ref = 0.0
        self._x_ref = 0.0
        self._standing = False
        self._at_rest = False  # the autopilot's standing schedule (twin/flights/robot.py)
        self._i = 0
        self._episode_score = 0.0
        self._step = 0  # policy steps since reset: the gait clock's count
        self._costs = dict.fromkeys(EXTRA_TERMS, 0.0)
        self.time_us = 0
        self.tick = 0

    def _next_command(self) -> float:
        """Algorithm 2's velocity for the coming policy step, with the standing phases."""
        rng = self.np_random
        jump = self._i % self._k == 0
        v = self.motion.step(rng) if self._i > 0 else self.motion.reset(rng)
        if jump and self._paper_motion:
            self._standing = bool(rng.random() < self.cfg.env.stand_prob)
        self._i += 1
        return 0.0 if self._standing else v

    def _get_obs(self) -> np.ndarray:
        r = self._readings()
        body = None
        if self.body_state:
            # as the onboard loop; the vehicle holds its heading along world x
            body = body_state(r, self.plant.lever_m, self.ride_height_m, self.sp.yaw_rad)
        return self.obs.build(self._v_observed(r), self._prev_action, body, self._step)

    def _v_observed(self, r: np.ndarray) -> float:
        if self.velocity_source == "truth":
            return self.forward_velocity_true(r)
        self._flush_imu()
        e = self.estimator.estimate(self.time_us)
        return e.forward_velocity(self.estimator.yaw_rad) if e.initialised else 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        # the servos' readout noise from a child of the episode's stream, as in the paper env
        self.obs.rng = rng.spawn(1)[0]
        mocap_cfg, aero_cfg = self.randomiser.draw(rng)
        noise = self.setup.legs.env.reset_noise_rad
        q0 = rng.uniform(-noise, noise, size=len(JOINTS))
        plant, fc = self.plant, self.fc
        # A fresh JSBSim vehicle each episode (6 ms): Quadrotor.reset leaves a trace of the
        # last flight (the force models' x/y loads differ by ~1e-12 N from the second step of
        # a reset vehicle on, depending on what flew before), and Gymnasium's determinism
        # check wants an episode to depend on its seed alone
        # (and the episode's wind and turbulence, when randomised)
        plant.quad = Quadrotor(aero_cfg, host_propagation=True)
        plant.reset(q0)
        fc.set_inertia(self._walk_inertia)
        self.sp.ground_contact = False
        fc.arm(plant.readings())
        self.mocap = MocapModel(mocap_cfg, np.random.default_rng(rng.integers(2**32)))
        est_cfg = self.setup.estimation
        self.estimator = VelocityEstimator(est_cfg.estimator)
        # the IMU-aided estimator reads the accelerometer as the twin's onboard loop does
        # (twin/flights/robot.py): the last step's specific force, with the IMU model's noise
        aided = est_cfg.estimator.aiding == "imu" and est_cfg.imu is not None
        self.imu = (
            ImuModel(est_cfg.imu, np.random.default_rng((int(rng.integers(2**31)), IMU_STREAM)))
            if aided
            else None
        )
        self._last_state = None
        self._imu_block.clear()
        self._reset_state()
        if self._share_by_speed:
            self._carry_share(0.0)
        self._targets = self.obs.action_to_targets(self.obs.targets_to_action(q0))
        self._prev_action = self.obs.targets_to_action(q0)
        for _ in range(self._settle_ticks):
            self._physics_tick(None)
        self._v_cmd = self._next_command()
        return self._get_obs(), self._info_now(self._readings(), {}, 1.0)

    def _flush_imu(self) -> None:
        """The accelerometer's readings since the last flush, with their noise, to the
        estimator (before a frame or an estimate)."""
        block = self._imu_block
        if self.imu is not None and len(block):
            self.imu.read_block(block)
            self.estimator.add_imu_block(block)
            block.clear()

    def _physics_tick(self, row: int | None) -> None:
        """One physics step at the setpoint; ``row``: where its sensors go in the buffers."""
        plant, sp = self.plant, self.sp
        dv = self._v_cmd - self._v_ref
        dv = max(-self._dv_max, min(self._dv_max, dv))
        if dv != 0.0:
            self._v_ref += dv
            if self._share_by_speed:
                self._carry_share(self._v_ref)
        at_rest = self._v_ref == 0.0 and self._v_cmd == 0.0
        if at_rest is not self._at_rest:
            # standing, the autopilot flies as the twin's does when its legs stand: the whole
            # robot's inertia and PX4's ground contact (configs/twin.yaml, autopilot), the
            # height still the walking mode's
            self._at_rest = at_rest
            ground = at_rest and self._stand_ground_contact
            self.fc.set_inertia(self._stand_inertia if at_rest else self._walk_inertia)
            sp.ground_contact = ground
            if ground:
                self.fc.reset_ground_integrators()
        x = self._x_ref = self._x_ref + self._v_ref * plant.dt_s
        v = self._v_ref
        (n0, e0, d0), (fn, fe, fd) = self._sp_origin_ned, self._forward_ned
        sp.position_ned_m = (n0 + x * fn, e0 + x * fe, d0 + x * fd)
        sp.velocity_ned_mps = (v * fn, v * fe, v * fd)
        r = plant.readings()
        duties = self.fc.update(r, sp)
        thrust = self.fc.last_thrust_n
        if thrust > self._thrust_peak:
            self._thrust_peak = thrust
        t = self.time_us
        if self.tick % self.mocap_ticks == 0:
            pos, yaw = plant.cg_pose_now()
            self.mocap.capture(t, pos, yaw)
        prev = self._last_state  # valid until this step: the reading that held until now
        if self.imu is not None and prev is not None:
            self._imu_block.add(prev.time_us, plant.imu_row)  # sensordata still holds prev's
        frames = self.mocap.poll(t)
        if frames or self._imu_block.full:
            self._flush_imu()
        for frame in frames:
            self.estimator.update(frame)
        state = plant.step(duties, self._targets)
        self._last_state = state
        if row is not None:
            s = state.raw_sensors
            self._touch_buf[row] = s[self._s_touch]
            self._footvel_buf[row] = s[self._s_footvel]
            self._hip_torque_buf[row] = plant.data.actuator_force[self._hips]
            if self.record_substeps:
                sub = self._sub
                sub["foot_pos_m"][row] = s[self._s_footpos].reshape(2, 3)
                sub["hip_pos_m"][row] = s[self._s_hippos]
                sub["pitch_rad"][row] = r[7]
                sub["v_true_mps"][row] = self.forward_velocity_true(r)
                sub["v_setpoint_mps"][row] = self._v_ref
        self.tick += 1
        self.time_us += plant.dt_us

    def step(self, action: np.ndarray):
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        goal = self.obs.action_to_targets(action)
        self._thrust_peak = 0.0
        if self._ramp is None:
            self._targets = goal
            for i in range(self.frame_skip):
                self._physics_tick(i)
        else:
            ramp = self._targets + self._ramp * (goal - self._targets)
            for i in range(self.frame_skip):
                self._targets = ramp[i]
                self._physics_tick(i)
        r = self._readings()
        margin = 1.0 - self._thrust_peak / self.fc.max_collective_thrust_n(r[12], r[13])
        # the task's phase: Algorithm 1's v_body is the setpoint the step ends at
        terms = self._get_rew(self._v_ref, action)
        reward = float(sum(terms.values()))
        score = terms["alive"] + terms["foot_speed"] + terms["no_support"]
        self._prev_action = action
        self._step += 1
        r = self._readings()
        fell = self._fallen(r)
        if fell:
            # the steps the fall leaves are scored as Algorithm 1 scores a robot without
            # support: falling must never pay more than staying up with both feet off
            lost = -self._rcfg.beta * max(self._episode_steps - self._i, 0)
            terms["no_support"] += lost
            reward += lost
            score += lost
        self._episode_score += score
        self._v_cmd = self._next_command()
        info = self._info_now(r, terms, margin) | {"score": score, "fell": fell}
        if self.record_substeps:
            info["substeps"] = {k: v.copy() for k, v in self._sub.items()} | {
                "foot_vel_mps": self._footvel_buf.reshape(-1, 2, 3).copy(),
                "contact": self._touch_buf > 0.0,
                "ground_force_n": self._touch_buf.sum(axis=1),
                "hip_torque_nm": self._hip_torque_buf.copy(),
            }
        return self._get_obs(), reward, fell, False, info

    def _carry_share(self, speed_mps: float) -> None:
        """The walking share at this speed setpoint (autopilot.weight_support.by_speed)."""
        ws = self.weight_support
        share = ws.share_at(speed_mps)
        self.fc.set_weight_support(share, ws.pos_p_z, ws.vel_p_z)
        self._legs_share_n = (1.0 - share) * self._weight_n

    def _fallen(self, r: np.ndarray) -> bool:
        tilt_cos = math.cos(r[6]) * math.cos(r[7])
        if tilt_cos < self._fall_cos or abs(self.hip_height_error_m(r)) > self._fall_dz:
            return True
        heading = (r[8] - self.sp.yaw_rad + math.pi) % (2.0 * math.pi) - math.pi
        return bool(abs(heading) > self._fall_heading)

    def _get_rew(self, v_body: float, action: np.ndarray) -> dict[str, float]:
        rc = self._rcfg
        kw = {"alpha": rc.alpha, "beta": rc.beta, "epsilon": rc.epsilon}
        touch = self._touch_buf > 0.0
        speed = np.linalg.norm(self._footvel_buf.reshape(-1, 2, 3), axis=2)
        if self.reward_sampling == "instant":
            touch, speed = touch[-1:], speed[-1:]
        terms = reward_terms_mean(v_body, touch, speed, **kw)
        w = self._terms_w
        hip = float(np.mean(np.abs(self._hip_torque_buf))) / self._stall
        excess = np.maximum(self._touch_buf.sum(axis=1) - self._legs_share_n, 0.0)
        da = action - self._prev_action
        r = self._readings()
        q = float(r[10])
        # each optional term's cost before its weight, kept for info (a weight of 0 still shows
        # what the gait would pay)
        self._costs = {
            "hip_torque": hip * hip,
            "ground_force": float(np.mean(excess)) / self._weight_n,
            "action_rate": float(da @ da),
            "pitch_rate": q * q,
            # the airframe's pitch at the step's end: a gait whose stance legs tow the body
            # (the servos pulling the hip back over a planted foot) tilts it to fly on
            "pitch": float(r[7]) ** 2,
            # a flight phase, both feet off: Algorithm 1 pays it as a step without support
            # (-beta) when the body moves; the term weighs it beyond that, stopped or moving
            "flight": float(np.mean(~touch.any(axis=1))),
            # each foot off the ground, the share of the feet (0: both down, 1: both up): a
            # walk's stances overlap (each foot down over half the stride or more), which
            # Algorithm 1, asking for one foot, does not ask for
            "feet_off": float(np.mean(~touch)),
            "clock": self._clock_cost(v_body, touch),
        }
        for k, c in self._costs.items():
            terms[k] = -getattr(w, k) * c
        return terms

    def _clock_cost(self, v_body: float, touch: np.ndarray) -> float:
        """The share of the step's physics steps and feet whose contact is not the gait
        clock's (the left foot down the first ``duty`` of each cycle, the right half a cycle
        later; legs.env.Observation counts the same steps), while the body moves: standing,
        Algorithm 1 asks for both feet down whatever the clock."""
        gc = self._clock
        if gc is None or v_body < self._rcfg.epsilon:
            return 0.0
        phase = self._step * self._clock_step + self._clock_sub
        if len(touch) == 1:  # instant sampling: the step's last physics step
            phase = phase[-1:]
        wanted = np.stack([phase % 1.0 < gc.duty, (phase - 0.5) % 1.0 < gc.duty], axis=1)
        return float(np.mean(touch != wanted))

    def _info_now(self, r: np.ndarray, terms: dict[str, float], margin: float) -> dict[str, Any]:
        s = self.plant.data.sensordata
        vel = s[self._s_footvel].reshape(2, 3)
        touch = s[self._s_touch]
        info = {
            "episode_score": self._episode_score,
            "v_setpoint_mps": self._v_ref,
            "v_observed_mps": self._v_observed(r),
            "v_true_mps": self.forward_velocity_true(r),
            "contact": touch > 0.0,
            "foot_speed_mps": np.linalg.norm(vel, axis=1),
            "ground_force_n": float(touch.sum()),
            "pitch_deg": math.degrees(r[7]),
            "hip_height_error_m": self.hip_height_error_m(r),
            "thrust_n": self.fc.last_thrust_n,
            "thrust_margin": margin,
        }
        info |= {f"{k}_cost": c for k, c in self._costs.items()}
        return info | terms
