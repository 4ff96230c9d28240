"""Servo buses out of the robot's computer, over a serial port (pyserial).

``IcsBus``: Kondo's ICS 3.5 on a daisy chain of KRS servos (Kondo ICS 3.5 software manual,
command reference: the position command).  The host sends three bytes, ``CMD = 0x80 | id``
(id 0-31), ``POS_H = pos >> 7`` and ``POS_L = pos & 0x7F`` (7 bits each; pos 3500-11500, 7500 the
centre, 0 frees the servo); the servo answers three bytes, ``0x00 | id`` (the command with bit 7
clear) and its current position as two 7-bit halves.  The stretch (the holding gain) is written
with ``0xC0 | id``, sub-command ``0x01`` and the value 1-127, answered ``0x40 | id``, ``0x01``
and the value (Kondo's ICS library for Arduino, ``setStrc``).  On the single-wire half-duplex
bus the host hears its own three bytes first (the echo).  8 data bits, even parity, 1 stop bit,
at 115200, 625000 or 1250000 baud.

``LineBus``: the paper's set-up, a microcontroller relaying positions to the servos, as one
line of ASCII per command: ``J <seq> <a1> <a2> <a3> <a4>\\n`` with the four joint targets in
integer milliradians (hip_L knee_L hip_R knee_R), answered ``A <seq>\\n``.

A bus sends one set of targets per call and says whether the servos answered as the protocol
says; what to do on a fault is its user's (``twin.hardware.servo_out``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import serial

ICS_POSITION = 0x80  # command bits 0b100xxxxx: position; the id in the low 5 bits
ICS_WRITE = 0xC0  # 0b110xxxxx: write a parameter (the sub-command next, then its value)
ICS_SC_STRETCH = 0x01  # the stretch: the holding gain, 1 (weak) to 127 (strong)
ICS_ID_MASK = 0x1F
ICS_FREE = 0  # position 0: torque off, the servo answers with its position
_WRITE_TIMEOUT_S = 0.1


def ics_position_command(servo_id: int, pos: int) -> bytes:
    if not 0 <= servo_id <= ICS_ID_MASK:
        raise ValueError(f"ICS id {servo_id} outside 0-31")
    if not (pos == ICS_FREE or 3500 <= pos <= 11500):
        raise ValueError(f"ICS position {pos} outside 3500-11500 (or 0, free)")
    return bytes((ICS_POSITION | servo_id, (pos >> 7) & 0x7F, pos & 0x7F))


def ics_stretch_command(servo_id: int, stretch: int) -> bytes:
    """Write the servo's stretch (Kondo ICS 3.5: ``0xC0 | id``, sub-command 1, the value)."""
    if not 0 <= servo_id <= ICS_ID_MASK:
        raise ValueError(f"ICS id {servo_id} outside 0-31")
    if not 1 <= stretch <= 127:
        raise ValueError(f"ICS stretch {stretch} outside 1-127")
    return bytes((ICS_WRITE | servo_id, ICS_SC_STRETCH, stretch))


def ics_parse_write_reply(reply: bytes, command: bytes) -> int:
    """The value a servo reports it wrote: its answer is the command with bit 7 clear, the
    same sub-command and the value; ValueError if it is not that answer."""
    if len(reply) != 3:
        raise ValueError(f"ICS reply of {len(reply)} bytes, 3 expected")
    if reply[0] != command[0] & 0x7F or reply[1] != command[1] or reply[2] > 0x7F:
        raise ValueError(f"ICS reply {reply.hex()} does not answer {command.hex()}")
    return reply[2]


def ics_parse_reply(reply: bytes, servo_id: int) -> int:
    """The position in a servo's 3-byte answer to a position command; ValueError if it is not
    that servo's answer."""
    if len(reply) != 3:
        raise ValueError(f"ICS reply of {len(reply)} bytes, 3 expected")
    if reply[0] != (servo_id & ICS_ID_MASK) or reply[1] > 0x7F or reply[2] > 0x7F:
        raise ValueError(f"ICS reply {reply.hex()} is not servo {servo_id}'s")
    return (reply[1] << 7) | reply[2]


@dataclass
class BusResult:
    ok: bool
    positions: list[int | None]  # what each servo reported (ICS), None where it did not
    error: str = ""


def open_port(device: str, baud: int, timeout_s: float, *, even_parity: bool) -> serial.Serial:
    """A serial port for a bus (ValueError naming the device when it cannot be opened)."""
    try:
        return serial.Serial(
            device,
            baud,
            bytesize=serial.EIGHTBITS,
            parity=serial.PARITY_EVEN if even_parity else serial.PARITY_NONE,
            stopbits=serial.STOPBITS_ONE,
            timeout=timeout_s,
            # a write only fills the driver's buffer: its timeout is a stuck port, not a reply
            write_timeout=_WRITE_TIMEOUT_S,
        )
    except (serial.SerialException, OSError, ValueError) as exc:
        raise ValueError(f"{device}: {exc}") from exc


class IcsBus:
    """Position commands to the servos ``ids`` on one ICS chain, one after the other; each
    waits for its answer (``timeout_s``) before the next goes out."""

    def __init__(self, port: serial.Serial, ids: Sequence[int], *, echo: bool):
        self.port, self.ids, self.echo = port, list(ids), echo

    def send(self, counts: Sequence[int]) -> BusResult:
        cmds = [
            ics_position_command(sid, int(pos)) for sid, pos in zip(self.ids, counts, strict=True)
        ]
        return self._exchange(cmds, lambda reply, cmd: ics_parse_reply(reply, cmd[0] & ICS_ID_MASK))

    def set_stretch(self, stretch: Sequence[int]) -> BusResult:
        """Write each servo's stretch (its holding gain); ``positions`` holds the values the
        servos report they wrote."""
        cmds = [ics_stretch_command(sid, int(v)) for sid, v in zip(self.ids, stretch, strict=True)]
        return self._exchange(cmds, ics_parse_write_reply)

    def _exchange(self, cmds: list[bytes], parse) -> BusResult:
        try:
            return self._send(cmds, parse)
        except serial.SerialException as exc:  # a stuck or vanished port is a fault too
            return BusResult(False, [None] * len(self.ids), f"serial port: {exc}")

    def _send(self, cmds: list[bytes], parse) -> BusResult:
        port = self.port
        answers: list[int | None] = []
        error = ""
        for sid, cmd in zip(self.ids, cmds, strict=True):
            port.reset_input_buffer()
            port.write(cmd)
            want = 6 if self.echo else 3
            got = port.read(want)
            if len(got) < want:
                error = error or f"servo {sid}: {len(got)} of {want} bytes before the timeout"
                answers.append(None)
                continue
            if self.echo and got[:3] != cmd:
                error = error or f"servo {sid}: echo {got[:3].hex()} is not {cmd.hex()}"
                answers.append(None)
                continue
            try:
                answers.append(parse(got[-3:], cmd))
            except ValueError as exc:
                error = error or str(exc)
                answers.append(None)
        return BusResult(not error, answers, error)

    def close(self) -> None:
        self.port.close()


class LineBus:
    """Targets as lines to a microcontroller that relays them to the servos."""

    def __init__(self, port: serial.Serial):
        self.port = port
        self.seq = 0

    def send(self, targets_mrad: Sequence[int]) -> BusResult:
        try:
            return self._send(targets_mrad)
        except serial.SerialException as exc:
            return BusResult(False, [None] * len(targets_mrad), f"serial port: {exc}")

    def _send(self, targets_mrad: Sequence[int]) -> BusResult:
        self.seq = (self.seq + 1) % 10_000
        line = "J {} {}\n".format(self.seq, " ".join(str(int(v)) for v in targets_mrad))
        self.port.reset_input_buffer()
        self.port.write(line.encode("ascii"))
        reply = self.port.readline()
        none: list[int | None] = [None] * len(targets_mrad)
        if not reply.endswith(b"\n"):
            return BusResult(False, none, f"no answer to J {self.seq} before the timeout")
        if reply.strip() != f"A {self.seq}".encode():
            return BusResult(False, none, f"answer {reply.strip()!r} to J {self.seq}")
        return BusResult(True, none)

    def close(self) -> None:
        self.port.close()
