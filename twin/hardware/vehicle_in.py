"""The autopilot's MAVLink link (a pymavlink connection string: ``udpin:0.0.0.0:14550``,
``tcp:HOST:5760``, ``/dev/ttyACM0,921600``): what the real autopilot knows in (HEARTBEAT,
ATTITUDE, HIGHRES_IMU or SCALED_IMU, LOCAL_POSITION_NED), the mocap out as external vision.

External vision: VISION_POSITION_ESTIMATE, position and attitude in the local NED frame, which
both autopilots take (ArduPilot EKF3 ExternalNav with VISO_TYPE 1, EK3_SRC1_POSXY/POSZ/YAW 6;
PX4 EKF2 external vision, EKF2_EV_CTRL, frame NED), with the pose's covariance from the mocap
noise (upper triangle of the 6x6 x, y, z, roll, pitch, yaw matrix, row-major, 21 values).

The accelerometer: HIGHRES_IMU (PX4; m/s^2 FRD) or SCALED_IMU (ArduPilot; milli-g), each the
mean over the interval since the one before, stamped on the autopilot's clock (``time_usec``,
``time_boot_ms``) and moved onto the bridge's by TIMESYNC (the autopilot's clock at the middle
of a round trip; until one is answered, the least delay seen between a stamp and its receipt),
with the attitude of ATTITUDE_QUATERNION (or ATTITUDE): the estimator takes each over its true
interval, a late one in its place (``twin.onboard.estimator``).

Weight support from here (``twin.hardware.support``): SET_ATTITUDE_TARGET, the attitude
(NED to body FRD) and the collective thrust normalised by the autopilot's hover thrust (read
from its parameter, PX4 MPC_THR_HOVER or ArduCopter MOT_THST_HOVER), the body rates ignored.

The kill command: COMMAND_LONG MAV_CMD_DO_FLIGHTTERMINATION (param1 1) addressed to the bridge
(its system and component, or broadcast 0), from any system (a ground station's, routed by the
autopilot, keeps the station's system id): the legs' servo output stops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aero.frames import (
    euler_to_quat,
    frd_to_flu,
    quat_ned_to_world,
    quat_to_euler,
    quat_world_to_ned,
    world_to_ned,
)
from bridge.config import VehicleLinkConfig
from bridge.mavlink.link import Link, mavutil
from bridge.mavlink.vehicle import HOVER_THRUST_PARAM
from twin.errors import InputError
from twin.hardware.mocap_in import Pose
from twin.onboard.imu import ImuSample

mavlink = mavutil.mavlink
_G = 9.80665  # m/s^2 per g (SCALED_IMU's accelerometer is in milli-g)
# upper-triangle indices of the diagonal of a 6x6 row-major covariance (MAVLink's 21 values)
_DIAG = (0, 6, 11, 15, 18, 20)
# SET_ATTITUDE_TARGET type_mask: the three body rates ignored (ATTITUDE_TARGET_TYPEMASK 1, 2, 4)
_IGNORE_RATES = 0b111
_TIMESYNC_EVERY_US = 1_000_000  # choice: as the heartbeat
_US = 1_000_000


def vision_covariance(position_std_m: float, angle_std_rad: float) -> list[float]:
    cov = [0.0] * 21
    for k, i in enumerate(_DIAG):
        cov[i] = (position_std_m if k < 3 else angle_std_rad) ** 2
    return cov


def open_url(url: str) -> tuple[str, int | None]:
    """``DEVICE,BAUD`` (MAVProxy's form for serial) into pymavlink's device and baud."""
    if "," in url and not url.startswith(("udp", "tcp")):
        dev, baud = url.rsplit(",", 1)
        if not baud.isdigit():
            raise InputError(f"--vehicle: {url}: the baud after ',' is not a number")
        return dev, int(baud)
    return url, None


@dataclass
class VehicleState:
    """What came from the autopilot; times on the bridge's clock (us)."""

    last_seen_us: int | None = None
    heartbeat_us: int | None = None
    armed: bool = False
    euler_rad: tuple[float, float, float] | None = None  # roll, pitch, yaw (NED / FRD)
    position_ned_m: tuple[float, float, float] | None = None
    start_down_m: float | None = None  # the first LOCAL_POSITION_NED z: standing
    imu: list[ImuSample] = field(default_factory=list)  # readings since the last take
    received: dict[str, int] = field(default_factory=dict)
    killed: bool = False
    custom_mode: int | None = None
    autopilot: int | None = None  # HEARTBEAT's MAV_AUTOPILOT
    rates_frd_radps: tuple[float, float, float] | None = None  # ATTITUDE's
    quat_ned: tuple[float, float, float, float] | None = None  # ATTITUDE_QUATERNION's
    attitude_us: int | None = None  # when ATTITUDE (or its quaternion) last came
    imu_us: int | None = None  # when an accelerometer reading last came
    hover_thrust: float | None = None  # the autopilot's hover-thrust parameter, once read
    imu_late: int = 0  # readings not newer than the newest (a reordered link)

    def height_above_start_m(self) -> float | None:
        if self.position_ned_m is None or self.start_down_m is None:
            return None
        return self.start_down_m - self.position_ned_m[2]


class VehicleLink:
    def __init__(
        self,
        url: str,
        cfg: VehicleLinkConfig,
        *,
        position_std_m: float,
        angle_std_rad: float,
        key: bytes | None = None,
    ):
        self.cfg = cfg
        dev, baud = open_url(url)
        try:
            self.link = Link(
                dev, cfg.bridge_system_id, cfg.bridge_component_id, key, baud=baud or 115200
            )
        except (OSError, ValueError) as exc:
            raise InputError(f"--vehicle: {url}: {exc}") from None
        self.url = url
        self.mav = self.link.mav
        self.state = VehicleState()
        self.cov = vision_covariance(position_std_m, angle_std_rad)
        self.vision_sent = 0
        self.attitude_sent = 0
        self.bad = 0
        self._requested_us: dict[str, int] = {}
        self._count_at: dict[str, int] = {}
        # the autopilot's clock minus the bridge's (us), and how it was found
        self.clock_offset_us: float | None = None
        self.clock_source = ""
        self._timesync_us: int | None = None
        self._imu_end_us: int | None = None  # the newest reading's stamp (autopilot's clock)
        self._param_asked_us: int | None = None

    # --- in -------------------------------------------------------------------------------
    def poll(self, now_us: int) -> None:
        try:
            msgs = self.link.recv()
        except Exception:  # noqa: BLE001 - a malformed frame must never stop the legs' loop
            self.bad += 1
            return
        st = self.state
        for m in msgs:
            kind = m.get_type()
            if kind == "BAD_DATA":
                self.bad += 1
                continue
            if kind == "TIMESYNC":
                self._on_timesync(m, now_us)
                continue
            if kind == "COMMAND_LONG":
                # from any system: the autopilot routes a ground station's command unchanged
                st.received[kind] = st.received.get(kind, 0) + 1
                self._on_command(m)
                continue
            if m.get_srcSystem() != self.cfg.system_id:
                continue
            st.received[kind] = st.received.get(kind, 0) + 1
            if m.get_srcComponent() != mavlink.MAV_COMP_ID_AUTOPILOT1:
                continue
            st.last_seen_us = now_us
            if kind == "HEARTBEAT":
                st.heartbeat_us = now_us
                st.armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                st.custom_mode, st.autopilot = m.custom_mode, m.autopilot
            elif kind == "ATTITUDE":
                st.euler_rad = (m.roll, m.pitch, m.yaw)
                st.rates_frd_radps = (m.rollspeed, m.pitchspeed, m.yawspeed)
                st.attitude_us = now_us
                self._on_stamp(m.time_boot_ms * 1000, now_us)
            elif kind == "ATTITUDE_QUATERNION":
                st.quat_ned = (m.q1, m.q2, m.q3, m.q4)
                st.rates_frd_radps = (m.rollspeed, m.pitchspeed, m.yawspeed)
                st.attitude_us = now_us
            elif kind == "LOCAL_POSITION_NED":
                st.position_ned_m = (m.x, m.y, m.z)
                if st.start_down_m is None:
                    st.start_down_m = m.z
            elif kind == "HIGHRES_IMU":
                self._imu(now_us, m.time_usec, (m.xacc, m.yacc, m.zacc))
            elif kind == "SCALED_IMU" and not st.received.get("HIGHRES_IMU"):
                scale = _G / 1000.0
                acc = (m.xacc * scale, m.yacc * scale, m.zacc * scale)
                self._imu(now_us, m.time_boot_ms * 1000, acc)
            elif kind == "PARAM_VALUE":
                name = m.param_id if isinstance(m.param_id, str) else m.param_id.decode()
                if name.split("\x00", 1)[0] in HOVER_THRUST_PARAM.values():
                    if 0.0 < m.param_value < 1.0:
                        st.hover_thrust = float(m.param_value)

    # --- the autopilot's clock --------------------------------------------------------------
    def _on_timesync(self, m, now_us: int) -> None:
        """The autopilot's answer to our TIMESYNC: its clock (tc1, ns) at the middle of the
        round trip that began at ts1 (our clock, ns)."""
        if m.tc1 == 0 or self._timesync_us is None or m.ts1 != self._timesync_us * 1000:
            return
        sent = m.ts1 // 1000
        self.clock_offset_us = m.tc1 / 1000.0 - (sent + now_us) / 2.0
        self.clock_source = "TIMESYNC"

    def _on_stamp(self, stamp_us: int, now_us: int) -> None:
        """Until TIMESYNC answers: the offset of the least delay seen (a stamp cannot arrive
        before it was made)."""
        if self.clock_source == "TIMESYNC":
            return
        d = stamp_us - now_us
        if self.clock_offset_us is None or d > self.clock_offset_us:
            self.clock_offset_us = float(d)
            self.clock_source = "receipt"

    def to_bridge_us(self, stamp_us: int) -> int:
        """A stamp on the autopilot's clock on the bridge's."""
        assert self.clock_offset_us is not None
        return round(stamp_us - self.clock_offset_us)

    def _imu(self, now_us: int, stamp_us: int, acc_frd: tuple[float, float, float]) -> None:
        st = self.state
        st.imu_us = now_us
        self._on_stamp(stamp_us, now_us)
        if st.quat_ned is not None:
            q_ned = st.quat_ned
        elif st.euler_rad is not None:
            q_ned = euler_to_quat(*st.euler_rad)
        else:
            return  # the attitude first: the estimator turns the force into the world with it
        nominal = round(_US / self.cfg.request_hz.get("HIGHRES_IMU", 100.0))
        last = self._imu_end_us
        if last is not None and stamp_us <= last:
            st.imu_late += 1  # reordered: its interval is the asked one, the estimator places it
            interval = nominal
        else:
            interval = stamp_us - last if last is not None else nominal
            # a reading lost on the way: the next covers its own interval, not the gap's
            interval = min(interval, nominal) if interval > 1.5 * nominal else interval
            self._imu_end_us = stamp_us
        q = np.array(quat_ned_to_world(q_ned))
        t = self.to_bridge_us(stamp_us)
        st.imu.append(ImuSample(t, frd_to_flu(acc_frd), q, max(interval, 1), now_us))

    def _on_command(self, m) -> None:
        cfg = self.cfg
        if m.target_system not in (0, cfg.bridge_system_id):
            return
        if m.target_component not in (0, cfg.bridge_component_id):
            return
        if m.command == mavlink.MAV_CMD_DO_FLIGHTTERMINATION and m.param1 >= 0.5:
            self.state.killed = True
            result = mavlink.MAV_RESULT_ACCEPTED
        else:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        self.mav.command_ack_send(m.command, result, 0, 0, m.get_srcSystem(), m.get_srcComponent())

    def take_imu(self) -> list[ImuSample]:
        out, self.state.imu = self.state.imu, []
        return out

    def age_s(self, now_us: int) -> float:
        seen = self.state.last_seen_us
        return math.inf if seen is None else (now_us - seen) * 1e-6

    # --- out ------------------------------------------------------------------------------
    def heartbeat(self) -> None:
        self.mav.heartbeat_send(
            mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
            mavlink.MAV_AUTOPILOT_INVALID,
            0,
            0,
            mavlink.MAV_STATE_ACTIVE,
        )

    def timesync(self, now_us: int) -> None:
        """TIMESYNC (tc1 0, ts1 our clock in ns): the autopilot answers with its own."""
        if self._timesync_us is None or now_us - self._timesync_us >= _TIMESYNC_EVERY_US:
            self._timesync_us = now_us
            self.mav.timesync_send(0, now_us * 1000)

    def ask_hover_thrust(self, now_us: int, every_us: int = 2_000_000) -> None:
        """PARAM_REQUEST_READ of the hover thrust (by the heartbeat's autopilot) until read."""
        st = self.state
        if st.hover_thrust is not None or st.autopilot is None:
            return
        if self._param_asked_us is not None and now_us - self._param_asked_us < every_us:
            return
        self._param_asked_us = now_us
        name = HOVER_THRUST_PARAM[
            "px4" if st.autopilot == mavlink.MAV_AUTOPILOT_PX4 else "arducopter"
        ]
        self.mav.param_request_read_send(
            self.cfg.system_id, mavlink.MAV_COMP_ID_AUTOPILOT1, name.encode(), -1
        )

    def send_attitude_target(self, now_us: int, quat_ned_frd, thrust: float) -> None:
        """SET_ATTITUDE_TARGET: the attitude (w, x, y, z; NED to body FRD) and the collective
        thrust (0-1, normalised by the autopilot's hover thrust), the body rates ignored."""
        self.mav.set_attitude_target_send(
            (now_us // 1000) & 0xFFFFFFFF,
            self.cfg.system_id,
            mavlink.MAV_COMP_ID_AUTOPILOT1,
            _IGNORE_RATES,
            [float(v) for v in quat_ned_frd],
            0.0,
            0.0,
            0.0,
            float(min(max(thrust, 0.0), 1.0)),
        )
        self.attitude_sent += 1

    def request_streams(self, now_us: int, every_us: int = 2_000_000) -> None:
        """SET_MESSAGE_INTERVAL for each configured message, every 2 s while it comes slower
        than 80 % of the asked rate (or not at all)."""
        got = self.state.received
        for name, hz in self.cfg.request_hz.items():
            last = self._requested_us.get(name)
            if last is not None and now_us - last < every_us:
                continue
            n = got.get(name, 0)
            if last is not None:
                rate = (n - self._count_at.get(name, 0)) / ((now_us - last) / _US)
                if rate >= 0.8 * hz:  # streaming as asked: look again later
                    self._requested_us[name], self._count_at[name] = now_us, n
                    continue
            self._requested_us[name], self._count_at[name] = now_us, n
            msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}", None)
            if msg_id is None:
                continue
            self.mav.command_long_send(
                self.cfg.system_id,
                mavlink.MAV_COMP_ID_AUTOPILOT1,
                mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                0,
                msg_id,
                1e6 / hz,
                0,
                0,
                0,
                0,
                0,
            )

    def send_vision(self, pose: Pose) -> None:
        n, e, d = world_to_ned(pose.position_m)
        roll, pitch, yaw = quat_to_euler(quat_world_to_ned(pose.quat_wxyz))
        self.mav.vision_position_estimate_send(
            max(pose.capture_us, 0), float(n), float(e), float(d), roll, pitch, yaw, self.cov, 0
        )
        self.vision_sent += 1

    def close(self) -> None:
        self.link.close()
