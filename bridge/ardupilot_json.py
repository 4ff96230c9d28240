"""ArduPilot's JSON physics interface (``libraries/SITL/SIM_JSON.cpp``, ``SIM_JSON.h`` and
``libraries/SITL/examples/JSON/readme.md`` in the ArduPilot repository): the wire format and a
lockstep UDP server, with no physics of its own.

ArduPilot's SITL (``sim_vehicle.py -f JSON``) sends one binary servo packet per physics frame
to UDP 9002 and waits for the reply; the physics back end answers each packet, to the address
it came from, with one JSON object of the vehicle's state framed by newlines.  The servo packet
(native little-endian, no padding)::

    uint16 magic        18458: 16 channels; 29569: 32 channels (SERVO_32_ENABLE 1)
    uint16 frame_rate   Hz: the time step to take (ArduPilot's SIM_RATE_HZ)
    uint32 frame_count  +1 a frame; the same again when ArduPilot re-sends; lower: a restart
    uint16 pwm[16|32]   us (0: channel not output)

The reply's fields: ``timestamp`` (s, physics time), ``imu.gyro`` (rad/s, body FRD),
``imu.accel_body`` (m/s^2, body FRD, specific force: -g on z at rest), ``position`` (m, NED),
``velocity`` (m/s, NED), ``attitude`` (roll, pitch, yaw, rad), and optional ``rng_1`` (m) and
``motor.rpm``.  The older SIM_JSON parser splits the stream at newlines and reads
``"key":value`` with no space after the colon, arrays as ``[x,y,z]``: the reply is compact
JSON with a newline before and after it, as ArduPilot's pybullet example sends it.

The rules :class:`JsonPhysicsServer` keeps: one reply per servo packet (lockstep: the physics
advances only when a packet arrives); a repeated ``frame_count`` is not stepped again, the last
reply is sent again; a lower one means ArduPilot restarted, so the physics resets first.
Malformed packets (wrong length, unknown magic) are counted and dropped, never answered.
"""

from __future__ import annotations

import json
import math
import select
import socket
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

MAGIC_16 = 18458  # SIM_JSON.h servo_packet_16
MAGIC_32 = 29569  # SIM_JSON.h servo_packet_32
HEADER = struct.Struct("<HHI")  # magic, frame_rate, frame_count
PACKET_16 = struct.Struct("<HHI16H")  # 40 bytes
PACKET_32 = struct.Struct("<HHI32H")  # 72 bytes
_FORMATS = {MAGIC_16: PACKET_16, MAGIC_32: PACKET_32}
# the largest datagram read: a 32-channel packet and room to see that a longer one is wrong
_RECV_BYTES = 2 * PACKET_32.size
REQUIRED_KEYS = ("timestamp", "imu", "position", "velocity")  # and attitude or quaternion


class PacketError(ValueError):
    """A datagram that is not a servo packet; ``reason`` names the counter it goes to."""

    def __init__(self, reason: str, detail: str):
        super().__init__(detail)
        self.reason = reason


@dataclass(frozen=True)
class ServoPacket:
    magic: int
    frame_rate_hz: int
    frame_count: int
    pwm_us: tuple[int, ...]  # 16 or 32 channels, SERVO1 first

    @property
    def channels(self) -> int:
        return len(self.pwm_us)


def pack_servo_packet(frame_rate_hz: int, frame_count: int, pwm_us: Sequence[int]) -> bytes:
    """The bytes ArduPilot sends: the 16-channel format for 16 values, 32 for 32."""
    magic = {16: MAGIC_16, 32: MAGIC_32}.get(len(pwm_us))
    if magic is None:
        raise ValueError(f"{len(pwm_us)} channels: ArduPilot sends 16 or 32")
    return _FORMATS[magic].pack(magic, frame_rate_hz, frame_count, *pwm_us)


def parse_servo_packet(data: bytes) -> ServoPacket:
    """Decode one datagram; :class:`PacketError` (``short``, ``bad_magic``, ``bad_length``)
    for anything that is not exactly one packet of a known format."""
    if len(data) < HEADER.size:
        raise PacketError("short", f"{len(data)} bytes, shorter than the {HEADER.size}-byte header")
    magic = HEADER.unpack_from(data)[0]
    fmt = _FORMATS.get(magic)
    if fmt is None:
        raise PacketError("bad_magic", f"magic {magic} is neither {MAGIC_16} nor {MAGIC_32}")
    if len(data) != fmt.size:
        reason = "short" if len(data) < fmt.size else "bad_length"
        raise PacketError(reason, f"{len(data)} bytes for magic {magic}, which has {fmt.size}")
    values = fmt.unpack(data)
    return ServoPacket(values[0], values[1], values[2], tuple(values[3:]))


@dataclass
class FdmState:
    """The vehicle's state as SIM_JSON reads it: NED and body FRD, SI units."""

    timestamp_s: float
    gyro_frd_radps: tuple[float, float, float]
    accel_frd_mps2: tuple[float, float, float]  # specific force
    position_ned_m: tuple[float, float, float]
    velocity_ned_mps: tuple[float, float, float]
    euler_rad: tuple[float, float, float]  # roll, pitch, yaw
    rangefinder_m: float | None = None  # rng_1
    motor_rpm: tuple[float, ...] | None = None


def _finite(values: Sequence[float], name: str) -> list[float]:
    out = [float(v) for v in values]
    if not all(math.isfinite(v) for v in out):
        # SIM_JSON rejects a packet with a NaN or infinity: better to fail here, loudly
        raise ValueError(f"{name} is not finite: {out}")
    return out


def encode_state(s: FdmState) -> bytes:
    """One reply: compact JSON with a newline before and after (both SIM_JSON parsers)."""
    obj: dict[str, object] = {
        "timestamp": _finite([s.timestamp_s], "timestamp")[0],
        "imu": {
            "gyro": _finite(s.gyro_frd_radps, "imu.gyro"),
            "accel_body": _finite(s.accel_frd_mps2, "imu.accel_body"),
        },
        "position": _finite(s.position_ned_m, "position"),
        "velocity": _finite(s.velocity_ned_mps, "velocity"),
        "attitude": _finite(s.euler_rad, "attitude"),
    }
    if s.rangefinder_m is not None:
        obj["rng_1"] = _finite([s.rangefinder_m], "rng_1")[0]
    if s.motor_rpm is not None:
        obj["motor"] = {"rpm": _finite(s.motor_rpm, "motor.rpm")}
    return ("\n" + json.dumps(obj, separators=(",", ":")) + "\n").encode("ascii")


@dataclass
class Counters:
    """What the server saw, for the run's summary."""

    packets: int = 0  # valid servo packets, every one answered
    frames: int = 0  # of them, new frames stepped
    repeated: int = 0  # the same frame_count again: answered with the last state, not stepped
    restarts: int = 0  # frame_count went down: ArduPilot restarted, the physics reset
    lost: int = 0  # frames skipped (frame_count jumped by more than one)
    bad: dict[str, int] = field(
        default_factory=lambda: {"short": 0, "bad_magic": 0, "bad_length": 0}
    )
    by_channels: dict[int, int] = field(default_factory=lambda: {16: 0, 32: 0})

    @property
    def bad_total(self) -> int:
        return sum(self.bad.values())


class JsonPhysicsServer:
    """The physics back end's socket: binds ``host:port`` (UDP), answers each servo packet
    with ``step(packet)``'s state, lockstep.  ``reset()`` is called before the first frame
    after a restart.  Call :meth:`serve_once` in a loop."""

    def __init__(
        self,
        host: str,
        port: int,
        *,
        step: Callable[[ServoPacket], FdmState],
        reset: Callable[[], None],
    ):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((host, port))
        except OSError:
            self.sock.close()
            raise
        self.sock.setblocking(False)
        self._step, self._reset = step, reset
        self.counters = Counters()
        self.last_frame: int | None = None
        self.last_reply: bytes | None = None
        self.peer: tuple[str, int] | None = None

    @property
    def address(self) -> tuple[str, int]:
        host, port = self.sock.getsockname()[:2]
        return str(host), int(port)

    def serve_once(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a datagram; handle those that have arrived up to the
        first servo packet, which is answered (one frame a call, so that the caller's clock
        and stop checks run between frames); returns whether one was."""
        ready, _, _ = select.select([self.sock], [], [], timeout_s)
        if not ready:
            return False
        while True:
            try:
                data, addr = self.sock.recvfrom(_RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return False
            except ConnectionResetError:  # an ICMP port-unreachable for an earlier reply
                continue
            if self.handle(data, addr):
                return True

    def handle(self, data: bytes, addr: tuple[str, int]) -> bool:
        """One datagram: answer it if it is a servo packet (stepping on a new frame)."""
        c = self.counters
        try:
            pkt = parse_servo_packet(data)
        except PacketError as exc:
            c.bad[exc.reason] += 1
            return False
        c.packets += 1
        c.by_channels[pkt.channels] += 1
        last = self.last_frame
        if last is not None and pkt.frame_count == last and self.last_reply is not None:
            c.repeated += 1
            self._send(self.last_reply, addr)
            return True
        if last is not None and pkt.frame_count < last:
            c.restarts += 1
            self._reset()
        elif last is not None and pkt.frame_count > last + 1:
            c.lost += pkt.frame_count - last - 1
        reply = encode_state(self._step(pkt))
        c.frames += 1
        self.last_frame = pkt.frame_count
        self.last_reply = reply
        self._send(reply, addr)
        return True

    def _send(self, reply: bytes, addr: tuple[str, int]) -> None:
        self.peer = addr
        try:
            self.sock.sendto(reply, addr)
        except OSError:
            pass  # the peer went away; it re-sends its packet when it is back

    def close(self) -> None:
        self.sock.close()
