"""``PseudoLocomotionCoupled-v0``: the paper's leg-training task on the coupled plant.

The physics is the twin's (:mod:`twin.cosim`: MuJoCo and JSBSim in lockstep, the autopilot of
:mod:`aero.controller` flying it), the motion capture and estimator are the robot's
(:mod:`twin.onboard`); this module holds only the task: Algorithm 2 driving the autopilot's
velocity setpoint, the observation, Algorithm 1's reward and the optional training terms.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from aero.frames import world_to_ned, yaw_world_to_ned
from aero.readings import N_READINGS, PITCH, VEL_NED, YAW, Readings, forward_speed
from legs.env import observation_name, observation_parts
from legs.model import JOINTS
from legs.motion import BodyMotion, PaperMotion
from legs.reward import reward_terms_mean
from twin.envs.config import CoupledFile, RandomisationConfig, load_coupled
from twin.envs.randomise import Randomiser
from twin.jit import compiled
from twin.onboard.loop import body_state
from twin.robot import Robot
from twin.settings import Setup, load_setup

EXTRA_TERMS = (
    "hip_torque",
    "ground_force",
    "action_rate",
    "pitch_rate",
    "pitch",
    "heading",
    "flight",
    "feet_off",
    "clock",
    "swing_height",
    "periodic",
)


def step_costs(touch_n, foot_vel, hip_torque, legs_share_n, phase, duty, clock_on, first, speed):
    """A policy step's optional costs from its ticks' rows (``touch_n``: each foot's normal
    force, ``foot_vel``: the feet's velocities, three a foot, ``hip_torque``: the hips'):
    the hips' mean absolute torque, the ground force's mean excess over ``legs_share_n``, and
    from row ``first`` on (the last: instant sampling) the share of rows with both feet off,
    of feet off, and of feet whose contact is not the gait clock's at ``phase`` (cycles, a
    row each; the left foot down the first ``duty``, the right half a cycle later) when
    ``clock_on``; each foot's speed into ``speed`` (for Algorithm 1)."""
    n = touch_n.shape[0]
    hip = 0.0
    excess = 0.0
    for i in range(n):
        hip += abs(hip_torque[i, 0]) + abs(hip_torque[i, 1])
        e = touch_n[i, 0] + touch_n[i, 1] - legs_share_n
        if e > 0.0:
            excess += e
        for f in range(2):
            vx, vy, vz = foot_vel[i, 3 * f], foot_vel[i, 3 * f + 1], foot_vel[i, 3 * f + 2]
            speed[i, f] = math.sqrt(vx * vx + vy * vy + vz * vz)
    flight = 0
    off = 0
    miss = 0
    for i in range(first, n):
        left, right = touch_n[i, 0] > 0.0, touch_n[i, 1] > 0.0
        if not left and not right:
            flight += 1
        off += (not left) + (not right)
        if clock_on:
            p = phase[i]
            miss += (left != (p % 1.0 < duty)) + (right != ((p - 0.5) % 1.0 < duty))
    m = n - first
    return hip / (2 * n), excess / n, flight / m, off / (2 * m), miss / (2 * m)


def swing_cost(foot_z, phase, duty, ground_z, height_m, first):
    """The swing feet's shortfall below the gait clock's swing from row ``first`` on: each
    foot, in the rows where the clock at ``phase`` (cycles; the left foot down the first
    ``duty``, the right half a cycle later) has it in the air, is asked to be ``height_m``
    times the sine of its swing's progress (0 at lift-off and touchdown, 1 half-way) above
    ``ground_z`` (its height standing); the mean shortfall over those rows and feet, in
    ``height_m`` (0 in none)."""
    total = 0.0
    count = 0
    for i in range(first, foot_z.shape[0]):
        for f in range(2):
            p = (phase[i] - 0.5 * f) % 1.0
            if p < duty:
                continue
            want = height_m * math.sin(math.pi * (p - duty) / (1.0 - duty))
            short = want - (foot_z[i, f] - ground_z)
            if short > 0.0:
                total += short
            count += 1
    return total / (count * height_m) if count else 0.0


def periodic_cost(touch_n, speed, phase, duty, force_n, speed_mps, first):
    """The gait clock's phases scored smoothly (Siekmann et al., "Sim-to-real learning of all
    common bipedal gaits via periodic reward composition", ICRA 2021), from row ``first`` on:
    each foot in its swing (the clock at ``phase`` has it in the air: the left foot down the
    first ``duty`` of each cycle, the right half a cycle later) pays its ground force over
    ``force_n``, in its stance its speed (``speed``, a row each) over ``speed_mps``, each at
    most 1; the mean over the rows and feet."""
    total = 0.0
    for i in range(first, touch_n.shape[0]):
        for f in range(2):
            if (phase[i] - 0.5 * f) % 1.0 < duty:
                total += min(speed[i, f] / speed_mps, 1.0)
            else:
                total += min(touch_n[i, f] / force_n, 1.0)
    return total / (2 * (touch_n.shape[0] - first))


class PseudoLocomotionCoupledEnv(gym.Env):
    """Make the legs walk under a quadrotor that really carries them (issue 9).

    **Description.** The twin's robot (``configs/twin.yaml``, :class:`twin.robot.Robot`, the
    one every flight flies): a JSBSim Phantom-3-class quadrotor with two servo legs in MuJoCo,
    one integrator for all bodies, its autopilot and its onboard loop (mocap, IMU, estimator)
    with the policy's actions given from outside.  The autopilot
    flies it along x in its walking mode (``autopilot.weight_support``: the vehicle carries a
    share of the weight, a soft height spring-damper, the legs the rest).  Each policy step the
    paper's Algorithm 2 gives a forward velocity; the autopilot's setpoint follows it at
    ``setpoint_accel_mps2`` (the velocity and the position it integrates to).  With
    ``stand_prob`` an Algorithm-2 jump is a standing phase instead: the setpoint goes to 0 m/s
    for the next k steps and Algorithm 1 asks for both feet down.  With ``turns`` a jump may
    also start a turn: the setpoint's heading turns at a yaw rate drawn for the next k steps
    (up to the turns' speed), the autopilot's yaw setpoint with it.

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
    policy step's ticks (the robot's, ``rates.autopilot_hz``; ``reward_sampling: interval``) or
    at its last one (``instant``), with ``v_body`` the autopilot's velocity setpoint (the task's
    phase; the body's own velocity never is below epsilon).  Optional terms (``reward_terms``,
    weight 0 = off): ``hip_torque``, ``ground_force``, ``action_rate``, ``pitch_rate``,
    ``pitch``, ``heading``, ``flight``, ``feet_off``, ``clock`` (the share of the step and the
    feet whose contact is not the gait clock's pattern, while the body moves), ``swing_height``
    (the swing feet's shortfall below the clock's half-sine swing of ``swing_height_m``, in that
    height), ``periodic`` (the clock's phases scored smoothly: a swing foot's force, a stance
    foot's speed).
    The legs' clock may run at a fixed frequency or at the cadence of dynamic similarity at the
    walking command (``env.gait_clock.cadence: similarity``).  The reward is the sum of
    the terms in ``info``; ``info["score"]`` is Algorithm 1's part, and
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
    ["substeps"]``: per tick feet, hip, pitch, true and set velocity, contacts,
    ground force; row i the state at the start of tick i).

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
        # the task flies the robot in its walking mode, with the policy reading the robot's
        # joints (the measured loop) and standing the legs in its standing phases (Algorithm
        # 1 asks both feet down): a twin that flies a policy trained here sets the same
        # (configs/twin.yaml)
        tw = setup.twin
        loop = {"stand": "policy", "joint_angles": "measured"}
        tw = tw.model_copy(
            update={
                "autopilot": tw.autopilot.model_copy(update={"walk_mode": "weight_support"}),
                "policy": tw.policy.model_copy(update=loop),
            }
        )
        setup = dataclasses.replace(setup, twin=tw)
        self.setup = setup

        kind = observation_name(self.observation_kind, self.body_state, self.clock)
        self.robot = robot = Robot(setup, seed=plant_seed, observation=kind)
        self.plant = plant = robot.plant
        self.obs = robot.onboard.obs
        self.sp = robot.sp
        self.sp.yaw_rad = 0.0  # the walking direction, world x: north
        self.frame_skip = robot.policy_ticks
        self.dt = self.frame_skip * plant.dt_s
        if abs(self.dt - legs_cfg.sim.policy_dt_s) > 1e-9:
            raise ValueError(
                f"{setup.source}: rates.policy_hz gives {self.dt} s, legs sim.policy_dt_s is "
                f"{legs_cfg.sim.policy_dt_s} s"
            )
        # the hip's setpoint and the height the body state is measured from: the walking
        # mode's rig height (the plant starts standing at the ride height)
        self.ride_height_m = setup.twin.coupling.ride_height_m + ws.height_offset_m
        # the setpoint walks along world x at the ride height: in NED, an origin (the CG the
        # lever above the hip) and a direction, converted once
        n0, e0, d0 = world_to_ned(np.array([0.0, 0.0, self.ride_height_m]))
        self._sp_origin_ned = (float(n0), float(e0), float(d0 - plant.lever_m))
        self._forward_ned = tuple(float(c) for c in world_to_ned(np.array([1.0, 0.0, 0.0])))
        self._left_ned = tuple(float(c) for c in world_to_ned(np.array([0.0, 1.0, 0.0])))
        self._turns = task.turns
        if self._turns is not None:
            self._dr_max = math.radians(self._turns.yaw_accel_dps2) * plant.dt_s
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
        self._weight_n = plant.weight_n()
        self._readings = Readings(plant.readings())  # a view: follows the plant

        # the gait clock's phase at each tick of a policy step, from the step's start, for
        # the clock term (its weight needs the legs' env.gait_clock)
        gc = legs_cfg.env.gait_clock
        if cfg.reward_terms.clock > 0.0 and gc is None:
            raise ValueError(f"{setup.source}: reward_terms.clock needs the legs' env.gait_clock")
        self._clock = gc
        # a similarity clock runs on with the speed the policy observes: the observation's
        self._clock_similarity = gc is not None and gc.cadence == "similarity"
        if self._clock_similarity and cfg.reward_terms.clock > 0.0 and not self.clock:
            raise ValueError(
                f"{setup.source}: reward_terms.clock on the legs' similarity gait clock needs"
                " the clock in the observation (env.clock)"
            )
        hz = (gc.frequency_hz or 0.0) if gc is not None else 0.0
        self._tick_s = np.arange(self.frame_skip) * plant.dt_s
        self._clock_sub = self._tick_s * hz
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
        # each tick's sensors of the policy step (its state: the tick's start) and the hips'
        # torques, for the reward
        self._sensors = np.zeros((n, plant.data.sensordata.size))
        self._hip_torque_buf = np.zeros((n, 2))
        # the autopilot's collective thrust after each tick's first half (the last: the next
        # policy tick's), the first tick's (begun at the step before), and with
        # record_substeps its readings
        self._thrust = np.zeros(n)
        self._thrust_first = 0.0
        self._readings_rows = np.zeros((n, N_READINGS))
        self._readings_first = np.zeros(N_READINGS)
        self._v_first = 0.0
        self._speed = np.zeros((n, 2))  # each foot's speed, a row a tick
        self._cost_kernel = compiled(step_costs)  # every policy step
        self._periodic_kernel = compiled(periodic_cost)
        if cfg.reward_terms.periodic > 0.0 and gc is None:
            raise ValueError(
                f"{setup.source}: reward_terms.periodic needs the legs' env.gait_clock"
            )
        self._swing_kernel = compiled(swing_cost)
        # the swing foot's height asked for (reward_terms.swing_height), over its height
        # standing: the foot sensors' site is the foot sphere's centre
        self._swing_m = task.swing_height_m
        if cfg.reward_terms.swing_height > 0.0 and (gc is None or self._swing_m is None):
            raise ValueError(
                "reward_terms.swing_height needs env.swing_height_m and the legs' env.gait_clock"
            )
        self._foot_ground_z = legs_cfg.model.foot_radius_m
        self._s_foot_z = np.array([idx.foot_pos.start + 2, idx.foot_pos.start + 5])
        self._sub = {
            "pitch_rad": np.zeros(n),
            "yaw_rad": np.zeros(n),
            "v_true_mps": np.zeros(n),
            "v_setpoint_mps": np.zeros(n),
        }
        self._s_footpos, self._s_hippos = idx.foot_pos, idx.hip_pos
        self._prev_action = np.zeros(len(JOINTS))
        self._reset_state()

    # --- accessors: the robot now -------------------------------------------------------------
    @property
    def fc(self):
        """The robot's flight controller."""
        return self.robot.fc

    @property
    def mocap(self):
        return self.robot.mocap

    @property
    def estimator(self):
        return self.robot.estimator

    @property
    def v_setpoint_mps(self) -> float:
        """The forward velocity setpoint now (Algorithm 1's ``v_body``), before the coming
        step ramps it toward the task's command."""
        return self._v_ref

    @property
    def legs_share_n(self) -> float:
        """The weight the walking mode leaves to the legs now (N)."""
        return (1.0 - self.robot.autopilot.share) * self._weight_n

    def clock_now(self) -> tuple[float, float]:
        """The gait clock's phase (cycles) at the policy step now and its frequency over the
        step (Hz): what the observation holds and the clock term scores."""
        if self._clock is None:
            raise ValueError(f"{self.setup.source}: the legs' env.gait_clock: none")
        if self._clock_similarity and not self.clock:
            raise ValueError("a similarity gait clock runs on the observation's: env.clock true")
        return self.obs.clock_at(self._step)

    def hip_height_error_m(self, r: Readings) -> float:
        """The hip's height above the ride height, from the autopilot's readings (NED CG)."""
        return float(
            body_state(r.array, self.plant.lever_m, self.ride_height_m, self.sp.yaw_rad)[0]
        )

    # --- task ---------------------------------------------------------------------------------
    def _reset_state(self) -> None:
        self._v_cmd = 0.0
        self._v_ref = 0.0
        self._x_ref = 0.0
        self._y_ref = 0.0  # world: the setpoint's way to the left, turning
        self._heading = 0.0  # world, counter-clockwise from x: the walking direction
        self._r_cmd = 0.0  # the yaw rate commanded (rad/s, counter-clockwise), turning
        self._r_ref = 0.0  # and the setpoint's, ramped toward it
        self._standing = False
        self._i = 0
        self._episode_score = 0.0
        self._step = 0  # policy steps since reset: the gait clock's count
        self._costs = dict.fromkeys(EXTRA_TERMS, 0.0)

    def _next_command(self) -> float:
        """Algorithm 2's velocity for the coming policy step, with the standing phases."""
        rng = self.np_random
        jump = self._i % self._k == 0
        v = self.motion.step(rng) if self._i > 0 else self.motion.reset(rng)
        if jump and self._paper_motion:
            self._standing = bool(rng.random() < self.cfg.env.stand_prob)
            turns = self._turns
            if turns is not None:
                turn, rate = rng.random(2)  # a fixed number of draws, turning or not
                self._r_cmd = (
                    math.radians(turns.max_yaw_rate_dps) * (2.0 * rate - 1.0)
                    if turn < turns.prob and not self._standing
                    else 0.0
                )
        self._i += 1
        if self._turns is not None and (self._standing or v > self._turns.max_speed_mps):
            self._r_cmd = 0.0  # (a turn's yaw rate is not taken up again at a lower speed)
        return 0.0 if self._standing else v

    def _setpoint(self) -> tuple[tuple, tuple, bool, float]:
        """The autopilot's setpoint for the coming tick: the velocity ramped toward the
        command at ``setpoint_accel_mps2`` (and turning, the yaw rate toward its command at
        ``turns.yaw_accel_dps2``), the position it integrates to (NED); whether the robot is
        at rest (the autopilot's standing schedule, as a flight's stands); the heading (NED
        yaw)."""
        dv = self._v_cmd - self._v_ref
        dv = max(-self._dv_max, min(self._dv_max, dv))
        self._v_ref += dv
        v = self._v_ref
        dt = self.plant.dt_s
        (n0, e0, d0), (fn, fe, fd) = self._sp_origin_ned, self._forward_ned
        if self._turns is None:
            x = self._x_ref = self._x_ref + v * dt
            return (
                (n0 + x * fn, e0 + x * fe, d0 + x * fd),
                (v * fn, v * fe, v * fd),
                self._v_ref == 0.0 and self._v_cmd == 0.0,
                0.0,
            )
        dr = self._r_cmd - self._r_ref
        self._r_ref += max(-self._dr_max, min(self._dr_max, dr))
        psi = self._heading = self._heading + self._r_ref * dt
        c, s = math.cos(psi), math.sin(psi)
        x = self._x_ref = self._x_ref + v * c * dt
        y = self._y_ref = self._y_ref + v * s * dt
        ln, le, ld = self._left_ned
        at_rest = v == 0.0 and self._v_cmd == 0.0 and self._r_ref == 0.0 and self._r_cmd == 0.0
        return (
            (n0 + x * fn + y * ln, e0 + x * fe + y * le, d0 + x * fd + y * ld),
            (v * (c * fn + s * ln), v * (c * fe + s * le), v * (c * fd + s * ld)),
            at_rest,
            yaw_world_to_ned(psi),
        )

    def _begin(self) -> np.ndarray | None:
        """The coming tick's setpoint and its first half on the robot."""
        sp = self.sp
        sp.position_ned_m, sp.velocity_ned_mps, at_rest, sp.yaw_rad = self._setpoint()
        obs = self.robot.begin(sp, stand=False, ground=at_rest)
        self._thrust_first = self.robot.fc.last_thrust_n
        return obs

    def _observation(self, obs: np.ndarray | None) -> np.ndarray:
        assert obs is not None  # the policy stands the legs: an observation at every step
        if self.velocity_source == "truth":
            obs = obs.copy()
            obs[0] = min(max(self._readings.forward_speed_mps, self.obs.low[0]), self.obs.high[0])
        return obs.astype(np.float32, copy=False)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        mocap_cfg, aero_cfg = self.randomiser.draw(rng)
        noise = self.setup.legs.env.reset_noise_rad
        q0 = rng.uniform(-noise, noise, size=len(JOINTS))
        # the robot's random streams (mocap, IMU, servo readout) from the episode's
        self.robot.reset(
            int(rng.integers(2**31)), joint_angles_rad=q0, aero=aero_cfg, mocap=mocap_cfg
        )
        self._reset_state()
        self._prev_action = self.obs.targets_to_action(q0)
        targets = self.obs.action_to_targets(self._prev_action)
        sp = self.sp
        sp.position_ned_m, sp.velocity_ned_mps, _, sp.yaw_rad = self._setpoint()  # at rest
        self.robot.settle(sp, self._settle_ticks, targets)
        self._v_cmd = self._next_command()
        obs = self._observation(self._begin())
        self._readings_first = self._readings.array.copy()
        self._v_first = self._v_ref
        return obs, self._info_now({}, 1.0)

    def step(self, action: np.ndarray):
        action, setpoints, v_body, i_now = self._step_begin(action)
        obs = self.robot.policy_step(action, setpoints, *self._step_buffers())
        return self._step_end(action, obs, v_body, i_now)

    # the step's parts, which the batched env (twin.envs.batched) runs around one policy step
    # of all its robots
    def _step_begin(self, action: np.ndarray) -> tuple[np.ndarray, list, float, int]:
        """The action clipped, the period's setpoints, Algorithm 1's ``v_body`` and the
        command's count before the step."""
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        n, sub = self.frame_skip, self._sub
        record = self.record_substeps
        # the period's ticks after its first (begun) at this command, then the next policy
        # tick's at the next (Algorithm 2's draw: the env's only use of its random stream in
        # a step, so drawn before the physics as after it)
        i_now = self._i
        setpoints = []
        v_body = self._v_ref
        for k in range(n):
            if k == n - 1:
                v_body = self._v_ref  # Algorithm 1's v_body: the setpoint the step ends at
                self._v_cmd = self._next_command()
            setpoints.append(self._setpoint())
            if record:
                sub["v_setpoint_mps"][(k + 1) % n] = self._v_ref
        return action, setpoints, v_body, i_now

    def _step_buffers(self) -> tuple:
        """Where :meth:`twin.robot.Robot.policy_step` writes the ticks' rows."""
        return (
            self._sensors,
            self._hip_torque_buf,
            self._hips,
            self._thrust,
            self._readings_rows if self.record_substeps else None,
        )

    def _step_end(self, action: np.ndarray, obs: np.ndarray | None, v_body: float, i_now: int):
        """The step's reward, end and info from its ticks' rows and the next observation."""
        n, sub = self.frame_skip, self._sub
        record = self.record_substeps
        r = self._readings
        peak = max(self._thrust_first, float(self._thrust[:-1].max()) if n > 1 else 0.0)
        self._thrust_first = float(self._thrust[-1])
        margin = 1.0 - peak / self.fc.max_collective_thrust_n(r.battery_v, r.battery_a)
        terms = self._get_rew(v_body, action)
        reward = float(sum(terms.values()))
        score = terms["alive"] + terms["foot_speed"] + terms["no_support"]
        self._prev_action = action
        self._step += 1
        fell = self._fallen(r)
        if fell:
            # the steps the fall leaves are scored as Algorithm 1 scores a robot without
            # support: falling must never pay more than staying up with both feet off
            lost = -self._rcfg.beta * max(self._episode_steps - (i_now + 1), 0)
            terms["no_support"] += lost
            reward += lost
            score += lost
        self._episode_score += score
        obs = self._observation(obs)
        info = self._info_now(terms, margin) | {"score": score, "fell": fell}
        if record:
            s = self._sensors
            touch = s[:, self._s_touch]
            rows = np.roll(self._readings_rows, 1, axis=0)  # row k: tick k's (the first's last)
            rows[0] = self._readings_first
            self._readings_first = self._readings_rows[-1].copy()
            sub["pitch_rad"][:] = rows[:, PITCH]
            sub["yaw_rad"][:] = rows[:, YAW]
            sub["v_true_mps"][:] = forward_speed(
                rows[:, VEL_NED.start], rows[:, VEL_NED.start + 1], rows[:, YAW]
            )
            sub["v_setpoint_mps"][0] = self._v_first
            self._v_first = self._v_ref
            info["substeps"] = {k: v.copy() for k, v in sub.items()} | {
                "foot_pos_m": s[:, self._s_footpos].reshape(-1, 2, 3).copy(),
                "hip_pos_m": s[:, self._s_hippos].copy(),
                "foot_vel_mps": s[:, self._s_footvel].reshape(-1, 2, 3).copy(),
                "contact": touch > 0.0,
                "ground_force_n": touch.sum(axis=1),
                "hip_torque_nm": self._hip_torque_buf.copy(),
            }
        return obs, reward, fell, False, info

    def _fallen(self, r: Readings) -> bool:
        if r.tilt_cos < self._fall_cos or abs(self.hip_height_error_m(r)) > self._fall_dz:
            return True
        return bool(abs(self._heading_error_rad(r)) > self._fall_heading)

    def _heading_error_rad(self, r: Readings) -> float:
        """The heading off the one the vehicle is asked to hold, in (-pi, pi]."""
        return (r.yaw_rad - self.sp.yaw_rad + math.pi) % (2.0 * math.pi) - math.pi

    def _get_rew(self, v_body: float, action: np.ndarray) -> dict[str, float]:
        rc = self._rcfg
        s = self._sensors
        touch_n = s[:, self._s_touch]
        gc = self._clock
        clock_on = gc is not None and v_body >= rc.epsilon
        if self._clock_similarity and self.clock:
            phase0, hz = self.obs.clock_at(self._step)
            phase = phase0 + self._tick_s * hz
        else:
            phase = self._step * self._clock_step + self._clock_sub
        first = len(s) - 1 if self.reward_sampling == "instant" else 0
        speed = self._speed
        duty = gc.duty_at(v_body) if gc is not None else 0.0
        hip, excess, flight, feet_off, clock = self._cost_kernel(
            touch_n,
            s[:, self._s_footvel],
            self._hip_torque_buf,
            self.legs_share_n,
            phase,
            duty,
            clock_on,
            first,
            speed,
        )
        swing = (
            self._swing_kernel(
                s[:, self._s_foot_z], phase, duty, self._foot_ground_z, self._swing_m, first
            )
            if clock_on and self._swing_m is not None
            else 0.0
        )
        periodic = (
            # a foot's force against the legs' share of the weight (what a stance carries), its
            # speed against the walking command's (a foot dragged along pays 1)
            self._periodic_kernel(
                touch_n,
                speed,
                phase,
                duty,
                self.legs_share_n or self._weight_n,
                max(v_body, rc.epsilon),
                first,
            )
            if clock_on
            else 0.0
        )
        terms = reward_terms_mean(
            v_body,
            touch_n[first:] > 0.0,
            speed[first:],
            alpha=rc.alpha,
            beta=rc.beta,
            epsilon=rc.epsilon,
        )
        w = self._terms_w
        hip /= self._stall
        da = action - self._prev_action
        r = self._readings
        q = r.pitch_rate_radps
        # each optional term's cost before its weight, kept for info (a weight of 0 still shows
        # what the gait would pay)
        self._costs = {
            "hip_torque": hip * hip,
            "ground_force": excess / self._weight_n,
            "action_rate": float(da @ da),
            "pitch_rate": q * q,
            # the airframe's pitch at the step's end: a gait whose stance legs tow the body
            # (the servos pulling the hip back over a planted foot) tilts it to fly on
            "pitch": r.pitch_rad**2,
            # the heading off the setpoint's at the step's end: a slow stride's stance foot,
            # 6 cm to the side of the centre line, yaws the body beyond the rotors' 0.28 N m
            "heading": self._heading_error_rad(r) ** 2,
            # a flight phase, both feet off: Algorithm 1 pays it as a step without support
            # (-beta) when the body moves; the term weighs it beyond that, stopped or moving
            "flight": flight,
            # each foot off the ground, the share of the feet (0: both down, 1: both up): a
            # walk's stances overlap (each foot down over half the stride or more), which
            # Algorithm 1, asking for one foot, does not ask for
            "feet_off": feet_off,
            # the share of the step's ticks and feet whose contact is not the gait clock's
            # (the left foot down the first ``duty`` of each cycle, the right half a cycle
            # later; legs.env.Observation counts the same steps), while the body moves:
            # standing, Algorithm 1 asks for both feet down whatever the clock
            "clock": clock,
            # the swing feet's shortfall below the clock's swing of env.swing_height_m (a
            # half-sine from lift-off to touchdown), in that height, while the body moves: a
            # shuffle's 2-5 mm pays nearly 1
            "swing_height": swing,
            # the clock's phases scored smoothly, while the body moves: a swing foot's ground
            # force, a stance foot's speed (each its share, at most 1)
            "periodic": periodic,
        }
        for k, c in self._costs.items():
            terms[k] = -getattr(w, k) * c
        return terms

    def _info_now(self, terms: dict[str, float], margin: float) -> dict[str, Any]:
        r = self._readings
        s = self.plant.data.sensordata
        vel = s[self._s_footvel].reshape(2, 3)
        touch = s[self._s_touch]
        info = {
            "episode_score": self._episode_score,
            "v_setpoint_mps": self._v_ref,
            "v_observed_mps": (
                r.forward_speed_mps
                if self.velocity_source == "truth"
                else self.robot.onboard.v_forward_est
            ),
            "v_true_mps": r.forward_speed_mps,
            "contact": touch > 0.0,
            "foot_speed_mps": np.linalg.norm(vel, axis=1),
            "ground_force_n": float(touch.sum()),
            "pitch_deg": math.degrees(r.pitch_rad),
            "hip_height_error_m": self.hip_height_error_m(r),
            "thrust_n": self.fc.last_thrust_n,
            "thrust_margin": margin,
        }
        info |= {f"{k}_cost": c for k, c in self._costs.items()}
        return info | terms
