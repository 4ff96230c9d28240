"""OptiTrack NatNet: the stream Motive sends, parsed from the published protocol (the NatNet
SDK's PythonClient ``NatNetClient.py`` is the reference).  Bitstream versions 3.0 to 4.0
(Motive 2.x streams 3.x; Motive 3.0 streams 4.0; Motive 3.1 and later can be set to stream a
4.0 bitstream): 4.1 adds byte counts to every section and is refused rather than misread.

A packet is a little-endian header (message id uint16, payload size uint16) and its payload.
``NAT_FRAMEOFDATA`` (7): frame number, marker sets, unlabelled markers, rigid bodies (id, position,
quaternion x y z w, mean marker error, params with bit 0 "tracking valid"), skeletons, labelled
markers, force plates, devices, then the suffix (timecode, timestamp in seconds, the camera
mid-exposure / data received / transmit stamps in high-resolution clock ticks, params).
``NAT_SERVERINFO`` (1) answers ``NAT_CONNECT`` (0): application name (256 bytes), server version,
NatNet version, and (3.0+) the high-resolution clock's frequency, data port and multicast group.

Positions are in Motive's frame and units (metres, Y-up by default); converting them to the
twin's world is the caller's (``twin.hardware.mocap_in``).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

NAT_CONNECT = 0
NAT_SERVERINFO = 1
NAT_FRAMEOFDATA = 7
NAT_KEEPALIVE = 10
COMMAND_PORT = 1510  # NatNet SDK defaults (Motive: Streaming pane, Command Port / Data Port)
DATA_PORT = 1511
MULTICAST_GROUP = "239.255.42.99"
SUPPORTED = ((3, 0), (3, 1), (4, 0))

HEADER = struct.Struct("<HH")
_I32 = struct.Struct("<i")
_U32 = struct.Struct("<I")
_VEC3 = struct.Struct("<fff")
_RIGID_BODY = struct.Struct("<i3f4ffh")  # id, position, quaternion (x y z w), error, params
_LABELLED_MARKER = struct.Struct("<i3ffhf")  # id, position, size, params, residual (3.0+)
_SUFFIX = struct.Struct("<IIdQQQh")  # timecode, sub, timestamp, 3 stamps, params (3.0+)


class NatNetError(ValueError):
    """A packet that does not parse as the protocol says."""


@dataclass(frozen=True)
class RigidBody:
    id: int
    position: tuple[float, float, float]  # Motive's frame, metres
    quat_xyzw: tuple[float, float, float, float]
    error_m: float
    tracking_valid: bool


@dataclass(frozen=True)
class FrameOfData:
    frame_number: int
    rigid_bodies: tuple[RigidBody, ...]
    timestamp_s: float  # Motive's clock since it started streaming
    stamp_camera_mid_exposure: int  # high-resolution clock ticks
    stamp_data_received: int
    stamp_transmit: int

    def body(self, body_id: int) -> RigidBody | None:
        for rb in self.rigid_bodies:
            if rb.id == body_id:
                return rb
        return None


@dataclass(frozen=True)
class ServerInfo:
    application: str
    server_version: tuple[int, int, int, int]
    natnet_version: tuple[int, int, int, int]
    clock_frequency_hz: int | None  # the stamps' high-resolution clock (3.0+), None if absent


def packet(message_id: int, payload: bytes) -> bytes:
    return HEADER.pack(message_id, len(payload)) + payload


def connect_packet() -> bytes:
    """``NAT_CONNECT`` as the SDK's client sends it (a ping string)."""
    return packet(NAT_CONNECT, b"Ping\0")


def keepalive_packet() -> bytes:
    return packet(NAT_KEEPALIVE, b"")


def split(data: bytes) -> tuple[int, memoryview]:
    """The message id and payload of one datagram; refuses a truncated one."""
    if len(data) < HEADER.size:
        raise NatNetError(f"{len(data)} bytes: shorter than the 4-byte header")
    msg_id, size = HEADER.unpack_from(data)
    if len(data) < HEADER.size + size:
        raise NatNetError(f"message {msg_id}: payload of {size} bytes, {len(data) - 4} present")
    return msg_id, memoryview(data)[HEADER.size : HEADER.size + size]


def check_version(version: tuple[int, ...]) -> tuple[int, int]:
    v = (int(version[0]), int(version[1]))
    if v not in SUPPORTED:
        have = ", ".join(f"{a}.{b}" for a, b in SUPPORTED)
        raise NatNetError(f"NatNet bitstream {v[0]}.{v[1]} is not supported (supported: {have})")
    return v


def parse_server_info(payload: memoryview | bytes) -> ServerInfo:
    if len(payload) < 264:
        raise NatNetError(f"server info of {len(payload)} bytes, at least 264 expected")
    name = bytes(payload[:256]).split(b"\0", 1)[0].decode("utf-8", "replace")
    server = tuple(payload[256:260])
    natnet = tuple(payload[260:264])
    freq = struct.unpack_from("<Q", payload, 264)[0] if len(payload) >= 272 else None
    return ServerInfo(name, server, natnet, freq or None)  # type: ignore[arg-type]


class _Reader:
    __slots__ = ("buf", "pos")

    def __init__(self, buf: memoryview):
        self.buf, self.pos = buf, 0

    def need(self, n: int, what: str) -> None:
        if self.pos + n > len(self.buf):
            raise NatNetError(f"frame truncated in {what} (offset {self.pos}, {len(self.buf)})")

    def count(self, what: str, item_size: int = 1) -> int:
        self.need(4, what)
        (n,) = _I32.unpack_from(self.buf, self.pos)
        self.pos += 4
        if n < 0 or n * item_size > len(self.buf) - self.pos:
            raise NatNetError(f"{what}: count {n} does not fit the packet")
        return n

    def skip(self, n: int, what: str) -> None:
        self.need(n, what)
        self.pos += n

    def string(self, what: str) -> bytes:
        end = bytes(self.buf[self.pos :]).find(b"\0")
        if end < 0:
            raise NatNetError(f"{what}: unterminated name")
        s = bytes(self.buf[self.pos : self.pos + end])
        self.pos += end + 1
        return s


def parse_frame(payload: memoryview | bytes, version: tuple[int, int]) -> FrameOfData:
    """One ``NAT_FRAMEOFDATA`` payload of bitstream ``version`` (3.0-4.0)."""
    check_version(version)
    r = _Reader(memoryview(payload))
    r.need(4, "frame number")
    (frame_number,) = _I32.unpack_from(r.buf, 0)
    r.pos = 4
    for _ in range(r.count("marker sets", 5)):
        r.string("marker set name")
        r.skip(12 * r.count("marker set markers", 12), "marker set markers")
    r.skip(12 * r.count("unlabelled markers", 12), "unlabelled markers")
    bodies = []
    for _ in range(r.count("rigid bodies", _RIGID_BODY.size)):
        r.need(_RIGID_BODY.size, "rigid body")
        rid, x, y, z, qx, qy, qz, qw, err, params = _RIGID_BODY.unpack_from(r.buf, r.pos)
        r.pos += _RIGID_BODY.size
        bodies.append(RigidBody(rid, (x, y, z), (qx, qy, qz, qw), err, bool(params & 1)))
    for _ in range(r.count("skeletons", 8)):
        r.skip(4, "skeleton id")
        r.skip(_RIGID_BODY.size * r.count("skeleton bodies", _RIGID_BODY.size), "skeleton")
    r.skip(_LABELLED_MARKER.size * r.count("labelled markers", _LABELLED_MARKER.size), "markers")
    for what in ("force plates", "devices"):
        for _ in range(r.count(what, 8)):
            r.skip(4, what)
            for _ in range(r.count(f"{what} channels", 4)):
                r.skip(4 * r.count(f"{what} frames", 4), what)
    r.need(_SUFFIX.size, "frame suffix")
    _tc, _tcs, timestamp, mid, received, transmit, _params = _SUFFIX.unpack_from(r.buf, r.pos)
    return FrameOfData(frame_number, tuple(bodies), timestamp, mid, received, transmit)


# --- the server's side: what a simulated Motive sends (``twin.flights.hil``, the tests) ---------
def frame_packet(
    frame_number: int,
    bodies: list[tuple[int, tuple, tuple, bool]],
    *,
    timestamp_s: float,
    stamps: tuple[int, int, int],
    marker_set: tuple[str, list[tuple]] | None = ("all", [(0.1, 0.2, 0.3)]),
) -> bytes:
    """A ``NAT_FRAMEOFDATA`` packet in the NatNet 3.1 layout (the SDK PythonClient's unpacker,
    section by section): ``bodies`` as (id, (x, y, z), (qx, qy, qz, qw), tracking valid), in
    Motive's frame; ``stamps``: camera mid-exposure, data received, transmit (clock ticks)."""
    p = _I32.pack(frame_number)
    if marker_set is None:
        p += _I32.pack(0)
    else:
        name, markers = marker_set
        p += _I32.pack(1) + name.encode() + b"\0" + _I32.pack(len(markers))
        p += b"".join(_VEC3.pack(*m) for m in markers)
    p += _I32.pack(1) + _VEC3.pack(9.0, 9.0, 9.0)  # one unlabelled marker
    p += _I32.pack(len(bodies))
    for rid, pos, quat, valid in bodies:
        p += _RIGID_BODY.pack(rid, *pos, *quat, 0.0002, 1 if valid else 0)
    p += _I32.pack(0)  # skeletons
    p += _I32.pack(1) + _LABELLED_MARKER.pack((1 << 16) | 1, 1.0, 2.0, 3.0, 0.01, 0, 0.0)
    p += _I32.pack(0)  # force plates
    p += _I32.pack(0)  # devices
    p += _SUFFIX.pack(0, 0, timestamp_s, *stamps, 0)
    p += _I32.pack(0)  # end of data (the C SDK's eod marker)
    return packet(NAT_FRAMEOFDATA, p)


def server_info_packet(version=(3, 1, 0, 0), clock_hz: int = 10_000_000) -> bytes:
    """``NAT_SERVERINFO`` as Motive answers ``NAT_CONNECT``: its name, versions, the stamps'
    clock, data port and multicast group."""
    name = b"Motive".ljust(256, b"\0")
    p = name + bytes((2, 3, 0, 0)) + bytes(version)
    p += struct.pack("<QHB4s", clock_hz, DATA_PORT, 0, bytes((239, 255, 42, 99)))
    return packet(NAT_SERVERINFO, p)
