"""The robot as the twin flies it: the plant (``twin.cosim``), the built-in autopilot (``aero``'s
PX4-style controller) and the onboard loop (``twin.onboard``), with the motion-capture model
between the world and the robot's computer, on one clock.

One physics step at time t, :meth:`Twin.step`:
1. the autopilot reads the plant (pose, velocity, rates, battery at t) and gives four ESC
   duties for the setpoint;
2. mocap captures the airframe's CG at its rate; the frames that have arrived (latency) go to
   the onboard loop, which gives four servo targets;
3. the plant steps to t + dt on both and returns the state at t.

Nothing here reaches into the plant's engines: ArduPilot's JSON back end or a real flight
controller replaces the autopilot, ``twin sitl`` the setpoints, hardware the plant.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from aero.controller import FlightController, Mode, Setpoint
from aero.frames import ned_to_world, world_to_ned, yaw_world_to_ned
from legs.env import check_policy_clock, observation_parts
from legs.export import NumpyPolicy
from twin.cosim.plant import Plant, PlantState
from twin.errors import InputError
from twin.onboard.imu import IMU_STREAM, ImuBlock, ImuModel
from twin.onboard.loop import Onboard
from twin.onboard.mocap import MocapModel
from twin.scenario import Reference
from twin.settings import Setup

_MOTORS_OFF = (0.0, 0.0, 0.0, 0.0)


class Twin:
    """The co-simulated robot with its autopilot and onboard loop.  Build it from a
    :class:`twin.settings.Setup`, then call :meth:`step` once per physics step."""

    def __init__(self, setup: Setup, *, seed: int = 0, policy: NumpyPolicy | None = None):
        self.setup = setup
        self.plant = Plant(setup.aero, setup.legs, setup.twin.coupling, seed=seed)
        plant = self.plant
        self.dt_us = plant.dt_us
        self.dt_s = plant.dt_s
        self.lever_m = plant.lever_m
        self.mass_kg = plant.mass_kg
        # The autopilot knows the robot's whole mass (its thrust feed-forward); the inertia its
        # rate loop assumes is scheduled, walking and standing (configs/twin.yaml, autopilot)
        ap = setup.twin.autopilot
        inertia = {
            "bolted": plant.bolted_inertia_kgm2(),
            "composite": plant.composite_inertia_kgm2(),
        }
        self._walk_inertia, self._stand_inertia = (
            inertia[ap.walk_inertia],
            inertia[ap.stand_inertia],
        )
        self._stand_ground_contact = ap.stand_ground_contact
        # walking, the vehicle holds the body or carries its share of the weight (walk_mode)
        self._walk_weight_support = ap.walk_mode == "weight_support"
        vehicle = dataclasses.replace(
            plant.quad.params, mass_kg=plant.mass_kg, inertia_kgm2=self._walk_inertia
        )
        self.fc = FlightController(setup.aero.controller, vehicle, plant.dt_s)
        # the legs' weight hangs 6.5 cm behind the hip in the zero posture: a known moment,
        # held from the start instead of learnt by the rate integrators over seconds
        mx, my, mz = plant.hanging_moment_frd_nm()
        self.fc.torque_feedforward_frd_nm = (-mx, -my, -mz)
        self._share: tuple[float, float] | None = None  # standing, per step
        self._ws = ap.weight_support
        if ap.weight_support is not None:
            ws = ap.weight_support
            self.fc.set_weight_support(ws.vehicle_share, ws.pos_p_z, ws.vel_p_z)
            if self._walk_weight_support:
                zero_pose = setup.twin.policy.stand == "zero_pose"
                stand_share = ws.stand_share if zero_pose else ws.vehicle_share
                self._share = (stand_share, ws.share_rate_per_s * plant.dt_s)
        self._share_now: float | None = None
        self.seed = seed
        est_cfg = setup.estimation
        self._imu_aided = est_cfg.estimator.aiding == "imu"
        self.mocap = MocapModel(est_cfg.mocap, np.random.default_rng(seed))
        self.imu = self._imu_model(seed)
        self.policy = policy if policy is not None else NumpyPolicy.load(setup.policy_path)
        loop = setup.twin.policy.joint_angles
        where = setup.policy_path if policy is None else "the policy"
        try:
            check_policy_clock(self.policy.meta, setup.legs)
        except ValueError as exc:
            raise InputError(f"{where}: {exc}") from None
        if observation_parts(self.policy.observation)[1] and loop != "measured":
            raise InputError(
                f"{setup.source}: policy.joint_angles: {loop!r}, but {where} observes the body "
                f"state ({self.policy.observation!r}): it runs in the measured loop (the "
                "shadow's body cannot move)"
            )
        for key, value in (("stand", "policy"), ("targets", "ramp")):
            if getattr(setup.twin.policy, key) == value and loop != "measured":
                raise InputError(
                    f"{setup.source}: policy.{key}: {value!r} runs in the measured loop, not"
                    f" {loop!r} (policy.joint_angles)"
                )
        self.policy_ticks = setup.ticks(setup.twin.rates.policy_hz, "rates.policy_hz")
        self.mocap_ticks = setup.ticks(est_cfg.mocap.rate_hz, "mocap.rate_hz")
        self.onboard = Onboard(
            setup.legs,
            est_cfg.estimator,
            self.policy,
            policy_ticks=self.policy_ticks,
            loop=loop,
            joint_sensors=plant.legs,
            lever_m=plant.lever_m,
            # the height its body state is measured from: where the hip is held as it walks
            ride_height_m=setup.twin.coupling.ride_height_m + ap.walk_height_offset_m(),
            stand=setup.twin.policy.stand,
            targets=setup.twin.policy.targets,
            seed=seed,
        )
        # the accelerometer's readings since the estimator last needed them (at a frame or a
        # policy step), a row per physics step: one copy a step, the noise added per block
        self._imu_block = ImuBlock(
            self.policy_ticks, len(plant.imu_row), plant.imu_row_force_at, self.dt_us
        )
        self.sp = Setpoint(mode=Mode.POSITION)
        # False: the robot's computer gets no mocap frames (a lost link; ``twin sitl`` tests)
        self.mocap_on = True
        self.servos: np.ndarray = np.zeros(4)  # the last step's servo targets and ESC duties
        self.duties = _MOTORS_OFF
        self.reset()

    def reset(self) -> None:
        """Standing start: the legs in the zero posture with the feet on the ground, the hip at
        the ride height, the rotors still, the autopilot armed holding that position."""
        self.tick = 0
        self.time_us = 0
        self.plant.reset()
        self._standing: bool | None = None
        self.arm()
        self.onboard.reset()
        # the mocap's noise from the seed again: a reset twin flies as a new one
        self.mocap = MocapModel(self.setup.estimation.mocap, np.random.default_rng(self.seed))
        self.imu = self._imu_model(self.seed)
        self._imu_block.clear()
        self.state: PlantState | None = None

    def _imu_model(self, seed: int) -> ImuModel | None:
        cfg = self.setup.estimation.imu
        return ImuModel(cfg, np.random.default_rng((seed, IMU_STREAM))) if cfg else None

    def resolved_config(self) -> dict[str, Any]:
        """The configuration that flies, for the run folder: the twin's files as loaded, with
        the quadrotor as the plant runs it (the legs' weight in MuJoCo, not a point mass; a
        standing start, its CG the lever above the hip at the ride height; the seed)."""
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
        self.armed = True
        self.fc.set_inertia(self._walk_inertia)
        self._standing = None
        self.fc.arm(self.plant.readings())
        self.plant.hold(False)

    def disarm(self) -> None:
        """Motors off; the ground rig holds the airframe where it is (a biped on two point
        feet cannot stand unpowered: ``twin.cosim.scene``)."""
        self.armed = False
        self.plant.hold(True)

    # --- what the pieces hold -----------------------------------------------------------------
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
        """One physics step with the hip's reference (world) and heading; ``stand`` holds the
        zero posture instead of running the policy.  Returns the plant's state at the step's
        start (valid until the next step)."""
        sp = self.sp
        sp.position_ned_m = self.setpoint_ned(hip_ref_m)
        sp.velocity_ned_mps = tuple(world_to_ned(vel_ref_mps).tolist())
        sp.yaw_rad = yaw_world_to_ned(yaw_ref_rad)
        return self.step_setpoint(sp, stand=stand)

    def follow(self, ref: Reference) -> Callable[[int], PlantState]:
        """A scenario's reference (``twin.flights.scenario``) converted once to the autopilot's
        setpoints; the function it returns does physics step ``k`` of it."""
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
        """:meth:`step` with the autopilot's setpoint (NED); standing, the autopilot is told of
        the ground and its rate loop takes the standing inertia.  ``servos``: targets that
        replace the onboard loop's (tests, hardware-in-the-loop), the mocap still running.
        ``ground``: whether the feet are on the ground, when it is not ``stand`` (a vehicle
        that holds the legs still in the air).  Disarmed, the motors are off."""
        plant = self.plant
        pinned = stand if ground is None else ground  # the feet on the ground, the legs still
        contact = pinned and self._stand_ground_contact
        sp.ground_contact = contact
        # the walking mode carries its share while the feet are at the ground, walking or
        # standing (as in the coupled env the policy learnt in).  A stand in the position hold
        # after walking in this mode leaves the legs' load to the slow vertical integrator and
        # the stop's 3 mm offset: the legs carried almost nothing (both feet down 42 % of the
        # default flight's last second, 1.7M-sample coupled policy, seed 2; now 100 %, 3.2 N).
        # In the air (legs still, feet off the ground), the hold.
        sp.weight_support = self._walk_weight_support and (pinned or not stand)
        if self._share is not None:
            self._carry_share(pinned, math.hypot(*sp.velocity_ned_mps[:2]))
        if pinned is not self._standing:
            self._standing = pinned
            self.fc.set_inertia(self._stand_inertia if pinned else self._walk_inertia)
            if contact:
                self.fc.reset_ground_integrators()
        duties = self.fc.update(plant.readings(), sp) if self.armed else _MOTORS_OFF
        return self.step_duties(duties, stand=stand, servos=servos)

    def _carry_share(self, pinned: bool, speed_mps: float) -> None:
        """The walking mode's share: ``stand_share`` while the legs stand on the ground, the
        walking one at the speed setpoint otherwise (``by_speed``), moving towards it at
        ``share_rate_per_s`` (a step in the collective rocks the robot off its feet); the
        flight's first step takes its own."""
        standing, step = self._share  # type: ignore[misc]
        goal = standing if pinned else self._ws.share_at(speed_mps)  # type: ignore[union-attr]
        now = self._share_now
        if now == goal:
            return
        now = goal if now is None else now + min(max(goal - now, -step), step)
        self._share_now = now
        _, pos_p_z, vel_p_z = self.fc.weight_support
        self.fc.set_weight_support(now, pos_p_z, vel_p_z)

    def step_duties(
        self, duties: Sequence[float], *, stand: bool, servos: np.ndarray | None = None
    ) -> PlantState:
        """One physics step on four ESC duties from an autopilot outside the twin (ArduPilot
        through its JSON back end, a flight controller in the loop): the mocap model and the
        onboard loop run as in :meth:`step_setpoint`, the built-in autopilot does not."""
        plant, t = self.plant, self.time_us
        self.duties = duties
        if self.tick % self.mocap_ticks == 0:
            pos, yaw = plant.cg_pose_now()
            self.mocap.capture(t, pos, yaw)
        frames = self.mocap.poll(t) if self.mocap_on else ()
        prev = self.state  # the last step's accelerometer: it held from then to now
        imu = None
        if prev is not None and self._imu_aided and self.imu is not None:
            block = self._imu_block
            block.add(prev.time_us, plant.imu_row)  # sensordata still holds prev's instant
            if frames or block.full or self.onboard.policy_due:
                self.imu.read_block(block)
                imu = block
        if servos is None:
            # a +body policy's body state: the autopilot's readings (the view fc.update read)
            # and the heading the built-in autopilot holds
            body = self.onboard.needs_body
            servos = self.onboard.tick(
                t,
                frames,
                stand=stand,
                imu=imu,
                readings=plant.readings() if body else None,
                yaw_ref_rad=self.fc.yaw_hold if body else 0.0,
            )
        if imu is not None:
            imu.clear()
        self.servos = servos
        state = plant.step(duties, servos)
        self.tick += 1
        self.time_us += self.dt_us
        self.state = state
        return state

    # --- readings ----------------------------------------------------------------------------
    def weight_n(self) -> float:
        """The whole robot's weight."""
        return self.plant.weight_n()

    def ground_force_n(self) -> float:
        return self.plant.ground_force_n()
