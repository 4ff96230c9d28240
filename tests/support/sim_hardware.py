"""Simulated hardware for the bridge's tests, each in a thread that stops by itself: an ICS 3.5
servo chain on the far end of a pty (as a one-wire bus: it echoes the host's bytes, then the
addressed servo answers with its position; the servos move at the KRS-2572HV's datasheet
speed), a microcontroller relay on a pty (the line protocol), and a Motive NatNet server on
loopback UDP that streams byte-exact frames of one rigid body (NatNet 3.1 layout)."""

from __future__ import annotations

import math
import os
import select
import socket
import struct
import threading
import time
import tty

from bridge import natnet

# KRS-2572HV datasheet: 0.13 s / 60 deg (configs/legs.yaml servo.no_load_speed_s_per_60deg);
# ICS: 3500-11500 over 270 deg
COUNTS_PER_DEG = 8000 / 270
SPEED_COUNTS_PER_S = 60 * COUNTS_PER_DEG / 0.13


class Pty:
    """A pty pair: the bridge opens ``name`` with pyserial; the simulator owns ``master``."""

    def __init__(self):
        self.master, slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(slave)
        self.name = os.ttyname(slave)
        self._slave = slave  # kept open so that the master never sees a hang-up

    def close(self):
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


class _Peer:
    """A simulated device served by a thread (its ``_run``, until ``_stop``) while in a
    ``with`` block; ``_close`` frees what it holds."""

    def __init__(self):
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        raise NotImplementedError

    def _close(self) -> None:
        raise NotImplementedError

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop = True
        self._thread.join(5)
        self._close()


class _PtyPeer(_Peer):
    """A device on the far end of a pty (the host opens ``name``)."""

    def __init__(self):
        self.pty = Pty()
        super().__init__()

    @property
    def name(self) -> str:
        return self.pty.name

    def _close(self) -> None:
        self.pty.close()

    def _reads(self):
        """What the host writes, as it comes, until the peer stops or the pty closes."""
        fd = self.pty.master
        while not self._stop:
            r, _, _ = select.select([fd], [], [], 0.05)
            if not r:
                continue
            try:
                yield os.read(fd, 256)
            except OSError:
                return


class IcsChain(_PtyPeer):
    """Servos with ``ids`` on one ICS chain.  ``silent``: ids that do not answer; ``garble``:
    answer with a wrong id.  ``log``: (time, id, commanded position) of every position command
    received; ``received_bytes`` counts everything that came from the host.  ``clock``: the
    time (s) the servos move by (default the wall clock's; a test's own for a servo that moves
    the same whatever the machine's load)."""

    def __init__(self, ids=(0, 1, 2, 3), *, echo=True, start=7500, clock=time.monotonic):
        super().__init__()
        self.ids = list(ids)
        self.echo = echo
        self.pos = dict.fromkeys(ids, float(start))
        self.target = dict.fromkeys(ids, None)
        self.silent: set[int] = set()
        self.garble: set[int] = set()
        self.log: list[tuple[float, int, int]] = []
        self.stretch = dict.fromkeys(ids, 127)  # what the stretch writes set
        self.received_bytes = 0
        self.clock = clock
        self._t = clock()

    def _move(self) -> None:
        now = self.clock()
        step = SPEED_COUNTS_PER_S * (now - self._t)
        self._t = now
        for i in self.ids:
            t = self.target[i]
            if t is not None:
                p = self.pos[i]
                self.pos[i] = p + max(-step, min(step, t - p))

    def _run(self) -> None:
        fd, buf = self.pty.master, b""
        for data in self._reads():
            self.received_bytes += len(data)
            buf += data
            while len(buf) >= 3:
                if not buf[0] & 0x80 or buf[1] & 0x80 or buf[2] & 0x80:
                    buf = buf[1:]  # not a command's first byte: resynchronise
                    continue
                cmd, buf = buf[:3], buf[3:]
                self._answer(fd, cmd)

    def _answer(self, fd: int, cmd: bytes) -> None:
        self._move()
        sid = cmd[0] & 0x1F
        out = cmd if self.echo else b""
        if cmd[0] & 0xE0 == 0x80 and sid in self.pos:
            pos = (cmd[1] << 7) | cmd[2]
            self.log.append((time.monotonic(), sid, pos))
            if pos == 0:
                self.target[sid] = None  # free: limp, stays where it is
            else:
                self.target[sid] = float(pos)
            if sid not in self.silent:
                cur = int(round(self.pos[sid]))
                rid = (sid + 1) & 0x1F if sid in self.garble else sid
                out += bytes((rid, (cur >> 7) & 0x7F, cur & 0x7F))
        elif cmd[0] & 0xE0 == 0xC0 and cmd[1] == 0x01 and sid in self.pos:  # write the stretch
            self.stretch[sid] = cmd[2]
            if sid not in self.silent:
                out += bytes((cmd[0] & 0x7F, cmd[1], cmd[2]))
        os.write(fd, out)


class LineRelay(_PtyPeer):
    """The microcontroller of the paper's set-up: answers ``J seq ...`` with ``A seq``."""

    def __init__(self):
        super().__init__()
        self.lines: list[str] = []
        self.mute = False

    def _run(self) -> None:
        fd, buf = self.pty.master, b""
        for data in self._reads():
            buf += data
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                text = line.decode()
                self.lines.append(text)
                parts = text.split()
                if not self.mute and parts and parts[0] == "J":
                    os.write(fd, f"A {parts[1]}\n".encode())


# --- NatNet ---------------------------------------------------------------------------------
# the packets as Motive sends them: bridge.natnet's own encoders (the package's simulated Motive
# server, twin.flights.hil, sends the same bytes)
natnet_frame = natnet.frame_packet
natnet_server_info = natnet.server_info_packet


class NatNetServer(_Peer):
    """Motive streaming one rigid body in unicast on loopback: answers NAT_CONNECT with its
    server info and sends every client that connected (or keeps alive) a frame at ``rate_hz``.
    The body moves along Motive's x (the twin's forward) at ``speed_mps``, Y-up, 0.5 m above
    the floor; ``tracking = False`` sends the frames with the body untracked (occluded)."""

    LATENCY_TICKS = 45_000  # 4.5 ms mid-exposure to transmit at the 10 MHz clock

    def __init__(
        self,
        *,
        rate_hz: float = 100.0,
        speed_mps: float = 0.5,
        body_id: int = 1,
        version: tuple[int, int, int, int] = (3, 1, 0, 0),
        multicast: tuple[str, int] | None = None,
    ):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.002)
        self.port = self.sock.getsockname()[1]
        self.rate_hz, self.speed_mps, self.body_id = rate_hz, speed_mps, body_id
        self.version = version
        # multicast (group, data port): the frames go to the group on loopback, not to clients
        self.multicast = multicast
        if multicast is not None:
            self.sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
            self.sock.setsockopt(
                socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1")
            )
        self.tracking = True
        self.sending = True
        self.clients: set = set()
        self.sent = 0
        super().__init__()

    def _close(self) -> None:
        self.sock.close()

    def _run(self) -> None:
        t0 = time.monotonic()
        period = 1.0 / self.rate_hz
        k = 0
        while not self._stop:
            try:
                data, addr = self.sock.recvfrom(2048)
                msg_id = struct.unpack_from("<H", data)[0]
                if msg_id in (0, 10):
                    self.clients.add(addr)
                if msg_id == 0:
                    self.sock.sendto(natnet_server_info(self.version), addr)
            except (TimeoutError, BlockingIOError):
                pass
            except OSError:
                pass
            t = time.monotonic() - t0
            if t < k * period:
                continue
            k += 1
            to = [self.multicast] if self.multicast is not None else list(self.clients)
            if not self.sending or not to:
                continue
            x = self.speed_mps * t
            yaw = 0.0
            quat = (0.0, math.sin(yaw / 2), 0.0, math.cos(yaw / 2))  # about Motive's y (up)
            mid = int(t * 1e7)
            pkt = natnet_frame(
                k,
                [(self.body_id, (x, 0.5, 0.0), quat, self.tracking)],
                timestamp_s=t,
                stamps=(mid, mid + 20_000, mid + self.LATENCY_TICKS),
            )
            for c in to:
                try:
                    self.sock.sendto(pkt, c)
                    self.sent += 1
                except OSError:
                    pass


if __name__ == "__main__":
    # A simulated Motive server and ICS chain for `twin bridge` by hand (README, Real hardware):
    # prints the NatNet command port and the chain's pty, runs SECONDS, then what they got.
    import json
    import sys

    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    with NatNetServer(speed_mps=0.5) as srv, IcsChain() as chain:
        print(json.dumps({"natnet_port": srv.port, "pty": chain.name}), flush=True)
        time.sleep(seconds)
        pos = [p for _, _, p in chain.log if p]
        print(
            json.dumps(
                {
                    "frames_sent": srv.sent,
                    "ics_commands": len(chain.log),
                    "min_counts": min(pos, default=None),
                    "max_counts": max(pos, default=None),
                }
            ),
            flush=True,
        )
