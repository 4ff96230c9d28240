"""The built-in autopilot as the robot flies it: ``aero``'s PX4-style controller with what the
twin schedules around it (``configs/twin.yaml``, ``autopilot``).

- the inertia the rate loop assumes, walking (``walk_inertia``) and standing (``stand_inertia``);
- the legs' hanging moment, held as a feed-forward from the start;
- PX4's ground contact while the legs stand (``stand_ground_contact``);
- the walking mode (``weight_support``): the vehicle's share of the weight, at rest, standing
  and by speed, moved at ``share_rate_per_s``.

One :meth:`Autopilot.update` per autopilot tick, in every loop that flies the built-in
autopilot (the training env, ``twin fly``, ``twin sitl``); ArduPilot or a real flight
controller replaces it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from aero.controller import FlightController, Mode, Setpoint
from twin.cosim.plant import Plant
from twin.settings import Setup

MOTORS_OFF = (0.0, 0.0, 0.0, 0.0)


class Autopilot:
    """The flight controller and its schedule, for the plant of ``setup`` stepped every
    ``dt_s`` (the autopilot's tick)."""

    def __init__(self, setup: Setup, plant: Plant, dt_s: float):
        ap = setup.twin.autopilot
        # the autopilot knows the robot's whole mass (its thrust feed-forward); the inertia its
        # rate loop assumes is scheduled, walking and standing
        inertia = {
            "bolted": plant.bolted_inertia_kgm2(),
            "composite": plant.composite_inertia_kgm2(),
        }
        self.walk_inertia = inertia[ap.walk_inertia]
        self.stand_inertia = inertia[ap.stand_inertia]
        self._stand_ground_contact = ap.stand_ground_contact
        # walking, the vehicle holds the body or carries its share of the weight (walk_mode)
        self.walk_weight_support = ap.walk_mode == "weight_support"
        vehicle = dataclasses.replace(
            plant.quad.params, mass_kg=plant.mass_kg, inertia_kgm2=self.walk_inertia
        )
        self.fc = FlightController(setup.aero.controller, vehicle, dt_s)
        # the legs' weight hangs 6.5 cm behind the hip in the zero posture: a known moment,
        # held from the start instead of learnt by the rate integrators over seconds
        mx, my, mz = plant.hanging_moment_frd_nm()
        self.fc.torque_feedforward_frd_nm = (-mx, -my, -mz)
        self.ws = ws = ap.weight_support
        # (the share while the legs stand, its step per tick), or None: a fixed share
        self._share_schedule: tuple[float, float] | None = None
        if ws is not None:
            self.fc.set_weight_support(ws.vehicle_share, ws.pos_p_z, ws.vel_p_z)
            if self.walk_weight_support:
                zero_pose = setup.twin.policy.stand == "zero_pose"
                stand_share = ws.stand_share if zero_pose else ws.vehicle_share
                self._share_schedule = (stand_share, ws.share_rate_per_s * dt_s)
        self.sp = Setpoint(mode=Mode.POSITION)
        self.duties: tuple[float, ...] | list[float] = MOTORS_OFF
        self.armed = False
        self._standing: bool | None = None
        self._share_now: float | None = None
        self._share_key: tuple[bool, float] | None = None  # the last goal's inputs, and it
        self._share_goal = 0.0

    @property
    def share(self) -> float:
        """The vehicle's share of the weight in the walking mode now."""
        return self.fc.weight_support[0]

    def arm(self, readings: np.ndarray) -> None:
        """Take the robot where it stands: integrators reset, the position and heading held,
        the walking inertia until the first tick says otherwise."""
        self.armed = True
        self.fc.set_inertia(self.walk_inertia)
        self._standing = None
        self._share_now = None
        if self.ws is not None:
            ws = self.ws
            self.fc.set_weight_support(ws.vehicle_share, ws.pos_p_z, ws.vel_p_z)
        self.fc.arm(readings)

    def disarm(self) -> None:
        self.armed = False

    def update(self, readings: np.ndarray, sp: Setpoint, *, stand: bool, pinned: bool):
        """The four ESC duties for the setpoint (``MOTORS_OFF`` disarmed).  ``stand``: the legs
        hold the zero posture; ``pinned``: the feet are on the ground and the legs still (the
        standing schedule: PX4's ground contact and the standing inertia)."""
        contact = pinned and self._stand_ground_contact
        sp.ground_contact = contact
        # the walking mode carries its share while the feet are at the ground, walking or
        # standing (as in the coupled env the policy learnt in).  A stand in the position hold
        # after walking in this mode leaves the legs' load to the slow vertical integrator and
        # the stop's 3 mm offset: the legs carried almost nothing (both feet down 42 % of the
        # default flight's last second, 1.7M-sample coupled policy, seed 2; now 100 %, 3.2 N).
        # In the air (legs still, feet off the ground), the hold.
        sp.weight_support = self.walk_weight_support and (pinned or not stand)
        if self._share_schedule is not None:
            v = sp.velocity_ned_mps
            self._carry_share(pinned, math.hypot(v[0], v[1]))
        if pinned is not self._standing:
            self._standing = pinned
            self.fc.set_inertia(self.stand_inertia if pinned else self.walk_inertia)
            if contact:
                self.fc.reset_ground_integrators()
        self.duties = self.fc.update(readings, sp) if self.armed else MOTORS_OFF
        return self.duties

    def _carry_share(self, pinned: bool, speed_mps: float) -> None:
        """The walking mode's share: ``stand_share`` while the legs stand on the ground, the
        walking one at the speed setpoint otherwise (``by_speed``), moving towards it at
        ``share_rate_per_s`` (a step in the collective rocks the robot off its feet); the
        flight's first tick takes its own."""
        key = (pinned, speed_mps)
        if key == self._share_key:
            goal = self._share_goal  # the setpoint held: the same goal (most ticks)
        else:
            standing, _ = self._share_schedule  # type: ignore[misc]
            goal = standing if pinned else self.ws.share_at(speed_mps)  # type: ignore[union-attr]
            self._share_key, self._share_goal = key, goal
        now = self._share_now
        if now == goal:
            return
        step = self._share_schedule[1]  # type: ignore[index]
        now = goal if now is None else now + min(max(goal - now, -step), step)
        self._share_now = now
        _, pos_p_z, vel_p_z = self.fc.weight_support
        self.fc.set_weight_support(now, pos_p_z, vel_p_z)
