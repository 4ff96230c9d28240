"""Mocap in: the robot's rigid body from live OptiTrack (NatNet, ``bridge.natnet``) or from a
recorded Motive CSV take replayed as if live, as poses in the twin's world on the bridge's clock.

Motive's frame is Y-up by default (``up_axis: y`` in configs/hardware.yaml): its x and z lie on
the floor as the calibration square set them; the twin's world is x forward, y left, z up, so
``(x, y, z)_twin = (x, -z, y)_Motive`` with Motive's x forward, and the quaternion's vector part
the same (``aero.frames.motive_to_world``, ``aero.frames.quat_motive_to_world``).  ``up_axis:
z``: Motive streams Z-up, the twin's axes as they are.
"""

from __future__ import annotations

import math
import socket
import struct
import time
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import numpy as np

from aero.frames import motive_to_world, quat_motive_to_world, quat_yaw
from bridge import natnet
from bridge.config import MocapLinkConfig
from twin.errors import InputError
from twin.motive import read_motive_csv
from twin.onboard.mocap import MocapFrame

# how fast the offset between Motive's clock and ours may grow: 100 ppm, above a PC crystal's
# tolerance (typically +-50 ppm)
_DRIFT = 100e-6


@dataclass(frozen=True)
class Pose:
    """One frame of the robot's body: world position (m) and attitude (w, x, y, z; body to
    world), captured at ``capture_us`` and received at ``arrival_us`` (the bridge's clock)."""

    capture_us: int
    arrival_us: int
    position_m: np.ndarray
    quat_wxyz: tuple[float, float, float, float]
    valid: bool

    @property
    def yaw_rad(self) -> float:
        return quat_yaw(*self.quat_wxyz)

    def frame(self) -> MocapFrame:
        """As the onboard estimator takes it."""
        return MocapFrame(
            self.capture_us, self.arrival_us, self.position_m, self.yaw_rad, self.valid, False
        )


def motive_pose_to_world(
    position: tuple[float, float, float], quat_xyzw: tuple[float, ...], up_axis: str
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """A Motive rigid body's position and quaternion (x, y, z, w) in the twin's world."""
    qx, qy, qz, qw = quat_xyzw
    if up_axis == "y":
        pos = motive_to_world(np.array(position, dtype=float))
        return pos, quat_motive_to_world((qw, qx, qy, qz))
    return np.array(position, dtype=float), (qw, qx, qy, qz)


class NatNetSource:
    """Motive's NatNet stream, multicast (the default) or unicast, read without blocking.

    Multicast: the frames come on the data port of the group; a ``NAT_CONNECT`` to the command
    port asks the server's NatNet version.  Unicast: one socket sends ``NAT_CONNECT`` and then a
    ``NAT_KEEPALIVE`` every ``keepalive_s`` to the command port and receives the server's info
    and frames.  Frames whose bitstream the server info names otherwise are parsed with that."""

    def __init__(
        self,
        host: str,
        cfg: MocapLinkConfig,
        *,
        latency_us: int,
        unicast: bool,
        command_port: int | None = None,
        interface: str = "0.0.0.0",
    ):
        self.cfg = cfg
        self.server = (host, command_port or cfg.command_port)
        self.version = natnet.check_version(cfg.natnet_version)
        self.latency_us = latency_us  # until the server's clock frequency gives the stamps'
        self.clock_hz: int | None = None
        self.unicast = unicast or not cfg.multicast_group
        self.server_info: natnet.ServerInfo | None = None
        self.bad_packets = 0
        self.frames = 0
        self.last_error = ""
        # the server streams a bitstream we do not read: no frame is trusted (the legs stand)
        self.error = ""
        try:
            self._cmd = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._cmd.bind(("", 0))
            self._cmd.setblocking(False)
            self._data = self._cmd
            if not self.unicast:
                self._data = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self._data.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                self._data.bind(("", cfg.data_port))
                mreq = struct.pack(
                    "4s4s", socket.inet_aton(cfg.multicast_group), socket.inet_aton(interface)
                )
                self._data.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
                self._data.setblocking(False)
            self._cmd.sendto(natnet.connect_packet(), self.server)
        except OSError as exc:
            raise InputError(f"--mocap: natnet://{host}: {exc}") from None
        self._last_keepalive = time.monotonic()
        self._offset_us: float | None = None  # see _sent_us
        self._offset_at_us = 0
        self._last_ts_us = 0

    @classmethod
    def from_url(cls, url: str, cfg: MocapLinkConfig, *, latency_us: int) -> NatNetSource:
        """``natnet://HOST[:COMMAND_PORT][?unicast | ?interface=LOCAL_IP]``: unicast, or the
        local address whose network card joins the multicast group (default: the kernel's
        choice)."""
        parts = urlsplit(url)
        query = parse_qs(parts.query, keep_blank_values=True)
        unknown = set(query) - {"unicast", "interface"}
        if not parts.hostname or unknown:
            raise InputError(
                f"--mocap: {url}: expected natnet://HOST[:COMMAND_PORT][?unicast or"
                " ?interface=LOCAL_IP]"
            )
        interface = query.get("interface", ["0.0.0.0"])[0]
        try:
            socket.inet_aton(interface)
        except OSError:
            raise InputError(
                f"--mocap: {url}: interface {interface!r} is not an IPv4 address"
            ) from None
        try:
            port = parts.port
        except ValueError:
            raise InputError(f"--mocap: {url}: the port is not a number 1-65535") from None
        return cls(
            parts.hostname,
            cfg,
            latency_us=latency_us,
            unicast="unicast" in query,
            command_port=port,
            interface=interface,
        )

    def _datagrams(self, sock: socket.socket):
        while True:
            try:
                data, _addr = sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:  # ICMP unreachable on a unicast socket: no server yet
                self.last_error = str(exc)
                return
            yield data

    def poll(self, now_us: int) -> list[Pose]:
        """The frames that came since the last call, oldest first."""
        if self.unicast and time.monotonic() - self._last_keepalive > self.cfg.keepalive_s:
            self._last_keepalive = time.monotonic()
            try:
                self._cmd.sendto(natnet.keepalive_packet(), self.server)
            except OSError as exc:
                self.last_error = str(exc)
        socks = [self._cmd] if self._data is self._cmd else [self._cmd, self._data]
        out = []
        for sock in socks:
            for data in self._datagrams(sock):
                try:
                    pose = self._handle(data, now_us)
                except natnet.NatNetError as exc:
                    self.bad_packets += 1
                    self.last_error = str(exc)
                    continue
                if pose is not None:
                    out.append(pose)
        return out

    def _handle(self, data: bytes, now_us: int) -> Pose | None:
        msg_id, payload = natnet.split(data)
        if msg_id == natnet.NAT_SERVERINFO:
            info = natnet.parse_server_info(payload)
            self.server_info, self.clock_hz = info, info.clock_frequency_hz
            try:
                self.version = natnet.check_version(info.natnet_version)
                self.error = ""
            except natnet.NatNetError as exc:
                self.error = f"{info.application} at {self.server[0]}: {exc}"
            return None
        if msg_id != natnet.NAT_FRAMEOFDATA or self.error:
            return None
        frame = natnet.parse_frame(payload, self.version)
        self.frames += 1
        rb = frame.body(self.cfg.rigid_body_id)
        latency = self.latency_us
        if self.clock_hz and frame.stamp_transmit >= frame.stamp_camera_mid_exposure > 0:
            # Motive's own latency, mid-exposure to transmit (the network's is not in it)
            ticks = frame.stamp_transmit - frame.stamp_camera_mid_exposure
            latency = round(ticks * 1_000_000 / self.clock_hz)
        capture = self._sent_us(frame.timestamp_s, now_us) - latency
        if rb is None:
            return Pose(capture, now_us, np.zeros(3), (1.0, 0.0, 0.0, 0.0), False)
        pos, q = motive_pose_to_world(rb.position, rb.quat_xyzw, self.cfg.up_axis)
        valid = rb.tracking_valid and all(map(math.isfinite, (*pos, *q)))
        return Pose(capture, now_us, pos, q, valid)

    def _sent_us(self, timestamp_s: float, now_us: int) -> int:
        """When Motive sent a frame, on the bridge's clock: its timestamp plus the least
        delay seen (a running minimum that may creep up by ``_DRIFT`` of the time passed, for
        the two clocks' drift), so that frames read together (a stall) keep their spacing."""
        ts_us = round(timestamp_s * 1_000_000)
        d = now_us - ts_us
        if self._offset_us is None or ts_us < self._last_ts_us:  # first frame, or a restart
            self._offset_us = d
        else:
            self._offset_us = min(self._offset_us + (now_us - self._offset_at_us) * _DRIFT, d)
        self._offset_at_us, self._last_ts_us = now_us, ts_us
        return min(round(ts_us + self._offset_us), now_us)

    def close(self) -> None:
        self._cmd.close()
        if self._data is not self._cmd:
            self._data.close()


class CsvReplay:
    """A recorded Motive CSV take (``twin.motive.read_motive_csv``) played on the
    bridge's clock: each frame arrives ``latency_us`` after its capture time, counted from the
    bridge's start.  Motive's CSV holds the attitude as quaternions but the reader keeps the
    heading: the poses are level (the autopilots' external-vision fusion takes the heading
    only: ArduPilot EK3_SRC1_YAW 6, PX4 EKF2_EV_CTRL's yaw bit)."""

    def __init__(self, path: Path, *, latency_us: int):
        frames = read_motive_csv(Path(path))
        self.path = Path(path)
        t0 = frames[0].capture_time_us
        self._frames = frames
        self._t0 = t0
        self.latency_us = latency_us
        self._next = 0
        self.frames = 0
        self.bad_packets = 0
        self.duration_s = (frames[-1].capture_time_us - t0) / 1e6

    def poll(self, now_us: int) -> list[Pose]:
        out = []
        fr = self._frames
        while self._next < len(fr):
            f = fr[self._next]
            capture = f.capture_time_us - self._t0
            if capture + self.latency_us > now_us:
                break
            half = 0.5 * f.yaw_rad
            q = (math.cos(half), 0.0, 0.0, math.sin(half))
            out.append(Pose(capture, now_us, f.position_m.copy(), q, f.valid))
            self._next += 1
        self.frames += len(out)
        return out

    @property
    def finished(self) -> bool:
        return self._next >= len(self._frames)

    def close(self) -> None:
        pass


def open_mocap(spec: str, cfg: MocapLinkConfig, *, latency_us: int):
    """``--mocap``: ``natnet://HOST...`` or the path of a Motive CSV take."""
    if spec.startswith("natnet://"):
        return NatNetSource.from_url(spec, cfg, latency_us=latency_us)
    if "://" in spec:
        raise InputError(f"--mocap: {spec}: not natnet://HOST or a Motive CSV take")
    path = Path(spec)
    if not path.is_file():
        raise InputError(f"--mocap: {spec}: no such file (a Motive CSV take, or natnet://HOST)")
    return CsvReplay(path, latency_us=latency_us)
