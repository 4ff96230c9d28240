"""MAVLink links (pymavlink connection strings), MAVLink 2 signing, and the telemetry log.

The log is a ``.tlog`` as MAVProxy writes it: each message's bytes after an 8-byte big-endian
timestamp in microseconds since the Unix epoch; ``mavutil.mavlink_connection(path)`` and
MAVProxy's tools read it.
"""

from __future__ import annotations

import hashlib
import os
import struct
import time
from pathlib import Path

# MAVLink 2 (signing, extension fields): pymavlink picks its wire version when it is imported
os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

_TLOG_STAMP = struct.Struct(">Q")
# what pymavlink's parser expects before it has read a header (its own initial value)
_MIN_FRAME = mavutil.mavlink.HEADER_LEN_V1 + 2


def passphrase_key(passphrase: str) -> bytes:
    """The 32-byte signing key of a passphrase, as MAVProxy's ``signing key`` makes it."""
    return hashlib.sha256(passphrase.encode("ascii")).digest()


class TLog:
    """Every message both ways, stamped with the wall clock."""

    def __init__(self, path: Path):
        self.path = path
        self._f = open(path, "wb")  # noqa: SIM115 (closed by close())
        self.count = 0

    def write(self, buf: bytes | bytearray) -> None:
        self._f.write(_TLOG_STAMP.pack(int(time.time() * 1e6)))
        self._f.write(buf)
        self.count += 1

    def flush(self) -> None:
        self._f.flush()

    def close(self) -> None:
        self._f.close()


class Link:
    """One pymavlink connection.  ``key``: sign what goes out and accept only messages signed
    with it (MAVLink 2 signing); the rejected are counted.  ``baud``: a serial device's."""

    def __init__(
        self,
        url: str,
        system_id: int,
        component_id: int,
        key: bytes | None,
        *,
        baud: int = 115200,  # pymavlink's default
    ):
        self.url = url
        try:
            self.conn = mavutil.mavlink_connection(
                url,
                baud=baud,
                source_system=system_id,
                source_component=component_id,
                autoreconnect=True,
                dialect="ardupilotmega",
            )
        except (OSError, ValueError) as exc:
            raise ValueError(f"{url}: {exc}") from exc
        self.mav = self.conn.mav
        self._datagrams = isinstance(self.conn, mavutil.mavudp)
        # the link's own checks on what comes in (bad CRC, bad signature) are ours to count
        self.mav.robust_parsing = True
        self.rejected_unsigned = 0
        if key is not None:
            self.conn.setup_signing(
                key, sign_outgoing=True, allow_unsigned_callback=self._allow_unsigned
            )

    def _allow_unsigned(self, _mav, msg_id: int) -> bool:
        # RADIO_STATUS may come unsigned from a radio (as ArduPilot allows); nothing else
        if msg_id == mavutil.mavlink.MAVLINK_MSG_ID_RADIO_STATUS:
            return True
        self.rejected_unsigned += 1
        return False

    def recv(self) -> list:
        """The messages waiting now (BAD_DATA for what did not parse)."""
        if not self._datagrams:
            out = []
            while (m := self.conn.recv_msg()) is not None:
                out.append(m)
            return out
        # UDP: a MAVLink frame never spans datagrams, so each is parsed alone; a truncated or
        # lying length field cannot swallow the frames of the next one (as a stream parser's
        # carried-over state would)
        conn, mav = self.conn, self.mav
        out = []
        while data := conn.recv():
            mav.buf, mav.buf_index = bytearray(), 0
            mav.expected_length = _MIN_FRAME
            for m in mav.parse_buffer(data) or ():
                if m.get_type() != "BAD_DATA":
                    conn.post_message(m)
                out.append(m)
        mav.buf, mav.buf_index = bytearray(), 0
        mav.expected_length = _MIN_FRAME
        return out

    def close(self) -> None:
        self.conn.close()
