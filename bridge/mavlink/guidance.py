"""The built-in vehicle's guidance: what the modes do with the commands a ground station sends,
as a smooth reference (position, velocity, heading) for the autopilot's position loop.

The reference moves at the configured speeds and accelerations, as PX4's and ArduCopter's
trajectory generators shape a setpoint before their position controllers; the robot's legs
see a body that starts and stops gently.  Heights are the CG's in NED about home; the *floor*
is the height the robot stands at (its feet on the ground at the ride height): the reference
never goes below it, so that a descent ends standing and a horizontal command at the floor
walks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

from bridge.config import GuidanceConfig
from bridge.mavlink.personality import Behaviour

_FLOOR_TOL_M = 1e-6  # the reference this close to the floor is on it (rounding)
# gain of the final approach to a goal (1/s): inside v = g d the reference slows exponentially,
# where sqrt(2 a d) alone would hunt about the goal at a dt per step
_APPROACH_GAIN = 2.0


class LandedState(Enum):
    """MAVLink's MAV_LANDED_STATE, as EXTENDED_SYS_STATE reports it."""

    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


@dataclass
class Target:
    """The autopilot's setpoint for this step (NED, CG), and what the legs and the autopilot
    are told: ``stand`` holds the legs in the zero posture, ``ground`` that the feet are on
    the ground (standing still at the floor).  ``attitude_rad`` (roll, pitch, yaw, NED) and
    ``thrust_n``: an attitude and collective thrust from outside (SET_ATTITUDE_TARGET) that
    replace the position target while they are fresh; None otherwise."""

    position_ned_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    velocity_ned_mps: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    yaw_rad: float = 0.0
    stand: bool = True
    ground: bool = True
    attitude_rad: tuple[float, float, float] | None = None
    thrust_n: float | None = None


@dataclass
class MissionItem:
    """One mission item, already in the local frame: a position (NED about home, NaN where
    the item keeps the current one), the MAV_CMD and its hold time."""

    seq: int
    command: int
    position_ned_m: tuple[float, float, float]
    hold_s: float = 0.0
    speed_mps: float = math.nan  # DO_CHANGE_SPEED


class Guidance:
    """The modes' behaviour on one clock (call :meth:`update` every physics step)."""

    def __init__(self, cfg: GuidanceConfig, home_ned_m: tuple[float, float, float], dt_s: float):
        self.cfg = cfg
        self.dt_s = dt_s
        self.home = tuple(home_ned_m)
        self.floor_d = home_ned_m[2]  # the standing CG's depth: the lowest the reference goes
        self.target = Target(list(home_ned_m), [0.0, 0.0, 0.0], 0.0, True, True)
        self.behaviour = Behaviour.HOLD
        self.armed = False
        self.landed_state = LandedState.ON_GROUND
        self._goal: tuple[float, float, float] | None = None  # position goal (NED)
        self._vel_cmd: tuple[float, float, float] | None = None  # velocity command (NED)
        self._speed_xy = cfg.speed_xy_mps
        self._landing = False
        self._then_guided = False
        self._landed_s = 0.0
        self.mission: list[MissionItem] = []
        self.mission_seq = 0
        self._hold_left_s = 0.0
        self.mission_done = False
        self.reached: list[int] = []  # mission items reached since last read (MISSION_ITEM_REACHED)
        self.want_disarm = False

    # --- what the vehicle is told ------------------------------------------------------------
    def arm(self, position_ned_m, yaw_rad: float) -> None:
        """Armed where it stands: hold there, landed."""
        self.armed = True
        self.want_disarm = False
        self._reset_to(position_ned_m, yaw_rad)
        self.landed_state = LandedState.ON_GROUND

    def disarm(self, position_ned_m, yaw_rad: float) -> None:
        self.armed = False
        self.want_disarm = False
        self._reset_to(position_ned_m, yaw_rad)
        self.landed_state = LandedState.ON_GROUND

    def follow_vehicle(self, position_ned_m, yaw_rad: float) -> None:
        """The reference where the vehicle is, still following setpoints: while an attitude
        target flies it, so that a hold after it stops where the vehicle was."""
        self._reset_to(position_ned_m, yaw_rad)
        self.behaviour = Behaviour.GUIDED

    def _reset_to(self, position_ned_m, yaw_rad: float) -> None:
        t = self.target
        t.position_ned_m[:] = [float(v) for v in position_ned_m]
        t.position_ned_m[2] = min(t.position_ned_m[2], self.floor_d)
        t.velocity_ned_mps[:] = [0.0, 0.0, 0.0]
        t.yaw_rad = float(yaw_rad)
        self._goal, self._vel_cmd = None, None
        self._landing = False
        self.behaviour = Behaviour.HOLD

    def hold(self) -> None:
        """Stop where the reference is (with the configured deceleration) and stay."""
        self.behaviour = Behaviour.HOLD
        self._vel_cmd = (0.0, 0.0, 0.0)
        self._goal = None
        self._landing = False

    def takeoff(self, altitude_m: float, *, then_guided: bool = False) -> None:
        """Climb to ``altitude_m`` above the floor over the current position; then hold, or
        follow setpoints (``then_guided``, ArduCopter's take-off in GUIDED)."""
        self._then_guided = then_guided
        alt = altitude_m if math.isfinite(altitude_m) and altitude_m > 0 else self.cfg.takeoff_alt_m
        n, e, _ = self.target.position_ned_m
        self.behaviour = Behaviour.TAKEOFF
        self._goal = (n, e, self.floor_d - alt)
        self._vel_cmd = None
        self._landing = False
        self.landed_state = LandedState.TAKEOFF

    def land(self) -> None:
        self.behaviour = Behaviour.LAND
        n, e, _ = self.target.position_ned_m
        self._goal = (n, e, self.floor_d)
        self._vel_cmd = None
        self._landing = True
        self._landed_s = 0.0
        if self.landed_state is not LandedState.ON_GROUND:
            self.landed_state = LandedState.LANDING

    def rtl(self) -> None:
        """Back over home at the return altitude (or higher if above it), then land."""
        self.behaviour = Behaviour.RTL
        d = min(self.target.position_ned_m[2], self.floor_d - self.cfg.rtl_alt_m)
        self._goal = (self.home[0], self.home[1], d)
        self._vel_cmd = None
        self._landing = False

    def guided(self) -> None:
        """Setpoints from outside from now on; until the first, hold."""
        self.behaviour = Behaviour.GUIDED
        self._vel_cmd = (0.0, 0.0, 0.0)
        self._goal = None
        self._landing = False

    def goto(self, position_ned_m, yaw_rad: float | None = None) -> None:
        """A position setpoint (GUIDED/OFFBOARD, DO_REPOSITION); NaN keeps that axis."""
        cur = self.target.position_ned_m
        self._goal = _keep_nan(position_ned_m, cur)
        self._vel_cmd = None
        if yaw_rad is not None and math.isfinite(yaw_rad):
            self.target.yaw_rad = yaw_rad
        self._leave_ground()

    def velocity(self, velocity_ned_mps, yaw_rad: float | None = None) -> None:
        """A velocity setpoint (GUIDED/OFFBOARD): the reference follows it, within the limits."""
        self._vel_cmd = tuple(float(v) if math.isfinite(v) else 0.0 for v in velocity_ned_mps)
        self._goal = None
        if yaw_rad is not None and math.isfinite(yaw_rad):
            self.target.yaw_rad = yaw_rad
        self._leave_ground()

    @property
    def following_velocity(self) -> bool:
        """Flying a velocity command (which a lost link must not leave running)."""
        return self._vel_cmd is not None and any(v != 0.0 for v in self._vel_cmd)

    def _leave_ground(self) -> None:
        self._landing = False

    def start_mission(self, seq: int = 0) -> bool:
        if not self.mission:
            return False
        self.behaviour = Behaviour.MISSION
        self.mission_done = False
        self.mission_seq = max(0, min(seq, len(self.mission) - 1))
        self._start_item()
        return True

    def set_speed(self, speed_mps: float) -> None:
        if math.isfinite(speed_mps) and speed_mps > 0:
            self._speed_xy = min(speed_mps, self.cfg.max_speed_xy_mps)

    # --- the reference -----------------------------------------------------------------------
    def altitude_m(self, d: float) -> float:
        """Height above the floor of a NED depth."""
        return self.floor_d - d

    def update(self, position_ned_m) -> Target:
        """One step: the reference moves toward the goal or at the commanded velocity; the
        mode's events (take-off done, touch-down, a waypoint reached) happen here.
        ``position_ned_m`` is where the vehicle is (the land detector's)."""
        t, cfg, dt = self.target, self.cfg, self.dt_s
        if not self.armed:
            t.stand, t.ground = True, True
            return t
        pos, vel = t.position_ned_m, t.velocity_ned_mps
        if self._goal is not None:
            want = self._toward(self._goal)
        else:
            want = self._vel_cmd or (0.0, 0.0, 0.0)
            want = self._limit(want)
        # slew the reference velocity at the configured accelerations
        for k, a in ((0, cfg.accel_xy_mps2), (1, cfg.accel_xy_mps2), (2, cfg.accel_z_mps2)):
            dv = want[k] - vel[k]
            step = a * dt
            vel[k] += max(-step, min(step, dv))
            pos[k] += vel[k] * dt
        if pos[2] >= self.floor_d:  # the floor: a descent ends there, standing
            pos[2] = self.floor_d
            vel[2] = min(vel[2], 0.0)
        # the legs walk when the reference moves at the floor, and stand still there (the
        # autopilot told of the ground); in the air they hold the zero posture
        at_floor = pos[2] >= self.floor_d - _FLOOR_TOL_M
        still = (
            math.hypot(vel[0], vel[1]) < cfg.arrived_speed_mps
            and abs(want[2]) < cfg.arrived_speed_mps
        )
        t.stand = not (at_floor and not still)
        t.ground = at_floor and still
        altitude = self.altitude_m(float(position_ned_m[2]))
        feet_down = at_floor and altitude < cfg.walk_band_m
        self._events(feet_down, still)
        return t

    def _events(self, feet_down: bool, still: bool) -> None:
        cfg, dt = self.cfg, self.dt_s
        if self._landing:  # the land detector: the feet down and the reference still
            self._landed_s = self._landed_s + dt if feet_down and still else 0.0
            if self._landed_s >= cfg.land_detect_s:
                self.landed_state = LandedState.ON_GROUND
                if self._landed_s >= cfg.land_detect_s + cfg.disarm_after_land_s:
                    self.want_disarm = True
        b = self.behaviour
        if b is Behaviour.TAKEOFF and self._goal is not None and self._arrived(self._goal):
            self.landed_state = LandedState.IN_AIR
            self.guided() if self._then_guided else self.hold()
        elif b is Behaviour.RTL and self._goal is not None and self._arrived(self._goal):
            self.land()
        elif b is Behaviour.MISSION:
            self._mission_step()
        if not self._landing and self.landed_state is not LandedState.TAKEOFF:
            # standing still at the floor is on the ground; walking or flying is in the air
            on = feet_down and still
            self.landed_state = LandedState.ON_GROUND if on else LandedState.IN_AIR

    def _toward(self, goal) -> tuple[float, float, float]:
        """The velocity that brings the reference to ``goal`` and stops it there, within the
        speeds and the deceleration (v = sqrt(2 a d), PX4's and ArduCopter's shape)."""
        cfg = self.cfg
        pos = self.target.position_ned_m
        dn, de, dd = goal[0] - pos[0], goal[1] - pos[1], goal[2] - pos[2]
        dist = math.hypot(dn, de)
        v_xy = min(self._speed_xy, math.sqrt(2.0 * cfg.accel_xy_mps2 * dist), _APPROACH_GAIN * dist)
        vz_max = cfg.descent_mps if dd > 0 else cfg.climb_mps
        if self._landing and dd > 0:
            # down at the landing speed until the floor stops it, as ArduCopter's LAND_SPEED
            # until touch-down: the legs take the last of it
            v_z = cfg.land_mps
        else:
            v_z = min(vz_max, math.sqrt(2.0 * cfg.accel_z_mps2 * abs(dd)), _APPROACH_GAIN * abs(dd))
        return (
            v_xy * dn / dist if dist > 0 else 0.0,
            v_xy * de / dist if dist > 0 else 0.0,
            math.copysign(v_z, dd),
        )

    def _limit(self, v) -> tuple[float, float, float]:
        cfg = self.cfg
        vn, ve, vd = v
        s = math.hypot(vn, ve)
        if s > cfg.max_speed_xy_mps:
            vn, ve = vn * cfg.max_speed_xy_mps / s, ve * cfg.max_speed_xy_mps / s
        return vn, ve, max(-cfg.climb_mps, min(cfg.descent_mps, vd))

    def _arrived(self, goal) -> bool:
        pos, vel = self.target.position_ned_m, self.target.velocity_ned_mps
        err = math.dist(pos, goal)
        return err < self.cfg.acceptance_radius_m and math.hypot(*vel) < self.cfg.arrived_speed_mps

    # --- missions ----------------------------------------------------------------------------
    def _start_item(self) -> None:
        item = self.mission[self.mission_seq]
        cmd = item.command
        self._hold_left_s = item.hold_s
        if cmd == _NAV_TAKEOFF:
            alt = self.altitude_m(item.position_ned_m[2])
            self.takeoff(alt)
            self.behaviour = Behaviour.MISSION
        elif cmd == _NAV_LAND:
            self.land()
            self.behaviour = Behaviour.MISSION
        elif cmd == _NAV_RTL:
            self.rtl()
            self.behaviour = Behaviour.MISSION
        elif cmd == _DO_CHANGE_SPEED:
            self.set_speed(item.speed_mps)
        else:  # a waypoint
            cur = self.target.position_ned_m
            self._goal = _keep_nan(item.position_ned_m, cur)
            self._vel_cmd = None

    def _mission_step(self) -> None:
        item = self.mission[self.mission_seq]
        if item.command == _DO_CHANGE_SPEED:
            done = True
        elif item.command == _NAV_LAND:
            done = self.landed_state is LandedState.ON_GROUND and self._landing
        elif item.command == _NAV_TAKEOFF:
            done = self._goal is not None and self._arrived(self._goal)
            if done:
                self.landed_state = LandedState.IN_AIR
        else:
            done = self._goal is not None and self._arrived(self._goal)
            if done:
                self._hold_left_s -= self.dt_s
                done = self._hold_left_s <= 0.0
        if not done:
            return
        self.reached.append(item.seq)
        if self.mission_seq + 1 < len(self.mission):
            self.mission_seq += 1
            self._start_item()
            return
        # the last item done: hold there; a mission that ends with a landing disarms
        landed = item.command == _NAV_LAND
        self.mission_done = True
        self.hold()
        self.want_disarm = landed


def _keep_nan(new, current) -> tuple[float, float, float]:
    """``new``, with ``current``'s value on each axis where ``new`` is NaN."""
    return tuple(float(p) if math.isfinite(p) else c for p, c in zip(new, current, strict=True))


# MAV_CMD numbers (MAVLink common.xml); kept here so that guidance imports no MAVLink code
_NAV_WAYPOINT = 16
_NAV_RTL = 20
_NAV_LAND = 21
_NAV_TAKEOFF = 22
_DO_CHANGE_SPEED = 178
MISSION_COMMANDS = (_NAV_WAYPOINT, _NAV_RTL, _NAV_LAND, _NAV_TAKEOFF, _DO_CHANGE_SPEED)
