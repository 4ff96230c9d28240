"""The onboard loop: what runs on the robot's computer, unchanged on hardware.  Mocap frames in,
servo targets out, behind one :meth:`Onboard.tick` per physics step:

mocap frames (and, IMU-aided, the accelerometer) -> velocity estimator (as they arrive) ->
policy (at its rate, NumPy weights, no PyTorch) -> servo targets (streamed every tick).

Two ways to close the policy around the legs (``configs/twin.yaml``, ``policy.joint_angles``):
``measured`` reads the robot's joint sensors and sends the policy's targets; ``shadow`` is the
paper's loop on hardware (III.B): the policy drives a copy of its training model, whose body
moves at the estimated forward velocity, and the robot's servos follow that copy's joint angles,
streamed every tick.

A policy trained on the coupled body (``+body`` observations, ``twin/envs/``) also reads the body
state, from what the autopilot reports (on hardware its LOCAL_POSITION_NED and ATTITUDE): the
hip's height above the ride height, the vertical speed, pitch and pitch rate
(:func:`body_state`).  It runs in the measured loop: the shadow's body cannot move.  A
``+clock`` policy reads the gait clock, which this loop counts in policy steps from its reset.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from aero.readings import Readings
from legs.config import LegsConfig
from legs.env import Observation, check_policy_clock, observation_parts
from legs.export import NumpyPolicy
from legs.model import JOINTS, LegModel
from twin.onboard.estimator import EstimatorConfig, VelocityEstimator
from twin.onboard.imu import ImuBlock, ImuSample
from twin.onboard.mocap import MocapFrame

# the servos' readout noise in the measured loop: its own random stream of the flight's seed,
# default_rng((seed, READOUT_STREAM)), beside the mocap's (default_rng(seed)) and the IMU's
READOUT_STREAM = 2


def body_state(
    readings: np.ndarray, lever_m: float, ride_height_m: float, yaw_ref_rad: float
) -> np.ndarray:
    """The body state a ``+body`` policy observes (``legs.env.BODY_STATE``), from an
    autopilot's readings as ``aero.Quadrotor.fast_readings`` lays them out (NED position of the
    CG, NED velocity, roll, pitch, yaw, FRD rates): the hip's height above ``ride_height_m``
    (the CG ``lever_m`` above the hip when level), the vertical speed (up), pitch and pitch rate
    (FRD: nose up positive), the heading error from ``yaw_ref_rad`` (NED yaw, the heading the
    autopilot is asked to hold; wrapped to [-pi, pi)) and the yaw rate (FRD)."""
    r = Readings(readings)
    hip_up = r.height_m - lever_m * r.tilt_cos
    heading = (r.yaw_rad - yaw_ref_rad + math.pi) % (2.0 * math.pi) - math.pi
    return np.array(
        [hip_up - ride_height_m, r.climb_rate_mps, r.pitch_rad, r.pitch_rate_radps, heading,
         r.yaw_rate_radps]
    )  # fmt: skip


def measured_onboard(
    setup, policy, *, joint_sensors, lever_m: float, seed: int, motion_step_s: float = 0.0, **kw
) -> Onboard:
    """The onboard loop of ``setup`` (a :class:`twin.settings.Setup`: its legs, estimator,
    policy rate, loop, standing and targets) on the robot's joints and its CG's lever above the
    hip, its body state measured from where the walking mode holds the hip; ``kw``: the rest of
    :class:`Onboard`'s (``loop``, ``observation``).  One build for the twin's robot and the
    hardware bridge; ``motion_step_s``: the step of the body's motion the IMU-aided estimator
    assumes (``estimator.imu.motion_step_s``: the twin's physics step, 0 on hardware)."""
    tw = setup.twin
    kw.setdefault("loop", tw.policy.joint_angles)
    estimator = setup.estimation.estimator
    if estimator.imu is not None and motion_step_s:
        imu = estimator.imu.model_copy(update={"motion_step_s": motion_step_s})
        estimator = estimator.model_copy(update={"imu": imu})
    return Onboard(
        setup.legs,
        estimator,
        policy,
        policy_ticks=setup.ticks(tw.rates.policy_hz, "rates.policy_hz"),
        joint_sensors=joint_sensors,
        lever_m=lever_m,
        ride_height_m=tw.coupling.ride_height_m + tw.autopilot.walk_height_offset_m(),
        stand=tw.policy.stand,
        targets=tw.policy.targets,
        seed=seed,
        substeps=setup.substeps,
        **kw,
    )


class Onboard:
    """The robot's computer.  ``policy_ticks``: ticks per policy step (the clock's divider).
    ``joint_sensors``: the robot's legs, read in the ``measured`` loop (on hardware, the servos'
    reported positions).  ``policy``: the NumPy policy it runs, or None when the actions come
    from outside (a training env, :meth:`decide`); then ``observation`` names the layout."""

    def __init__(
        self,
        legs: LegsConfig,
        estimator: EstimatorConfig,
        policy: NumpyPolicy | None,
        *,
        policy_ticks: int,
        loop: str,
        joint_sensors: LegModel | None = None,
        lever_m: float | None = None,
        ride_height_m: float | None = None,
        stand: str = "zero_pose",
        targets: str = "hold",
        seed: int = 0,
        observation: str | None = None,
        substeps: int = 1,
    ):
        """``lever_m``, ``ride_height_m``: the CG's height above the hip and the hip's ride
        height, for a ``+body`` policy's body state; ``stand``: how the legs stand,
        ``targets``: how the servo targets go between policy steps (``configs/twin.yaml``,
        ``policy.stand``, ``policy.targets``); ``seed``: the measured loop's readout noise
        (``servo.position_noise_rad``), drawn again from it at each reset; ``substeps``: the
        physics steps of a tick (the shadow's model steps them each tick)."""
        if loop not in ("shadow", "measured"):
            raise ValueError(f"loop must be 'shadow' or 'measured', not {loop!r}")
        if stand not in ("zero_pose", "policy"):
            raise ValueError(f"stand must be 'zero_pose' or 'policy', not {stand!r}")
        if stand == "policy" and loop != "measured":
            raise ValueError("a policy that stands the legs runs in the measured loop")
        self.policy_stands = stand == "policy"
        if targets not in ("hold", "ramp"):
            raise ValueError(f"targets must be 'hold' or 'ramp', not {targets!r}")
        if targets == "ramp" and loop != "measured":
            raise ValueError("ramped servo targets run in the measured loop")
        self.ramp = targets == "ramp"
        if loop == "measured" and joint_sensors is None:
            raise ValueError("the measured loop needs the robot's joint sensors")
        if policy is None and observation is None:
            raise ValueError("without a policy the onboard loop needs the observation's name")
        kind = policy.observation if policy is not None else observation
        assert kind is not None
        _, self.needs_body, _ = observation_parts(kind)
        if policy is not None:
            check_policy_clock(policy.meta, legs)
        if self.needs_body and loop != "measured":
            raise ValueError(
                f"a {kind!r} policy runs in the measured loop (policy.joint_angles:"
                " measured): the shadow's body cannot move"
            )
        if self.needs_body and (lever_m is None or ride_height_m is None):
            raise ValueError(f"a {kind!r} policy needs lever_m and ride_height_m")
        self._lever_m, self._ride_height_m = lever_m, ride_height_m
        self._seed = seed
        self.policy = policy
        self.policy_ticks = policy_ticks
        self.estimator = VelocityEstimator(estimator)
        self.shadow = LegModel(legs) if loop == "shadow" else None
        # the legs the policy reads: its own training model (shadow) or the robot's
        policy_legs = self.shadow if self.shadow is not None else joint_sensors
        assert policy_legs is not None
        self.obs = Observation(legs, kind, policy_legs)
        if policy is not None:
            n_in = policy.weights[0].shape[1]
            if n_in != len(self.obs.low):
                raise ValueError(
                    f"the policy takes {n_in} inputs, its {kind!r} observation has "
                    f"{len(self.obs.low)} (exported for another observation layout)"
                )
        self.zero_pose = np.zeros(len(JOINTS))
        self._targets = np.zeros(len(JOINTS))
        # ramped: the targets the servos have now, from the last policy step's toward _targets
        self._ramp_from = np.zeros(len(JOINTS))
        self._out = np.zeros(len(JOINTS))
        # the ramp's fraction at each tick of a policy period, reached at its last
        self._ramp_f = (np.arange(policy_ticks) + 1)[:, None] / policy_ticks
        self._shadow_step = mujoco.mj_step
        self._substeps = substeps
        if self.shadow is not None:
            # the shadow's joint angles as a view into its qpos (its joints are consecutive)
            adr = self.shadow.idx.joint_qpos
            if list(adr) != list(range(adr[0], adr[0] + len(adr))):
                raise ValueError("the legs' model must list its four joints consecutively")
            self._shadow_joints = self.shadow.data.qpos[adr[0] : adr[0] + len(adr)]
        self.observation: np.ndarray | None = None
        self.reset()

    def reset(self, seed: int | None = None, pose: np.ndarray | None = None) -> None:
        """Start again: a fresh estimator, the gait clock at 0, the servo targets at ``pose``
        (default the zero posture); ``seed``: the readout noise's seed from now on."""
        if seed is not None:
            self._seed = seed
        self.tick_count = 0
        self.policy_steps = 0  # the gait clock's count
        self.estimator = VelocityEstimator(self.estimator.cfg)
        if self.shadow is not None:
            self.shadow.reset(self.zero_pose)
        else:
            # the robot's servos report their positions with noise; the shadow's are exact
            self.obs.rng = np.random.default_rng((self._seed, READOUT_STREAM))
        start = self.zero_pose if pose is None else np.asarray(pose, dtype=float)
        self.prev_action = self.obs.targets_to_action(start)
        self._targets[:] = self.obs.action_to_targets(self.prev_action) if pose is not None else 0
        self._out = self._targets.copy()
        self._ramp_from[:] = self._targets
        self._ramp_rows = np.tile(self._targets, (self.policy_ticks, 1))
        self.v_forward_est = 0.0
        self.v_forward_std = float("inf")
        self.v_forward_stale = True
        self.observation = None
        self._stand = False

    @property
    def policy_due(self) -> bool:
        """Whether the next tick runs the policy (and asks the estimator for the state now)."""
        return self.tick_count % self.policy_ticks == 0

    def tick(
        self,
        time_us: int,
        frames: Sequence[MocapFrame],
        *,
        stand: bool,
        imu: ImuSample | ImuBlock | None = None,
        readings: np.ndarray | None = None,
        yaw_ref_rad: float = 0.0,
    ) -> np.ndarray:
        """One tick at ``time_us``: the frames that arrived, whether the legs should stand
        (hold the zero posture) or walk, and the latest accelerometer reading (for the
        IMU-aided estimator; taken before the frames), or the block of readings since the last
        tick that brought one; ``readings``: the autopilot's now and ``yaw_ref_rad`` the heading
        it holds (NED), for a ``+body`` policy's body state (:func:`body_state`); returns the
        four servo targets (rad), a view valid until the next tick.  With ``stand="policy"``
        the policy runs standing too, on the same observation (the coupled env's standing
        phases).  :meth:`sense`, :meth:`observe`, :meth:`decide` and :meth:`output` in turn."""
        self.sense(frames, imu)
        if self.policy_due:
            self.observe(time_us, stand=stand, readings=readings, yaw_ref_rad=yaw_ref_rad)
            self.decide()
        return self.output(stand)

    def sense(self, frames: Sequence[MocapFrame], imu: ImuSample | ImuBlock | None) -> None:
        """The estimator takes the accelerometer's readings, then the frames that arrived."""
        est = self.estimator
        if imu is not None:
            if isinstance(imu, ImuBlock):
                est.add_imu_block(imu)
            else:
                est.add_imu(imu)
        for frame in frames:
            est.update(frame)

    def observe(
        self,
        time_us: int,
        *,
        stand: bool,
        readings: np.ndarray | None = None,
        yaw_ref_rad: float = 0.0,
        command_speed_mps: float | None = None,
    ) -> np.ndarray | None:
        """At a policy tick: the estimate now and the policy's observation (also kept in
        :attr:`observation`), or None when the legs stand in the zero posture (no policy).
        ``command_speed_mps``: the forward speed the robot is asked to walk at, which a
        similarity gait clock runs at (without it, at the estimate)."""
        if self.ramp:
            self._ramp_from[:] = self._out  # where the servos are asked to be now
        e = self.estimator.estimate(time_us)
        # along the heading now (the IMU's attitude when aided, else the last mocap yaw)
        self.v_forward_est = e.forward_velocity() if e.initialised else 0.0
        self.v_forward_std = e.forward_velocity_std() if e.initialised else 0.0
        self.v_forward_stale = e.stale
        self._stand = stand
        if stand and not self.policy_stands:
            self.observation = None
            return None
        # the policy's range of body speeds is its training range (clipped in build)
        body = None
        if self.needs_body:
            if readings is None:
                raise ValueError("a +body policy needs the autopilot's readings")
            body = body_state(readings, self._lever_m, self._ride_height_m, yaw_ref_rad)
        # standing too, the estimate: what the coupled env's standing phases observe
        self.observation = self.obs.build(
            self.v_forward_est, self.prev_action, body, self.policy_steps, command_speed_mps
        )
        return self.observation

    def decide(self, action: np.ndarray | None = None) -> None:
        """The policy step after :meth:`observe`: the policy's action on the observation, or
        ``action`` given from outside (a training env's, in [-1, 1]), as the servo targets."""
        if self.observation is None:
            self._targets[:] = self.zero_pose
            self.prev_action = self.obs.targets_to_action(self.zero_pose)
        else:
            if action is None:
                if self.policy is None:
                    raise ValueError("the onboard loop has no policy: give the action")
                action = self.policy.act(self.observation)
            self.prev_action = action
            self._targets[:] = self.obs.action_to_targets(action)
        if self.ramp:
            # the period's ramp at once, a row per tick (the same arithmetic as one a tick)
            self._ramp_rows = self._ramp_from + (self._targets - self._ramp_from) * self._ramp_f
        self.policy_steps += 1
        shadow = self.shadow
        if shadow is not None:
            # standing, the shadow stands still too: its feet stay planted for the first
            # step, and the estimate's noise does not drag them
            shadow.data.ctrl[:] = self._targets
            shadow.set_body_velocity(0.0 if self._stand else max(self.v_forward_est, 0.0))

    def output(self, stand: bool) -> np.ndarray:
        """This tick's servo targets (a view valid until the next tick); ``stand``: the legs
        hold the zero posture this tick (the shadow's joints are not streamed)."""
        phase = self.tick_count % self.policy_ticks
        self.tick_count += 1
        shadow = self.shadow
        if shadow is not None and not stand:
            # the servos follow the shadow's joint angles, streamed every tick
            self._shadow_step(shadow.model, shadow.data, self._substeps)
            return self._shadow_joints
        if self.ramp:
            # a first-order hold: the new targets reached at the policy period's last tick
            self._out = self._ramp_rows[phase]
            return self._out
        return self._targets
