"""The autopilot's MAVLink link (a pymavlink connection string: ``udpin:0.0.0.0:14550``,
``tcp:HOST:5760``, ``/dev/ttyACM0,921600``): what the real autopilot knows in (HEARTBEAT,
ATTITUDE, HIGHRES_IMU or SCALED_IMU, LOCAL_POSITION_NED), the mocap out as external vision.

External vision: VISION_POSITION_ESTIMATE, position and attitude in the local NED frame, which
both autopilots take (ArduPilot EKF3 ExternalNav with VISO_TYPE 1, EK3_SRC1_POSXY/POSZ/YAW 6;
PX4 EKF2 external vision, EKF2_EV_CTRL, frame NED), with the pose's covariance from the mocap
noise (upper triangle of the 6x6 x, y, z, roll, pitch, yaw matrix, row-major, 21 values).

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
from twin.errors import InputError
from twin.hardware.mocap_in import Pose
from twin.onboard.imu import ImuSample

mavlink = mavutil.mavlink
_G = 9.80665  # m/s^2 per g (SCALED_IMU's accelerometer is in milli-g)
# upper-triangle indices of the diagonal of a 6x6 row-major covariance (MAVLink's 21 values)
_DIAG = (0, 6, 11, 15, 18, 20)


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
        self.bad = 0
        self._requested_us: dict[str, int] = {}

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
            elif kind == "ATTITUDE":
                st.euler_rad = (m.roll, m.pitch, m.yaw)
            elif kind == "LOCAL_POSITION_NED":
                st.position_ned_m = (m.x, m.y, m.z)
                if st.start_down_m is None:
                    st.start_down_m = m.z
            elif kind in ("HIGHRES_IMU", "SCALED_IMU"):
                scale = 1.0 if kind == "HIGHRES_IMU" else _G / 1000.0
                self._imu(now_us, (m.xacc * scale, m.yacc * scale, m.zacc * scale))

    def _imu(self, now_us: int, acc_frd: tuple[float, float, float]) -> None:
        st = self.state
        if st.euler_rad is None:
            return  # the attitude first: the estimator turns the force into the world with it
        q = quat_ned_to_world(euler_to_quat(*st.euler_rad))
        st.imu.append(ImuSample(now_us, frd_to_flu(acc_frd), np.array(q)))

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

    def request_streams(self, now_us: int, every_us: int = 2_000_000) -> None:
        """SET_MESSAGE_INTERVAL for each configured message not yet seen, every 2 s."""
        for name, hz in self.cfg.request_hz.items():
            if self.state.received.get(name):
                continue
            last = self._requested_us.get(name)
            if last is not None and now_us - last < every_us:
                continue
            self._requested_us[name] = now_us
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
