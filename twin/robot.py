"""The robot, one for every loop: the plant (``twin.cosim``), the built-in autopilot
(``twin.autopilot``) and the onboard loop (``twin.onboard``), with the motion-capture and IMU
models between the world and the robot's computer, on one clock.  The training env
(``twin.envs``), ``twin fly``, ``twin sitl``, ArduPilot's JSON back end and the hardware shadow
loop all drive this class; a policy is trained on exactly the robot it flies on.

One tick at time t (``rates.autopilot_hz``; the physics' MuJoCo steps inside it, the
autopilot's and the force model's outputs held over it):
1. :meth:`Robot.begin`: the autopilot reads the plant (pose, velocity, rates, battery at t) and
   gives four ESC duties for the setpoint; mocap captures the airframe's CG at its rate and the
   frames that have arrived (latency), with the accelerometer's readings, go to the onboard
   loop's estimator; at a policy tick the onboard loop builds the policy's observation;
2. :meth:`Robot.finish`: the policy's action (the onboard policy's, or one given from outside:
   the training env's), the servo targets, and the plant steps to the next tick.

:meth:`Robot.step_setpoint` is both for a flight.  Nothing here reaches into the engines:
ArduPilot's JSON back end or a real flight controller replaces the autopilot
(:meth:`Robot.step_duties`), ``twin sitl`` the setpoints, hardware the plant.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from aero.config import AeroConfig
from aero.controller import FlightController, Setpoint
from aero.frames import ned_to_world, world_to_ned, yaw_world_to_ned
from aero.quadrotor import Quadrotor
from aero.readings import forward_speed
from legs.env import check_policy_clock, observation_parts
from legs.export import NumpyPolicy
from twin.autopilot import MOTORS_OFF, Autopilot
from twin.cosim.plant import Plant, PlantState
from twin.errors import InputError
from twin.onboard.imu import IMU_STREAM, ImuBlock, ImuModel
from twin.onboard.loop import measured_onboard
from twin.onboard.mocap import MocapConfig, MocapModel
from twin.scenario import Reference
from twin.settings import Setup


class Robot:
    """The co-simulated robot with its autopilot and onboard loop.  Build it from a
    :class:`twin.settings.Setup`, then call :meth:`step_setpoint` (a flight) or
    :meth:`begin` and :meth:`finish` (a driver that decides the action) once per tick.

    ``policy``: the policy the onboard loop flies (default the setup's ``files.policy``);
    ``observation``: instead, no policy of its own, the actions given to :meth:`finish` from
    outside on this observation layout (a training env).
    """

    def __init__(
        self,
        setup: Setup,
        *,
        seed: int = 0,
        policy: NumpyPolicy | None = None,
        observation: str | None = None,
    ):
        self.setup = setup
        self.substeps = setup.substeps
        self.plant = plant = Plant(
            setup.aero, setup.legs, setup.twin.coupling, seed=seed, substeps=self.substeps
        )
        self.dt_us = plant.dt_us
        self.dt_s = plant.dt_s
        self.lever_m = plant.lever_m
        self.mass_kg = plant.mass_kg
        self.autopilot = Autopilot(setup, plant, plant.dt_s)
        self.sp = self.autopilot.sp
        self.seed = seed
        est_cfg = setup.estimation
        self._imu_aided = est_cfg.estimator.aiding == "imu"
        loop = setup.twin.policy.joint_angles
        if observation is None:
            self.policy: NumpyPolicy | None = (
                policy if policy is not None else NumpyPolicy.load(setup.policy_path)
            )
            where = setup.policy_path if policy is None else "the policy"
            kind = self.policy.observation
            try:
                check_policy_clock(self.policy.meta, setup.legs)
            except ValueError as exc:
                raise InputError(f"{where}: {exc}") from None
        else:
            self.policy, where, kind = None, "the driver", observation
        if observation_parts(kind)[1] and loop != "measured":
            raise InputError(
                f"{setup.source}: policy.joint_angles: {loop!r}, but {where} observes the body "
                f"state ({kind!r}): it runs in the measured loop (the shadow's body cannot move)"
            )
        for key, value in (("stand", "policy"), ("targets", "ramp")):
            if getattr(setup.twin.policy, key) == value and loop != "measured":
                raise InputError(
                    f"{setup.source}: policy.{key}: {value!r} runs in the measured loop, not"
                    f" {loop!r} (policy.joint_angles)"
                )
        self.policy_ticks = setup.ticks(setup.twin.rates.policy_hz, "rates.policy_hz")
        self.mocap_ticks = setup.ticks(est_cfg.mocap.rate_hz, "mocap.rate_hz")
        self.onboard = measured_onboard(
            setup,
            self.policy,
            joint_sensors=plant.legs,
            lever_m=plant.lever_m,
            seed=seed,
            motion_step_s=plant.physics_dt_s,  # the plant's CG moves in MuJoCo's steps
            loop=loop,
            observation=observation,
        )
        self._needs_body = self.onboard.needs_body
        self._similarity_clock = self.onboard.obs.similarity_clock
        # the accelerometer's readings since the estimator last needed them (at a frame or a
        # policy step), a row per tick: one copy a tick, the noise added per block
        self._imu_block = ImuBlock(
            self.policy_ticks, len(plant.imu_row), plant.imu_row_force_at, self.dt_us
        )
        # False: the robot's computer gets no mocap frames (a lost link; ``twin sitl`` tests)
        self.mocap_on = True
        self.servos: np.ndarray = np.zeros(4)  # the last tick's servo targets
        self.mocap: MocapModel  # and the IMU's model: made by reset, from the seed
        self.imu: ImuModel | None = None
        self._due = False
        self.reset()

    def reset(
        self,
        seed: int | None = None,
        *,
        joint_angles_rad: np.ndarray | None = None,
        aero: AeroConfig | None = None,
        mocap: MocapConfig | None = None,
    ) -> None:
        """Standing start: the legs in the zero posture (or ``joint_angles_rad``, the servos
        holding it) with the feet on the ground, the hip at the ride height, the rotors
        still, the autopilot armed holding that position.  A reset robot flies as a new one:
        its JSBSim vehicle reset (``aero``: another configuration of it, e.g. randomised, a new
        vehicle) and every random stream from ``seed`` (default the robot's): the mocap's
        ``default_rng(seed)``, the IMU's and the servo readout's their own streams of it.
        ``mocap``: another mocap model's configuration."""
        if seed is not None:
            self.seed = seed
        seed = self.seed
        plant = self.plant
        self.tick = 0
        self.time_us = 0
        if aero is not None and aero != plant.quad.config:
            plant.quad = Quadrotor(aero, host_propagation=True)
        # (the plant's reset resets the vehicle: a reset vehicle flies, to the bit, as a new one)
        plant.reset(joint_angles_rad)
        self.arm()
        self.onboard.reset(seed, joint_angles_rad)
        est = self.setup.estimation
        self.mocap = MocapModel(mocap or est.mocap, np.random.default_rng(seed))
        cfg = est.imu
        self.imu = (
            ImuModel(cfg, np.random.default_rng((seed, IMU_STREAM)))
            if cfg is not None and self._imu_aided
            else None
        )
        self._imu_block.clear()
        self._frames: list = []  # arrived, for the estimator at the next policy tick
        self.state: PlantState | None = None

    def resolved_config(self) -> dict[str, Any]:
        """The configuration that flies, for the run folder: the twin's files as loaded, with
        the quadrotor as the plant runs it (the legs' weight in MuJoCo, not a point mass; a
        standing start, its CG the lever above the hip at the ride height; the seed; JSBSim
        at the autopilot's rate)."""
        setup = self.setup
        return {
            "twin": setup.twin.model_dump(),
            "scenario": setup.scenario.model_dump(),
            "aero": self.plant.aero_config.model_dump(),
            "legs": setup.legs.model_dump(),
            "estimation": setup.estimation.model_dump(),
            "policy_path": str(setup.policy_path),
        }

    def arm(self) -> None:
        """The autopilot takes the robot where it stands (its integrators reset, the position
        and heading held) and the ground rig lets go."""
        self.autopilot.arm(self.plant.readings())
        self.plant.hold(False)

    def disarm(self) -> None:
        """Motors off; the ground rig holds the airframe where it is (a biped on two point
        feet cannot stand unpowered: ``twin.cosim.scene``)."""
        self.autopilot.disarm()
        self.plant.hold(True)

    # --- what the pieces hold -----------------------------------------------------------------
    @property
    def fc(self) -> FlightController:
        return self.autopilot.fc

    @property
    def armed(self) -> bool:
        return self.autopilot.armed

    @property
    def duties(self):
        """The last tick's ESC duties."""
        return self.autopilot.duties

    @property
    def estimator(self):
        return self.onboard.estimator

    @property
    def v_forward_est(self) -> float:
        return self.onboard.v_forward_est

    @property
    def v_forward_std(self) -> float:
        return self.onboard.v_forward_std

    # --- frames at the autopilot's edge ------------------------------------------------------
    def setpoint_ned(self, hip_world_m: np.ndarray) -> tuple[float, float, float]:
        """The CG position setpoint (NED, origin on the ground under the world origin) that
        puts the hip at ``hip_world_m`` with the body level."""
        n, e, d = world_to_ned(hip_world_m)
        return (float(n), float(e), float(d - self.lever_m))

    def hip_from_setpoint_ned(self, sp_ned) -> np.ndarray:
        w = ned_to_world(sp_ned)
        w[2] -= self.lever_m
        return w

    # --- the loop ----------------------------------------------------------------------------
    def step(
        self,
        hip_ref_m: np.ndarray,
        vel_ref_mps: np.ndarray,
        yaw_ref_rad: float,
        *,
        stand: bool = False,
    ) -> PlantState:
        """One tick with the hip's reference (world) and heading; ``stand`` holds the zero
        posture instead of running the policy.  Returns the plant's state (valid until the
        next tick)."""
        sp = self.sp
        sp.position_ned_m = self.setpoint_ned(hip_ref_m)
        sp.velocity_ned_mps = tuple(world_to_ned(vel_ref_mps).tolist())
        sp.yaw_rad = yaw_world_to_ned(yaw_ref_rad)
        return self.step_setpoint(sp, stand=stand)

    def follow(self, ref: Reference) -> Callable[[int], PlantState]:
        """A scenario's reference (``twin.scenario``, at the robot's tick) converted once to
        the autopilot's setpoints; the function it returns does tick ``k`` of it."""
        sp = self.sp
        pos = [self.setpoint_ned(p) for p in ref.position_m]
        vel = [tuple(world_to_ned(v).tolist()) for v in ref.velocity_mps]
        yaw = [yaw_world_to_ned(float(y)) for y in ref.yaw_rad]
        stand = ref.stand.tolist()
        step = self.step_setpoint

        def step_k(k: int) -> PlantState:
            sp.position_ned_m, sp.velocity_ned_mps, sp.yaw_rad = pos[k], vel[k], yaw[k]
            return step(sp, stand=stand[k])

        return step_k

    def step_setpoint(
        self,
        sp: Setpoint,
        *,
        stand: bool,
        servos: np.ndarray | None = None,
        ground: bool | None = None,
    ) -> PlantState:
        """One tick of a flight with the autopilot's setpoint (NED): :meth:`begin`, then
        :meth:`finish` with the onboard policy's action.  Standing, the autopilot is told of
        the ground and its rate loop takes the standing inertia.  ``servos``: targets that
        replace the onboard loop's (tests, hardware-in-the-loop), the mocap still running.
        ``ground``: whether the feet are on the ground, when it is not ``stand`` (a vehicle
        that holds the legs still in the air).  Disarmed, the motors are off."""
        self.begin(sp, stand=stand, ground=ground)
        return self.finish(servos=servos)

    def begin(
        self,
        sp: Setpoint | None,
        *,
        stand: bool,
        ground: bool | None = None,
        duties: Sequence[float] | None = None,
    ) -> np.ndarray | None:
        """The tick's first half: the autopilot's duties for ``sp`` (or ``duties`` from an
        autopilot outside the twin), the mocap's frames and the accelerometer to the onboard
        loop.  At a policy tick, returns the policy's observation (None standing in the zero
        posture, and between policy ticks)."""
        plant = self.plant
        if duties is None:
            pinned = stand if ground is None else ground  # the feet on the ground, legs still
            self.autopilot.update(plant.readings(), sp, stand=stand, pinned=pinned)
        else:
            self.autopilot.duties = duties
        onboard = self.onboard
        due = self._due = onboard.policy_due
        self._intake(due)
        self._stand = stand
        if not due:
            return None
        return self._observe(stand)

    def _observe(self, stand: bool) -> np.ndarray | None:
        """The onboard loop's observation at this policy tick; a +body policy's body state
        from the autopilot's readings (the view fc.update read) and the heading the built-in
        autopilot holds."""
        body = self._needs_body
        command = None
        if self._similarity_clock:
            # a similarity gait clock runs at the walking command: the setpoint's forward speed
            sp = self.sp
            vn, ve, _ = sp.velocity_ned_mps
            command = forward_speed(vn, ve, self.fc.yaw_hold if sp.yaw_rad is None else sp.yaw_rad)
        return self.onboard.observe(
            self.time_us,
            stand=stand,
            readings=self.plant.readings() if body else None,
            yaw_ref_rad=self.fc.yaw_hold if body else 0.0,
            command_speed_mps=command,
        )

    def finish(
        self, *, action: np.ndarray | None = None, servos: np.ndarray | None = None
    ) -> PlantState:
        """The tick's second half: at a policy tick the policy steps (``action``: given from
        outside, else the onboard policy's), the servo targets (``servos``: replacing the
        onboard loop's), and the plant steps.  Returns the plant's state."""
        onboard = self.onboard
        if self._due:
            onboard.decide(action)
        out = onboard.output(self._stand)
        self.servos = out if servos is None else servos
        state = self.plant.step(self.autopilot.duties, self.servos)
        self.tick += 1
        self.time_us += self.dt_us
        self.state = state
        return state

    def policy_step(
        self,
        action: np.ndarray,
        setpoints: Sequence[tuple[tuple, tuple, bool, float]],
        sensors_out: np.ndarray,
        actuator_force_out: np.ndarray,
        actuators: np.ndarray,
        thrust_out: np.ndarray,
        readings_out: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """A driver's policy step from a policy tick begun (:meth:`begin`): :meth:`finish`
        with ``action``, then :meth:`begin` and :meth:`finish` of each tick of the period, and
        :meth:`begin` of the next policy tick; returns its observation.  ``setpoints``: for
        each tick after the first and the next policy tick, the autopilot's (NED position,
        NED velocity, pinned: the feet on the ground and the legs still, NED yaw) while the
        legs walk;
        each tick's sensors into the rows of ``sensors_out`` and the forces of ``actuators``
        into ``actuator_force_out``; after each :meth:`begin`, the autopilot's collective
        thrust into ``thrust_out`` and (given) its readings into ``readings_out``.  The same
        ticks as those calls one by one (a test proves it), with the Python between them
        once."""
        self._policy_begin(action, setpoints)
        plant = self.plant
        force, physics, drive, advance = (
            plant.data.actuator_force,
            plant.physics,
            self._drive,
            self._advance,
        )
        for i, setpoint in enumerate(setpoints):
            drive()
            physics()
            advance(
                i, setpoint, force, sensors_out, actuator_force_out, actuators, thrust_out,
                readings_out,
            )  # fmt: skip
        return self._policy_end()

    # the policy step's parts, which a batch of robots (twin.robot_batch) runs around one
    # physics step of them all
    def _policy_begin(self, action: np.ndarray, setpoints: Sequence) -> None:
        """The policy tick's second half begins: the action."""
        if len(setpoints) != self.policy_ticks:
            raise ValueError(f"{len(setpoints)} setpoints for a period of {self.policy_ticks}")
        self.onboard.decide(action)

    def _drive(self) -> None:
        """A tick's second half up to the physics: the servo targets and the force model."""
        self.servos = out = self.onboard.output(False)
        self.plant.force_model(self.autopilot.duties, out)

    def _advance(
        self,
        i: int,
        setpoint: tuple[tuple, tuple, bool, float],
        force: np.ndarray,
        sensors_out: np.ndarray,
        actuator_force_out: np.ndarray,
        actuators: np.ndarray,
        thrust_out: np.ndarray,
        readings_out: np.ndarray | None,
    ) -> None:
        """Tick ``i`` of the policy step stepped (``force``: MuJoCo's actuator forces after
        it), then the next tick's first half at ``setpoint``."""
        state = self.plant.stepped()
        sensors_out[i] = state.raw_sensors
        actuator_force_out[i] = force[actuators]
        self.tick += 1
        self.time_us += self.dt_us
        self.state = state
        sp = self.sp
        sp.position_ned_m, sp.velocity_ned_mps, pinned, sp.yaw_rad = setpoint
        r = self.plant.readings()
        ap = self.autopilot
        ap.update(r, sp, stand=False, pinned=pinned)
        thrust_out[i] = ap.fc.last_thrust_n
        if readings_out is not None:
            readings_out[i] = r
        self._intake(i == self.policy_ticks - 1)

    def _policy_end(self) -> np.ndarray | None:
        """The next policy tick begun: its observation."""
        self._due, self._stand = True, False
        return self._observe(False)

    def step_duties(
        self, duties: Sequence[float], *, stand: bool, servos: np.ndarray | None = None
    ) -> PlantState:
        """One tick on four ESC duties from an autopilot outside the twin (ArduPilot through
        its JSON back end, a flight controller in the loop): the mocap model and the onboard
        loop run as in :meth:`step_setpoint`, the built-in autopilot does not."""
        self.begin(None, stand=stand, duties=duties)
        return self.finish(servos=servos)

    def settle(self, sp: Setpoint, ticks: int, servos: np.ndarray) -> None:
        """``ticks`` ticks standing at ``sp`` with the servos held at ``servos``, the onboard
        loop's estimator fed but its policy clock still (a training episode's start: the
        autopilot takes its share before the first policy step)."""
        plant = self.plant
        for _ in range(ticks):
            self.autopilot.update(plant.readings(), sp, stand=False, pinned=True)
            self._intake(False)
            self.state = plant.step(self.autopilot.duties, servos)
            self.tick += 1
            self.time_us += self.dt_us

    def _intake(self, due: bool) -> None:
        """What reaches the robot's computer this tick: mocap captures the CG at its rate; the
        frames that have arrived and the accelerometer's readings go to the estimator at the
        policy tick (``due``; or when the readings' block is full), in their order: the
        estimate the policy reads is the one of every frame as it arrived (a frame is older
        than the readings beside it by the mocap's latency, and the estimator integrates the
        readings up to each frame's capture), with a few calls a policy step, not a few a
        tick."""
        plant, t = self.plant, self.time_us
        if self.tick % self.mocap_ticks == 0:
            pos, yaw = plant.cg_pose_now()
            self.mocap.capture(t, pos, yaw)
        if self.mocap_on:
            frames = self.mocap.poll(t)
            if frames:
                self._frames.extend(frames)
        block = self._imu_block
        if self.state is not None and self.imu is not None:
            # the last tick's reading, held from its start (the plant's integrated IMU)
            block.add(t - self.dt_us, plant.imu_reading())
        if due or block.full:
            imu = None
            if len(block):
                assert self.imu is not None
                self.imu.read_block(block)
                imu = block
            self.onboard.sense(self._frames, imu)
            self._frames.clear()
            block.clear()

    # --- readings ----------------------------------------------------------------------------
    def weight_n(self) -> float:
        """The whole robot's weight."""
        return self.plant.weight_n()

    def ground_force_n(self) -> float:
        return self.plant.ground_force_n()


__all__ = ["MOTORS_OFF", "Robot"]
