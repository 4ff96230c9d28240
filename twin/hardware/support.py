"""Weight support from the robot's computer, for a stock autopilot that has no walking mode: the
twin's own walking mode (``twin.autopilot.Autopilot``: the vehicle's share of the weight at rest,
standing and by speed, moved at its rate; ``aero.controller``'s cascade with the height
spring-damper in place of the vertical integrator) run here on the mocap estimate and the
autopilot's attitude, and its attitude and collective thrust sent to the autopilot as
SET_ATTITUDE_TARGET (PX4 OFFBOARD, ArduCopter GUIDED / GUIDED_NOGPS with GUID_OPTIONS bit 3),
the thrust normalised by the autopilot's hover thrust (PX4 MPC_THR_HOVER, ArduCopter
MOT_THST_HOVER: the weight over it is full thrust).

The walking command is a scenario's reference (``twin.scenario``: speed, heading, height, legs
walking or standing), laid from where the robot stands when the support starts.
"""

from __future__ import annotations

import math

import numpy as np

from aero.frames import world_to_ned, yaw_ned_to_world, yaw_world_to_ned
from aero.readings import BATTERY_V, N_READINGS, Readings
from twin.autopilot import Autopilot
from twin.cosim.plant import Plant
from twin.settings import Setup


class WeightSupport:
    """The walking mode of ``setup``'s robot (``plant``: its model, for the mass, the inertia
    and the legs' hanging moment the cascade assumes), stepped every tick of the robot."""

    def __init__(self, setup: Setup, plant: Plant):
        self.dt_s = setup.dt_us * 1e-6
        self.autopilot = Autopilot(setup, plant, self.dt_s)
        self.fc = self.autopilot.fc
        self.weight_n = plant.weight_n()
        self.lever_m = plant.lever_m
        self.ref = setup.reference(self.dt_s)
        self.readings = np.zeros(N_READINGS)
        # the battery as the cascade's mixer reads it: the model's at the start (the mixer's
        # ceiling only, which the autopilot's own mixer replaces)
        self.readings[BATTERY_V] = plant.readings()[BATTERY_V]
        self.tick = 0
        self.started = False
        self._origin = np.zeros(3)
        self._yaw0 = 0.0

    def start(self, readings: np.ndarray) -> None:
        """Arm the cascade where the robot stands (``readings``: the CG's, NED): the
        reference from there, along its heading."""
        r = Readings(readings)
        self.autopilot.arm(readings)
        n, e, d = r.position_ned_m
        self._origin = np.array([n, -e, -d - self.lever_m])  # the hip, world
        self._yaw0 = yaw_ned_to_world(r.yaw_rad)
        self.tick = 0
        self.started = True

    def stop(self) -> None:
        self.started = False

    @property
    def ref_stand(self) -> bool:
        """Whether the reference has the legs stand now (before the start: yes)."""
        if not self.started:
            return True
        return bool(self.ref.stand[min(self.tick, self.ref.n - 1)])

    @property
    def ref_speed_mps(self) -> float:
        return float(self.ref.speed_mps[min(self.tick, self.ref.n - 1)]) if self.started else 0.0

    @property
    def done(self) -> bool:
        return self.started and self.tick >= self.ref.n

    @property
    def yaw_hold_ned(self) -> float:
        return self.fc.yaw_hold

    def update(self, readings: np.ndarray, *, stand: bool) -> tuple[tuple, float]:
        """One tick: the reference's setpoint, the walking mode on ``readings``; ``stand``:
        the legs stand (the reference's, or a failsafe's).  Returns the attitude (w, x, y, z;
        NED to body FRD) and the collective thrust (N)."""
        k = min(self.tick, self.ref.n - 1)
        ref = self.ref
        c, s = math.cos(self._yaw0), math.sin(self._yaw0)
        px, py, pz = ref.position_m[k]
        vx, vy, vz = ref.velocity_mps[k]
        hip = self._origin + np.array([c * px - s * py, s * px + c * py, 0.0])
        hip[2] = pz
        vel = np.array([c * vx - s * vy, s * vx + c * vy, vz])
        sp = self.autopilot.sp
        n, e, d = world_to_ned(hip)
        sp.position_ned_m = (float(n), float(e), float(d - self.lever_m))
        sp.velocity_ned_mps = tuple(world_to_ned(vel).tolist())
        sp.yaw_rad = yaw_world_to_ned(self._yaw0 + float(ref.yaw_rad[k]))
        self.autopilot.update(readings, sp, stand=stand, pinned=stand)
        self.tick += 1
        return self.fc.last_attitude_sp, self.fc.last_thrust_sp_n

    def normalised(self, thrust_n: float, hover_thrust: float) -> float:
        """The autopilot's normalised thrust: the weight at its hover thrust, linear."""
        return thrust_n / self.weight_n * hover_thrust
