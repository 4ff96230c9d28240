"""The built-in vehicle as a MAVLink system (sysid 1, compid 1, the autopilot): what a ground
station or an offboard API needs from it, answered as ArduCopter or PX4 answer.

Served: heartbeat; commands (COMMAND_LONG and COMMAND_INT, each acknowledged to its sender)
for arming with pre-arm checks, take-off, land, return, hold, mode changes, reposition,
mission start, message intervals and requests; SET_MODE; position and velocity setpoints
(SET_POSITION_TARGET_LOCAL_NED, and ArduPilot's guided MISSION_ITEM_INT with current 2);
attitude and thrust setpoints (SET_ATTITUDE_TARGET, in PX4's OFFBOARD and ArduCopter's GUIDED
and GUIDED_NOGPS, the thrust normalised by the hover-thrust parameter, MPC_THR_HOVER or
MOT_THST_HOVER, lost after ``failsafe.setpoint_timeout_s``); the
mission protocol (upload, download, clear, set current) for the mission type; the parameter
protocol over the autopilot's gains; TIMESYNC; telemetry streams at configured rates that
SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM change, among them the accelerometer
(HIGHRES_IMU: the mean specific force over the interval since the last one, stamped at its end
on the vehicle's clock, with the simulated part's noise) and ATTITUDE_QUATERNION.
Failsafes: ground-station heartbeat lost, setpoints lost, mocap lost.  MAVLink 2 signing with a key.

The vehicle runs on the twin's clock (:meth:`Vehicle.step`, once per physics step); what it
knows of the robot comes in as :class:`Telemetry`, what it wants as a
:class:`bridge.mavlink.guidance.Target`.  Nothing here imports the twin.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from aero.frames import euler_to_quat, geodetic_to_ned, ned_to_geodetic, quat_to_euler
from bridge.config import SitlConfig
from bridge.mavlink.guidance import MISSION_COMMANDS, Guidance, LandedState, MissionItem, Target
from bridge.mavlink.link import Link, TLog, mavutil
from bridge.mavlink.personality import PERSONALITIES, Behaviour

mavlink = mavutil.mavlink

_US = 1_000_000
# SET_POSITION_TARGET type_mask bits (MAVLink common: POSITION_TARGET_TYPEMASK)
_IGNORE_POS = 0b111
_IGNORE_VEL = 0b111000
_IGNORE_YAW = 1 << 10
# SET_ATTITUDE_TARGET type_mask bits (MAVLink common: ATTITUDE_TARGET_TYPEMASK): body roll,
# pitch and yaw rate 1, 2, 4; throttle 64; attitude 128
_ATT_IGNORE_THRUST = 1 << 6
_ATT_IGNORE_ATTITUDE = 1 << 7
# ArduCopter GUID_OPTIONS bit 3 (8): SET_ATTITUDE_TARGET's thrust is a thrust, not a climb rate
# (ArduCopter mode_guided.cpp, Option::SetAttitudeTarget_ThrustAsThrust)
_GUID_THRUST_AS_THRUST = 1 << 3
# the hover-thrust parameter each personality normalises SET_ATTITUDE_TARGET's thrust by
HOVER_THRUST_PARAM = {"px4": "MPC_THR_HOVER", "arducopter": "MOT_THST_HOVER"}
# HIGHRES_IMU fields_updated: the accelerometer (bits 0-2) and the gyro (bits 3-5)
_HIGHRES_ACC_GYRO = 0b111111
_FRAMES_LOCAL = (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_OFFSET_NED)
_FRAMES_BODY = (mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED)
_FRAMES_RELATIVE = (
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)
_FRAMES_AMSL = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)
# REQUEST_DATA_STREAM's groups (ArduPilot GCS_MAVLink's stream sets, MAVProxy asks for these)
_DATA_STREAMS = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT"),
    mavlink.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    mavlink.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    mavlink.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    mavlink.MAV_DATA_STREAM_EXTRA3: ("BATTERY_STATUS", "EXTENDED_SYS_STATE"),
    mavlink.MAV_DATA_STREAM_RAW_CONTROLLER: ("SERVO_OUTPUT_RAW",),
}
# SYS_STATUS sensors the vehicle has (simulated): gyro, accelerometer, the mocap as vision
# position, the motors' outputs, the battery, the attitude and position control
_SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_VISION_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
)
_CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)
_LEG_NAMES = ("hip_L", "knee_L", "hip_R", "knee_R")
_COMMAND_BEHAVIOURS = {
    mavlink.MAV_CMD_NAV_LAND: Behaviour.LAND,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: Behaviour.RTL,
    mavlink.MAV_CMD_NAV_LOITER_UNLIM: Behaviour.HOLD,
}


@dataclass
class Telemetry:
    """What the vehicle knows of the robot this step: the CG's state (NED about the start
    point, body FRD), the battery, the motors, the legs and the onboard estimate."""

    time_us: int = 0
    position_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rates_frd_radps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    battery_v: float = 0.0
    battery_a: float = 0.0
    battery_soc: float = 1.0
    battery_cells: int = 4
    motor_duties: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    throttle: float = 0.0
    servo_targets_rad: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    joint_angles_rad: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    v_forward_est_mps: float = 0.0
    v_forward_std_mps: float = 0.0
    estimator_ok: bool = True  # initialised, and a frame accepted lately (not stale)
    estimator_initialised: bool = True
    # the accelerometer over the last step: the mean specific force (body FRD, m/s^2), exact
    specific_force_frd_mps2: tuple[float, float, float] = (0.0, 0.0, -9.80665)


@dataclass
class Param:
    """One parameter the ground station sees: its value, and what applies a new one (returns
    the value taken, or None to refuse)."""

    value: float
    apply: Callable[[float], float | None] | None = None


@dataclass
class Counters:
    received: int = 0
    bad: int = 0  # bad CRC, truncated, bad or missing signature
    wrong_target: int = 0
    rejected_unsigned: int = 0
    commands: dict[str, int] = field(default_factory=dict)
    setpoint_latency_us: list[int] = field(default_factory=list)  # read to use
    setpoint_used_wall_s: list[float] = field(default_factory=list)  # perf_counter at use


class Vehicle:
    """The MAVLink side of the built-in vehicle.  ``params``: name -> :class:`Param`;
    ``home_ned_m``: the standing CG at the start (the floor, and home)."""

    def __init__(
        self,
        cfg: SitlConfig,
        params: dict[str, Param],
        *,
        dt_us: int,
        home_ned_m: tuple[float, float, float],
        tlog: Path | None,
        key: bytes | None = None,
        log: Callable[[str], None] = lambda _msg: None,
        weight_n: float | None = None,
        imu_noise: Callable[[int, tuple[float, float, float]], tuple[float, float, float]]
        | None = None,
    ):
        """``weight_n``: the vehicle's weight, which SET_ATTITUDE_TARGET's thrust at the
        hover-thrust parameter carries (None: attitude targets refused); ``imu_noise``: the
        accelerometer's part, turning (time us, exact mean specific force FRD) into what the
        part reads (None: exact)."""
        self.cfg = cfg
        self.weight_n = weight_n
        self.imu_noise = imu_noise
        self.pers = PERSONALITIES[cfg.personality]
        self.params = params
        self._param_names = list(params)
        self.dt_us = dt_us
        self.log = log
        self.home_ned = home_ned_m
        h = cfg.home
        self.home_geo = (h.latitude_deg, h.longitude_deg, h.altitude_amsl_m)
        self.guidance = Guidance(cfg.guidance, home_ned_m, dt_us * 1e-6)
        self.sysid, self.compid = cfg.links.system_id, cfg.links.component_id
        self.signed = key is not None
        self.links = [Link(u, self.sysid, self.compid, key) for u in cfg.links.urls]
        self.tlog = TLog(tlog) if tlog is not None else None
        self.counters = Counters()
        self.mode = self.pers.initial_mode
        self.armed = False
        self.failsafe: str | None = None
        self._poll_every = self._steps(cfg.links.poll_hz)
        self._hb_every = self._steps(cfg.links.heartbeat_hz)
        self._stream_every: dict[str, int] = {}
        for name, hz in cfg.links.streams_hz.items():
            self._set_interval(name, hz)
        self._step = 0
        self._tel = Telemetry()
        self._gcs_seen_us: int | None = None
        self._mocap_bad_us: int | None = None
        self._setpoint_us: int | None = None
        self._pending_setpoint_wall: float | None = None
        self._mission_upload: dict | None = None  # link, count, items
        self._last_reached = -1
        self.sent: dict[str, int] = {}
        # SET_ATTITUDE_TARGET: (roll, pitch, yaw NED, thrust N) and when it came (vehicle us)
        self._attitude: tuple[float, float, float, float] | None = None
        self._attitude_us = 0
        self.attitude_targets = 0
        self._refused_said: set[str] = set()
        # the accelerometer's sum since the last HIGHRES_IMU, and that message's time
        self._imu_sum = [0.0, 0.0, 0.0]
        self._imu_n = 0

    def _steps(self, hz: float) -> int:
        return max(1, round(_US / hz / self.dt_us)) if hz > 0 else 0

    def _set_interval(self, name: str, hz: float) -> None:
        self._stream_every[name] = self._steps(hz)

    # --- the loop ----------------------------------------------------------------------------
    def step(self, tel: Telemetry) -> Target:
        """One physics step: read the links when due, run the failsafes and the guidance,
        send what is due.  Returns the autopilot's target."""
        self._tel = tel
        k = self._step
        if k % self._poll_every == 0:
            self._poll()
        self._failsafes(tel.time_us)
        g = self.guidance
        target = g.update(tel.position_ned_m)
        self._attitude_target(tel, target)
        f = tel.specific_force_frd_mps2
        s = self._imu_sum
        s[0] += f[0]
        s[1] += f[1]
        s[2] += f[2]
        self._imu_n += 1
        if self._pending_setpoint_wall is not None:  # the first step that uses the setpoint
            now = time.perf_counter()
            self.counters.setpoint_latency_us.append(int((now - self._pending_setpoint_wall) * _US))
            self.counters.setpoint_used_wall_s.append(now)
            self._pending_setpoint_wall = None
        if self.armed and self.pers.modes[self.mode][1] is not g.behaviour:
            # the guidance moved on by itself (take-off done, RTL lands)
            self._show(g.behaviour)
            if g.behaviour is Behaviour.GUIDED:
                self._setpoint_us = tel.time_us
        if g.want_disarm and self.armed:
            self._disarm("landed")
        for seq in g.reached:
            self._broadcast(self._mav().mission_item_reached_encode(seq))
        g.reached.clear()
        if self.failsafe == "mocap":
            target.stand = True  # mocap lost: the legs stand (the vehicle holds, _failsafes)
        if self._hb_every and k % self._hb_every == 0:
            self._heartbeat()
        for name, every in self._stream_every.items():
            if every and k % every == 0:
                self._stream(name)
        self._step += 1
        return target

    def close(self) -> None:
        for link in self.links:
            link.close()
        if self.tlog is not None:
            self.tlog.close()

    # --- receiving ---------------------------------------------------------------------------
    def _poll(self) -> None:
        for link in self.links:
            try:
                msgs = link.recv()
            except Exception:  # noqa: BLE001 - a malformed frame must never stop the vehicle
                self.counters.bad += 1
                continue
            for msg in msgs:
                self._handle(link, msg)
            self.counters.rejected_unsigned = sum(lk.rejected_unsigned for lk in self.links)

    def _handle(self, link: Link, msg) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.counters.bad += 1
            return
        self.counters.received += 1
        if self.tlog is not None:
            self.tlog.write(msg.get_msgbuf())
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS:
                self._gcs_seen_us = self._tel.time_us
            return
        target_sys = getattr(msg, "target_system", None)
        if target_sys is not None and target_sys not in (0, self.sysid):
            self.counters.wrong_target += 1
            return
        target_comp = getattr(msg, "target_component", None)
        if target_comp is not None and target_comp not in (0, self.compid):
            if kind.startswith("COMMAND_"):
                self.counters.wrong_target += 1
                return
        handler = getattr(self, "_on_" + kind.lower(), None)
        if handler is not None:
            handler(link, msg)

    # --- commands ----------------------------------------------------------------------------
    def _ack(self, link: Link, msg, command: int, result: int) -> None:
        ack = link.mav.command_ack_encode(
            command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )
        self._send(link, ack)

    def _on_command_long(self, link: Link, msg) -> None:
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        self._command(link, msg, msg.command, p, None)

    def _on_command_int(self, link: Link, msg) -> None:
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        self._command(link, msg, msg.command, p, msg.frame)

    def _command(self, link: Link, msg, cmd: int, p, frame: int | None) -> None:
        name = mavlink.enums["MAV_CMD"][cmd].name if cmd in mavlink.enums["MAV_CMD"] else str(cmd)
        self.counters.commands[name] = self.counters.commands.get(name, 0) + 1
        result = self._run_command(link, cmd, p, frame)
        if result is not None:
            self._ack(link, msg, cmd, result)

    def _run_command(self, link: Link, cmd: int, p, frame: int | None) -> int | None:
        ok, denied = mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED
        g = self.guidance
        if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] >= 0.5:
                if self.armed:
                    return ok
                why = self._prearm()
                if why is not None:
                    self._statustext(f"PreArm: {why}", mavlink.MAV_SEVERITY_CRITICAL)
                    return denied
                self._arm()
                return ok
            if not self.armed:
                return ok
            forced = abs(p[1] - 21196) < 0.5  # MAVLink: param2 21196 forces the disarm
            if g.landed_state is not LandedState.ON_GROUND and not forced:
                self._statustext("Disarm refused: in the air", mavlink.MAV_SEVERITY_WARNING)
                return denied
            self._disarm("commanded")
            return ok
        if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
            if not self.armed:
                return denied
            alt = p[6]
            if self.pers.name == "px4" and not (math.isfinite(alt) and alt > 0):
                alt = self._param("MIS_TAKEOFF_ALT", g.cfg.takeoff_alt_m)
            elif self.pers.name == "px4":  # PX4 takes param7 as AMSL altitude
                alt = alt - self.home_geo[2]
            g.takeoff(alt, then_guided=self.pers.modes[self.mode][1] is Behaviour.GUIDED)
            self._show(Behaviour.TAKEOFF)
            return ok
        behaviour = _COMMAND_BEHAVIOURS.get(cmd)
        if behaviour is not None:  # land, return, hold
            self._behave(behaviour)
            return ok
        if cmd == mavlink.MAV_CMD_DO_SET_MODE:
            if self.pers.name == "px4":
                custom = (int(p[1]) << 16) | (int(p[2]) << 24)
            else:
                custom = int(p[1])
            return ok if self._set_mode(custom) else denied
        if cmd == mavlink.MAV_CMD_DO_REPOSITION:
            if frame is None or not self.armed:
                return denied
            ned = self._to_ned(frame, p[4], p[5], p[6], is_int=True)
            if ned is None:
                return mavlink.MAV_RESULT_UNSUPPORTED
            g.guided() if self.pers.name != "px4" else g.hold()
            g.set_speed(p[0])
            g.goto(ned, math.radians(p[3]) if math.isfinite(p[3]) else None)
            self._setpoint_us = self._tel.time_us
            self._show(Behaviour.GUIDED if self.pers.name != "px4" else Behaviour.HOLD)
            return ok
        if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            g.set_speed(p[1])
            return ok
        if cmd == mavlink.MAV_CMD_MISSION_START:
            if not self.armed or not g.start_mission(int(p[0])):
                return denied
            self._show(Behaviour.MISSION)
            return ok
        if cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            msg_name = self._message_name(int(p[0]))
            if msg_name is None or msg_name not in _STREAMABLE:
                return mavlink.MAV_RESULT_UNSUPPORTED
            us = p[1]
            default = self.cfg.links.streams_hz.get(msg_name, 0.0)
            hz = default if us == 0 else (0.0 if us < 0 else _US / us)
            self._set_interval(msg_name, hz)
            return ok
        if cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            msg_name = self._message_name(int(p[0]))
            if msg_name == "AUTOPILOT_VERSION":
                self._send(link, self._autopilot_version(link))
                return ok
            if msg_name in _STREAMABLE or msg_name == "HEARTBEAT":
                self._stream(msg_name) if msg_name != "HEARTBEAT" else self._heartbeat()
                return ok
            return mavlink.MAV_RESULT_UNSUPPORTED
        if cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._send(link, self._autopilot_version(link))
            return ok
        if cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
            self._stream("HOME_POSITION")
            return ok
        return mavlink.MAV_RESULT_UNSUPPORTED

    def _message_name(self, msg_id: int) -> str | None:
        cls = mavlink.mavlink_map.get(msg_id)
        return None if cls is None else cls.msgname

    def _param(self, name: str, default: float) -> float:
        p = self.params.get(name)
        return p.value if p is not None else default

    # --- modes, arming -----------------------------------------------------------------------
    def _on_set_mode(self, link: Link, msg) -> None:
        self._set_mode(msg.custom_mode)

    def _set_mode(self, custom: int) -> bool:
        name = self.pers.mode_name(custom)
        if name is None:
            return False
        behaviour = self.pers.modes[name][1]
        g = self.guidance
        if behaviour is Behaviour.MISSION:
            if self.armed and not g.start_mission(g.mission_seq):
                return False
        elif behaviour is Behaviour.GUIDED:
            g.guided()
            self._setpoint_us = self._tel.time_us
        elif behaviour is Behaviour.LAND:
            g.land()
        elif behaviour is Behaviour.RTL:
            g.rtl()
        elif behaviour is Behaviour.TAKEOFF:
            if not self.armed:
                return False
            g.takeoff(self._param("MIS_TAKEOFF_ALT", g.cfg.takeoff_alt_m))
        else:
            g.hold()
        if self.mode != name:
            self.log(f"mode {self.mode} -> {name}")
        self.mode = name
        self.failsafe = None
        return True

    def _show(self, behaviour: Behaviour) -> None:
        name = self.pers.shown[behaviour]
        if self.mode != name:
            self.log(f"mode {self.mode} -> {name}")
        self.mode = name

    def _prearm(self) -> str | None:
        tel, pre = self._tel, self.cfg.prearm
        if not tel.estimator_initialised or self._mocap_lost(tel.time_us):
            return "velocity estimator not healthy (mocap)"
        if tel.battery_soc < pre.min_battery_soc:
            return f"battery {tel.battery_soc:.0%} below {pre.min_battery_soc:.0%}"
        roll, pitch, _ = tel.euler_rad
        if max(abs(roll), abs(pitch)) > math.radians(pre.max_tilt_deg):
            return f"leaning more than {pre.max_tilt_deg:g} deg"
        return None

    def _arm(self) -> None:
        self.armed = True
        tel = self._tel
        self.guidance.arm(tel.position_ned_m, tel.euler_rad[2])
        # arming holds in a pilot mode, as both autopilots do without sticks
        behaviour = self.pers.modes[self.mode][1]
        if behaviour is Behaviour.GUIDED:
            self.guidance.guided()
            self._setpoint_us = tel.time_us
        self.log("armed")

    def _disarm(self, why: str) -> None:
        self.armed = False
        tel = self._tel
        self.guidance.disarm(tel.position_ned_m, tel.euler_rad[2])
        self.log(f"disarmed ({why})")

    # --- setpoints ---------------------------------------------------------------------------
    def _attitude_target(self, tel: Telemetry, target: Target) -> None:
        """A fresh attitude target replaces the position target, the reference kept where the
        vehicle is; one older than ``failsafe.setpoint_timeout_s`` (PX4 COM_OF_LOSS_T) is lost:
        the vehicle holds there."""
        att = self._attitude
        if att is not None and (not self.armed or not self._following()):
            att = self._attitude = None  # another mode, a failsafe, disarmed
        if att is None:
            target.attitude_rad, target.thrust_n = None, None
            return
        if (tel.time_us - self._attitude_us) / _US > self.cfg.failsafe.setpoint_timeout_s:
            self._attitude = None
            target.attitude_rad, target.thrust_n = None, None
            self._enter_failsafe(None, "attitude setpoints lost: holding", None)
            self.guidance.hold()
            self.guidance.behaviour = Behaviour.GUIDED  # the next setpoint resumes
            return
        self.guidance.follow_vehicle(tel.position_ned_m, tel.euler_rad[2])
        target.attitude_rad, target.thrust_n = att[:3], att[3]

    def _refuse(self, why: str) -> None:
        """Say once why attitude targets are ignored."""
        if why not in self._refused_said:
            self._refused_said.add(why)
            self._statustext(f"SET_ATTITUDE_TARGET ignored: {why}", mavlink.MAV_SEVERITY_WARNING)
            self.log(f"SET_ATTITUDE_TARGET ignored: {why}")

    def _on_set_attitude_target(self, link: Link, msg) -> None:
        # PX4 takes it in OFFBOARD, ArduCopter in GUIDED and GUIDED_NOGPS (both: the GUIDED
        # behaviour), armed; both need the attitude and the thrust (ArduCopter PR 2959)
        if not self.armed or not self._following():
            return
        mask = msg.type_mask
        if mask & (_ATT_IGNORE_THRUST | _ATT_IGNORE_ATTITUDE):
            self._refuse("attitude and thrust are both needed")
            return
        if self.pers.name == "arducopter" and not (
            int(self._param("GUID_OPTIONS", 0.0)) & _GUID_THRUST_AS_THRUST
        ):
            # ArduCopter reads the thrust as a climb rate then, which this vehicle does not fly
            self._refuse("GUID_OPTIONS bit 3 (thrust as thrust) is not set")
            return
        if self.weight_n is None:
            self._refuse("no thrust model")
            return
        q = tuple(float(v) for v in msg.q)
        norm = math.sqrt(sum(v * v for v in q))
        if not (math.isfinite(norm) and abs(norm - 1.0) < 1e-3 and math.isfinite(msg.thrust)):
            self._refuse("the quaternion is not a unit quaternion")
            return
        hover = self._param(HOVER_THRUST_PARAM[self.pers.name], 0.5)
        thrust = min(max(float(msg.thrust), 0.0), 1.0)
        roll, pitch, yaw = quat_to_euler(q)
        self._attitude = (roll, pitch, yaw, thrust / hover * self.weight_n)
        self._attitude_us = self._tel.time_us
        self.attitude_targets += 1
        self._setpoint_us = self._tel.time_us
        if self._pending_setpoint_wall is None:
            self._pending_setpoint_wall = time.perf_counter()

    def _following(self) -> bool:
        return self.guidance.behaviour is Behaviour.GUIDED

    def _on_set_position_target_local_ned(self, link: Link, msg) -> None:
        if not self.armed or not self._following():
            return
        tel, g = self._tel, self.guidance
        mask = msg.type_mask
        yaw = None if mask & _IGNORE_YAW else msg.yaw
        frame = msg.coordinate_frame
        if frame not in _FRAMES_LOCAL + _FRAMES_BODY:
            return
        body = frame in _FRAMES_BODY
        c, s = math.cos(tel.euler_rad[2]), math.sin(tel.euler_rad[2])
        if not mask & _IGNORE_POS:
            x, y, z = msg.x, msg.y, msg.z
            if body or frame == mavlink.MAV_FRAME_LOCAL_OFFSET_NED:
                if body:
                    x, y = c * x - s * y, s * x + c * y
                base = g.target.position_ned_m
                g.goto((base[0] + x, base[1] + y, base[2] + z), yaw)
            else:
                g.goto((self.home_ned[0] + x, self.home_ned[1] + y, self.home_ned[2] + z), yaw)
        elif not mask & _IGNORE_VEL:
            vx, vy, vz = msg.vx, msg.vy, msg.vz
            if body:
                vx, vy = c * vx - s * vy, s * vx + c * vy
            g.velocity((vx, vy, vz), yaw)
        else:
            return
        self._setpoint_us = tel.time_us
        self._pending_setpoint_wall = time.perf_counter()

    def _on_mission_item_int(self, link: Link, msg) -> None:
        if msg.current == 2:  # ArduPilot's guided target (MAVProxy `guided LAT LON ALT`)
            ned = self._to_ned(msg.frame, msg.x, msg.y, msg.z, is_int=True)
            if ned is not None and self.armed:
                self.guidance.guided()
                self.guidance.goto(ned)
                self._setpoint_us = self._tel.time_us
                self.mode = self.pers.shown[Behaviour.GUIDED]
            self._mission_ack(link, msg, mavlink.MAV_MISSION_ACCEPTED)
            return
        self._mission_item(link, msg, is_int=True)

    def _on_mission_item(self, link: Link, msg) -> None:
        self._mission_item(link, msg, is_int=False)

    def _to_ned(self, frame: int, x, y, z, *, is_int: bool) -> tuple[float, float, float] | None:
        """A position in a command's or a mission item's frame, as NED about the start point;
        NaN (or 0 lat/lon in an int frame) keeps the current value of that axis."""
        cur = self.guidance.target.position_ned_m
        if frame in _FRAMES_RELATIVE + _FRAMES_AMSL:
            lat = x * 1e-7 if is_int else x
            lon = y * 1e-7 if is_int else y
            if not math.isfinite(lat) or (is_int and x == 0 and y == 0):
                n, e = cur[0], cur[1]
            else:
                n, e, _ = geodetic_to_ned(lat, lon, 0.0, self.home_geo)
                n, e = n + self.home_ned[0], e + self.home_ned[1]
            if not math.isfinite(z):
                d = cur[2]
            elif frame in _FRAMES_RELATIVE:
                d = self.home_ned[2] - z
            else:
                d = self.home_ned[2] - (z - self.home_geo[2])
            return n, e, d
        if frame in _FRAMES_LOCAL:
            return (self.home_ned[0] + x, self.home_ned[1] + y, self.home_ned[2] + z)
        return None

    # --- the mission protocol ----------------------------------------------------------------
    def _mission_ack(self, link: Link, msg, result: int, mission_type: int = 0) -> None:
        ack = link.mav.mission_ack_encode(
            msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type
        )
        self._send(link, ack)

    def _on_mission_count(self, link: Link, msg) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype != mavlink.MAV_MISSION_TYPE_MISSION:
            # no fences or rally points on this vehicle: an empty one is accepted
            if msg.count == 0:
                self._mission_ack(link, msg, mavlink.MAV_MISSION_ACCEPTED, mtype)
            else:
                self._mission_ack(link, msg, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
            return
        self._mission_upload = {"link": link, "count": msg.count, "items": [], "src": msg}
        if msg.count == 0:
            self.guidance.mission = []
            self._mission_ack(link, msg, mavlink.MAV_MISSION_ACCEPTED)
            self._mission_upload = None
            return
        self._request_item(0)

    def _request_item(self, seq: int) -> None:
        up = self._mission_upload
        link, src = up["link"], up["src"]
        req = link.mav.mission_request_int_encode(
            src.get_srcSystem(), src.get_srcComponent(), seq, mavlink.MAV_MISSION_TYPE_MISSION
        )
        self._send(link, req)

    def _mission_item(self, link: Link, msg, *, is_int: bool) -> None:
        up = self._mission_upload
        if up is None or getattr(msg, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return
        items = up["items"]
        if msg.seq != len(items):  # a repeat or out of order: ask again for the one we need
            self._request_item(len(items))
            return
        if msg.command not in MISSION_COMMANDS:
            self._mission_ack(link, msg, mavlink.MAV_MISSION_UNSUPPORTED)
            self._mission_upload = None
            return
        if msg.command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            pos = (math.nan, math.nan, math.nan)
        else:
            pos = self._item_position(msg, is_int)
            if pos is None:
                self._mission_ack(link, msg, mavlink.MAV_MISSION_UNSUPPORTED_FRAME)
                self._mission_upload = None
                return
        hold = msg.param1 if msg.command == mavlink.MAV_CMD_NAV_WAYPOINT else 0.0
        items.append(MissionItem(msg.seq, msg.command, pos, hold, msg.param2))
        up.setdefault("raw", []).append(msg)
        if len(items) < up["count"]:
            self._request_item(len(items))
            return
        self.guidance.mission = items
        self._mission_raw = up["raw"]
        self.guidance.mission_seq = 0
        self._mission_ack(link, msg, mavlink.MAV_MISSION_ACCEPTED)
        self._mission_upload = None
        self.log(f"mission of {len(items)} items")

    def _item_position(self, msg, is_int: bool):
        x, y, z = msg.x, msg.y, msg.z
        if is_int or msg.frame in _FRAMES_LOCAL:
            return self._to_ned(msg.frame, x, y, z, is_int=is_int)
        return self._to_ned(msg.frame, x, y, z, is_int=False)

    def _on_mission_request_list(self, link: Link, msg) -> None:
        mtype = getattr(msg, "mission_type", 0)
        n = len(self.guidance.mission) if mtype == mavlink.MAV_MISSION_TYPE_MISSION else 0
        self._send(
            link,
            link.mav.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(), n, mtype),
        )

    def _on_mission_request_int(self, link: Link, msg) -> None:
        raw = getattr(self, "_mission_raw", [])
        if msg.seq >= len(raw):
            self._mission_ack(link, msg, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        r = raw[msg.seq]
        x, y = (r.x, r.y) if isinstance(r.x, int) else (int(r.x * 1e7), int(r.y * 1e7))
        item = link.mav.mission_item_int_encode(
            msg.get_srcSystem(), msg.get_srcComponent(), r.seq, r.frame, r.command,
            0, r.autocontinue, r.param1, r.param2, r.param3, r.param4, x, y, r.z,
            mavlink.MAV_MISSION_TYPE_MISSION,
        )  # fmt: skip
        self._send(link, item)

    _on_mission_request = _on_mission_request_int

    def _on_mission_clear_all(self, link: Link, msg) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype in (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_ALL):
            self.guidance.mission = []
            self._mission_raw = []
        self._mission_ack(link, msg, mavlink.MAV_MISSION_ACCEPTED, mtype)

    def _on_mission_set_current(self, link: Link, msg) -> None:
        g = self.guidance
        if 0 <= msg.seq < len(g.mission):
            g.mission_seq = msg.seq
            if g.behaviour is Behaviour.MISSION:
                g.start_mission(msg.seq)
        self._stream("MISSION_CURRENT")

    # --- parameters --------------------------------------------------------------------------
    def _param_value(self, link: Link, name: str) -> None:
        idx = self._param_names.index(name)
        msg = link.mav.param_value_encode(
            name.encode("ascii"),
            float(self.params[name].value),
            mavlink.MAV_PARAM_TYPE_REAL32,
            len(self._param_names),
            idx,
        )
        self._send(link, msg)

    def _on_param_request_list(self, link: Link, msg) -> None:
        for name in self._param_names:
            self._param_value(link, name)

    def _on_param_request_read(self, link: Link, msg) -> None:
        name = _param_id(msg.param_id)
        if msg.param_index >= 0 and msg.param_index < len(self._param_names):
            name = self._param_names[msg.param_index]
        if name in self.params:
            self._param_value(link, name)

    def _on_param_set(self, link: Link, msg) -> None:
        name = _param_id(msg.param_id)
        p = self.params.get(name)
        if p is None:
            return
        if p.apply is not None and math.isfinite(msg.param_value):
            taken = p.apply(float(msg.param_value))
            if taken is not None:
                p.value = taken
                self.log(f"param {name} = {taken:g}")
            else:
                self._statustext(f"{name}: {msg.param_value:g} refused", 4)
        # the value now, as both autopilots answer a PARAM_SET (taken or not)
        self._param_value(link, name)

    # --- other -------------------------------------------------------------------------------
    def _on_timesync(self, link: Link, msg) -> None:
        if msg.tc1 == 0:
            # the vehicle's own clock, as its stamps (time_boot_ms, HIGHRES_IMU's time_usec)
            self._send(link, link.mav.timesync_encode(self._tel.time_us * 1000, msg.ts1))

    def _on_request_data_stream(self, link: Link, msg) -> None:
        names = (
            [n for group in _DATA_STREAMS.values() for n in group]
            if msg.req_stream_id == mavlink.MAV_DATA_STREAM_ALL
            else _DATA_STREAMS.get(msg.req_stream_id, ())
        )
        for name in names:
            self._set_interval(name, msg.req_message_rate if msg.start_stop else 0.0)

    # --- failsafes ---------------------------------------------------------------------------
    def _failsafes(self, now_us: int) -> None:
        fs, g = self.cfg.failsafe, self.guidance
        # the estimator's health, tracked armed or not (the pre-arm check reads it)
        if self._tel.estimator_ok:
            self._mocap_bad_us = None
        elif self._mocap_bad_us is None:
            self._mocap_bad_us = now_us
        if not self.armed:
            self.failsafe = None
            return
        mocap_lost = self._mocap_lost(now_us)
        if self.failsafe == "mocap" and not mocap_lost:
            self.failsafe = None  # back: the vehicle holds until commanded again
        if self._gcs_seen_us is not None:
            silent = (now_us - self._gcs_seen_us) / _US
            if silent <= fs.gcs_timeout_s:
                if self.failsafe in ("gcs", "gcs-land"):
                    self.failsafe = None  # heard again: it holds (or lands) until commanded
            elif silent > fs.gcs_timeout_s + fs.gcs_land_after_s:
                if self.failsafe != "gcs-land":
                    self._enter_failsafe("gcs-land", "GCS lost: landing", Behaviour.LAND)
                return
            elif self.failsafe is None:
                self._enter_failsafe("gcs", "GCS heartbeat lost: holding", Behaviour.HOLD)
                return
        if mocap_lost and self.failsafe is None:
            self._enter_failsafe("mocap", "mocap lost: legs stand, holding", Behaviour.HOLD)
            return
        if self._following() and g.following_velocity and self._setpoint_us is not None:
            if (now_us - self._setpoint_us) / _US > fs.setpoint_timeout_s:
                self._enter_failsafe(None, "setpoints lost: holding", None)
                g.hold()
                g.behaviour = Behaviour.GUIDED  # still following: the next setpoint resumes
                self._setpoint_us = None

    def _mocap_lost(self, now_us: int) -> bool:
        """The estimator stale for longer than an occlusion the filter rides out."""
        bad = self._mocap_bad_us
        return bad is not None and (now_us - bad) / _US > self.cfg.failsafe.mocap_timeout_s

    def _enter_failsafe(self, kind: str | None, text: str, behaviour: Behaviour | None) -> None:
        """Say so, and do what the failsafe does (``behaviour``; ``kind`` the state it leaves
        until it clears)."""
        self.log(f"failsafe: {text}")
        self._statustext(f"Failsafe: {text}", mavlink.MAV_SEVERITY_CRITICAL)
        if behaviour is not None:
            self._behave(behaviour)
            self.failsafe = kind

    def _behave(self, behaviour: Behaviour) -> None:
        """Land, return or hold, and show the mode that does it."""
        g = self.guidance
        {Behaviour.LAND: g.land, Behaviour.RTL: g.rtl, Behaviour.HOLD: g.hold}[behaviour]()
        self._show(behaviour)

    # --- sending -----------------------------------------------------------------------------
    def _mav(self):
        return self.links[0].mav

    def _send(self, link: Link, msg) -> None:
        link.mav.send(msg)
        self._count(msg)
        if self.tlog is not None:
            self.tlog.write(msg.get_msgbuf())

    def _broadcast(self, msg) -> None:
        for link in self.links:
            link.mav.send(msg)
        self._count(msg)
        if self.tlog is not None:
            self.tlog.write(msg.get_msgbuf())

    def _count(self, msg) -> None:
        name = msg.get_type()
        self.sent[name] = self.sent.get(name, 0) + 1

    def _statustext(self, text: str, severity: int) -> None:
        self._broadcast(self._mav().statustext_encode(severity, text.encode("ascii")[:50]))

    def _base_mode(self) -> int:
        m = (
            mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
            | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
        )
        return m | mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else m

    def _heartbeat(self) -> None:
        status = (
            mavlink.MAV_STATE_CRITICAL
            if self.failsafe
            else (mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY)
        )
        hb = self._mav().heartbeat_encode(
            mavlink.MAV_TYPE_QUADROTOR,
            self.pers.autopilot,
            self._base_mode(),
            self.pers.modes[self.mode][0],
            status,
        )
        self._broadcast(hb)

    def _autopilot_version(self, link: Link):
        return link.mav.autopilot_version_encode(
            _CAPABILITIES,
            self.pers.flight_sw_version(),
            0,
            0,
            0,
            [0] * 8,
            [0] * 8,
            [0] * 8,
            0,
            0,
            0,
            [0] * 18,
        )

    def _stream(self, name: str) -> None:
        build = _STREAMABLE.get(name)
        if build is not None:
            msg = build(self, self._tel)
            if msg is not None:
                self._broadcast(msg)

    def _time_boot_ms(self, tel: Telemetry) -> int:
        return (tel.time_us // 1000) & 0xFFFFFFFF

    def _geo(self, tel: Telemetry):
        n, e, d = (tel.position_ned_m[k] - self.home_ned[k] for k in range(3))
        return ned_to_geodetic(n, e, d, self.home_geo)

    def _m_attitude(self, tel: Telemetry):
        r, p, y = tel.euler_rad
        pr, qr, rr = tel.rates_frd_radps
        return self._mav().attitude_encode(self._time_boot_ms(tel), r, p, y, pr, qr, rr)

    def _m_attitude_quaternion(self, tel: Telemetry):
        q = euler_to_quat(*tel.euler_rad)
        pr, qr, rr = tel.rates_frd_radps
        return self._mav().attitude_quaternion_encode(
            self._time_boot_ms(tel), *(float(v) for v in q), pr, qr, rr
        )

    def _m_highres_imu(self, tel: Telemetry):
        # the mean over the steps since the last one (an autopilot's integrated IMU, as PX4's
        # sensor_combined averages its samples over accelerometer_integral_dt), stamped at the
        # end of that interval on the vehicle's clock; the part's noise for that interval
        n = self._imu_n
        if n == 0:
            return None
        s = self._imu_sum
        mean = (s[0] / n, s[1] / n, s[2] / n)
        self._imu_sum, self._imu_n = [0.0, 0.0, 0.0], 0
        t_us = tel.time_us  # each step's reading is the tick before it: they end now
        if self.imu_noise is not None:
            mean = self.imu_noise(t_us, mean)
        pr, qr, rr = tel.rates_frd_radps
        return self._mav().highres_imu_encode(
            t_us, *mean, pr, qr, rr, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _HIGHRES_ACC_GYRO
        )

    def _m_local_position_ned(self, tel: Telemetry):
        n, e, d = (tel.position_ned_m[k] - self.home_ned[k] for k in range(3))
        vn, ve, vd = tel.velocity_ned_mps
        return self._mav().local_position_ned_encode(self._time_boot_ms(tel), n, e, d, vn, ve, vd)

    def _m_global_position_int(self, tel: Telemetry):
        lat, lon, alt = self._geo(tel)
        rel = self.home_ned[2] - tel.position_ned_m[2]
        vn, ve, vd = tel.velocity_ned_mps
        hdg = int(math.degrees(tel.euler_rad[2]) % 360.0 * 100)
        return self._mav().global_position_int_encode(
            self._time_boot_ms(tel), int(lat * 1e7), int(lon * 1e7), int(alt * 1000),
            int(rel * 1000), int(vn * 100), int(ve * 100), int(vd * 100), hdg,
        )  # fmt: skip

    def _m_gps_raw_int(self, tel: Telemetry):
        lat, lon, alt = self._geo(tel)
        vn, ve, vd = tel.velocity_ned_mps
        cog = int(math.degrees(math.atan2(ve, vn)) % 360.0 * 100)
        return self._mav().gps_raw_int_encode(
            tel.time_us, mavlink.GPS_FIX_TYPE_3D_FIX, int(lat * 1e7), int(lon * 1e7),
            int(alt * 1000), 100, 100, int(math.hypot(vn, ve) * 100), cog, 16,
        )  # fmt: skip

    def _m_home_position(self, tel: Telemetry):
        lat, lon, alt = self.home_geo
        return self._mav().home_position_encode(
            int(lat * 1e7), int(lon * 1e7), int(alt * 1000), 0.0, 0.0, 0.0,
            [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
        )  # fmt: skip

    def _m_extended_sys_state(self, tel: Telemetry):
        state = self.guidance.landed_state.value if self.armed else 1
        return self._mav().extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, state)

    def _m_sys_status(self, tel: Telemetry):
        health = (
            _SENSORS
            if tel.estimator_ok
            else _SENSORS & ~mavlink.MAV_SYS_STATUS_SENSOR_VISION_POSITION
        )
        return self._mav().sys_status_encode(
            _SENSORS, _SENSORS, health, 0, int(tel.battery_v * 1000), int(tel.battery_a * 100),
            int(tel.battery_soc * 100), 0, self.counters.bad & 0xFFFF, 0, 0, 0, 0,
        )  # fmt: skip

    def _m_battery_status(self, tel: Telemetry):
        cell_mv = int(tel.battery_v / tel.battery_cells * 1000)
        cells = [cell_mv] * tel.battery_cells + [65535] * (10 - tel.battery_cells)
        return self._mav().battery_status_encode(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 32767, cells,
            int(tel.battery_a * 100), -1, -1, int(tel.battery_soc * 100),
        )  # fmt: skip

    def _m_vfr_hud(self, tel: Telemetry):
        vn, ve, vd = tel.velocity_ned_mps
        speed = math.hypot(vn, ve)
        hdg = int(math.degrees(tel.euler_rad[2]) % 360.0)
        alt = self.home_geo[2] + self.home_ned[2] - tel.position_ned_m[2]
        return self._mav().vfr_hud_encode(speed, speed, hdg, int(tel.throttle * 100), alt, -vd)

    def _m_servo_output_raw(self, tel: Telemetry):
        lo, hi = self.cfg.servo_pwm_range_us
        motors = [int(lo + d * (hi - lo)) for d in tel.motor_duties]
        span = self.cfg.servo_range_rad
        legs = [
            int(max(lo, min(hi, (lo + hi) / 2 + a / span * (hi - lo) / 2)))
            for a in tel.servo_targets_rad
        ]
        out = (motors + legs + [0] * 8)[:16]
        return self._mav().servo_output_raw_encode(
            tel.time_us & 0xFFFFFFFF, 0, *out[:8], *out[8:16]
        )

    def _m_named_value_float(self, tel: Telemetry):
        # the legs' joint angles and the onboard estimate, one name per message, in turn
        k = self.sent.get("NAMED_VALUE_FLOAT", 0) % (len(_LEG_NAMES) + 2)
        if k < len(_LEG_NAMES):
            name, value = _LEG_NAMES[k], tel.joint_angles_rad[k]
        elif k == len(_LEG_NAMES):
            name, value = "v_fwd_est", tel.v_forward_est_mps
        else:
            name, value = "v_fwd_std", tel.v_forward_std_mps
        return self._mav().named_value_float_encode(
            self._time_boot_ms(tel), name.encode("ascii"), float(value)
        )

    def _m_mission_current(self, tel: Telemetry):
        g = self.guidance
        n = len(g.mission)
        if n == 0:
            state = mavlink.MISSION_STATE_NO_MISSION
        elif g.behaviour is Behaviour.MISSION:
            state = mavlink.MISSION_STATE_ACTIVE
        elif g.mission_done:
            state = mavlink.MISSION_STATE_COMPLETE
        else:
            state = mavlink.MISSION_STATE_NOT_STARTED
        return self._mav().mission_current_encode(g.mission_seq, n, state, 0)

    def _m_system_time(self, tel: Telemetry):
        return self._mav().system_time_encode(int(time.time() * 1e6), self._time_boot_ms(tel))


_STREAMABLE: dict[str, Callable[[Vehicle, Telemetry], object]] = {
    "ATTITUDE": Vehicle._m_attitude,
    "ATTITUDE_QUATERNION": Vehicle._m_attitude_quaternion,
    "HIGHRES_IMU": Vehicle._m_highres_imu,
    "LOCAL_POSITION_NED": Vehicle._m_local_position_ned,
    "GLOBAL_POSITION_INT": Vehicle._m_global_position_int,
    "GPS_RAW_INT": Vehicle._m_gps_raw_int,
    "HOME_POSITION": Vehicle._m_home_position,
    "EXTENDED_SYS_STATE": Vehicle._m_extended_sys_state,
    "SYS_STATUS": Vehicle._m_sys_status,
    "BATTERY_STATUS": Vehicle._m_battery_status,
    "VFR_HUD": Vehicle._m_vfr_hud,
    "SERVO_OUTPUT_RAW": Vehicle._m_servo_output_raw,
    "NAMED_VALUE_FLOAT": Vehicle._m_named_value_float,
    "MISSION_CURRENT": Vehicle._m_mission_current,
    "SYSTEM_TIME": Vehicle._m_system_time,
}


def _param_id(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\x00", 1)[0]
