"""Servo commands out: the onboard loop's four joint targets to the legs' servos over serial, held
inside the joints' range (configs/legs.yaml ``model.joint_range_rad``) and moved no faster than
the servo can (``servo.no_load_speed_s_per_60deg``, KRS-2572HV 0.13 s/60 deg, times
``rate_limit_fraction``), on an ICS chain (``bridge.servos.IcsBus``) or through a
microcontroller (``bridge.servos.LineBus``).

``--servos``: ``ics:DEVICE[,BAUD]`` or ``line:DEVICE[,BAUD]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from bridge.config import ServoLinkConfig
from bridge.servos import BusResult, IcsBus, LineBus, open_port
from legs.config import LegsConfig
from twin.errors import InputError


def parse_spec(spec: str, default_baud: int) -> tuple[str, str, int]:
    """``PROTOCOL:DEVICE[,BAUD]`` -> (protocol, device, baud)."""
    proto, sep, rest = spec.partition(":")
    if not sep or proto not in ("ics", "line") or not rest:
        raise InputError(f"--servos: {spec!r}: expected ics:DEVICE[,BAUD] or line:DEVICE[,BAUD]")
    dev, sep, baud = rest.rpartition(",")
    if not sep:
        return proto, rest, default_baud
    if not baud.isdigit() or int(baud) <= 0:
        raise InputError(f"--servos: {spec!r}: the baud after ',' is not a positive number")
    return proto, dev, int(baud)


class ServoOutput:
    """The legs' servos.  :meth:`command` limits the targets, sends them and returns the bus's
    answer; ``sent_rad`` is what went out last."""

    def __init__(self, spec: str, cfg: ServoLinkConfig, legs: LegsConfig):
        self.cfg = cfg
        self.protocol, device, baud = parse_spec(spec, cfg.baud)
        self.device = device
        try:
            port = open_port(device, baud, cfg.reply_timeout_s, even_parity=self.protocol == "ics")
        except ValueError as exc:
            raise InputError(f"--servos: {exc}") from None
        ics = cfg.ics
        self.bus: IcsBus | LineBus = (
            IcsBus(port, ics.ids, echo=ics.echo) if self.protocol == "ics" else LineBus(port)
        )
        self.lo_rad, self.hi_rad = legs.model.joint_range_rad
        self.max_rate_radps = (
            math.pi / 3.0 / legs.servo.no_load_speed_s_per_60deg * cfg.rate_limit_fraction
        )
        self.signs = np.array(cfg.signs, dtype=float)
        self.offsets = np.array(cfg.offsets_rad, dtype=float)
        lo, hi = ics.range_counts
        self.counts_per_rad = (hi - lo) / math.radians(ics.travel_deg)
        self.sent_rad: np.ndarray | None = None
        self.reported_rad: list[float | None] = [None] * 4
        self._last_us: int | None = None
        self.commands = 0
        self.faults = 0
        self.last_error = ""

    # --- units ----------------------------------------------------------------------------
    def to_counts(self, joint_rad: np.ndarray) -> list[int]:
        ics = self.cfg.ics
        c = ics.centre_counts + self.signs * (joint_rad - self.offsets) * self.counts_per_rad
        lo, hi = ics.range_counts
        return [int(v) for v in np.clip(np.round(c), lo, hi)]

    def from_counts(self, counts: Sequence[int | None]) -> list[float | None]:
        ics = self.cfg.ics
        return [
            None if c is None else float((c - ics.centre_counts) / self.counts_per_rad / s + o)
            for c, s, o in zip(counts, self.signs, self.offsets, strict=True)
        ]

    # --- out ------------------------------------------------------------------------------
    def start(self, stand_rad: np.ndarray, now_us: int) -> None:
        """Where the legs are before the first command: the ICS servos' own answer to a
        free command (each is limp for one exchange, a fraction of a millisecond), else (a
        relay without feedback, or no answer) the stand posture the robot starts in."""
        self.sent_rad = np.array(stand_rad, dtype=float)
        self._last_us = now_us
        if isinstance(self.bus, IcsBus):
            stretch = self.cfg.ics.stretch
            if stretch is not None:  # the servos' holding gain, before they hold anything
                res = self.bus.set_stretch(stretch)
                if not res.ok or list(res.positions) != list(stretch):
                    raise InputError(
                        f"--servos: {self.device}: writing the stretch {list(stretch)}: "
                        f"{res.error or f'the servos wrote {res.positions}'}"
                    )
            res = self.bus.send([0] * len(self.cfg.ics.ids))
            got = self.from_counts(res.positions)
            if res.ok:
                self.sent_rad = np.array(got, dtype=float)
            self.reported_rad = got

    def limit(self, targets_rad: np.ndarray, now_us: int) -> np.ndarray:
        t = np.clip(targets_rad, self.lo_rad, self.hi_rad)
        if self.sent_rad is not None and self._last_us is not None:
            step = self.max_rate_radps * (now_us - self._last_us) * 1e-6
            t = np.clip(t, self.sent_rad - step, self.sent_rad + step)
        return t

    def command(self, targets_rad: np.ndarray, now_us: int) -> BusResult:
        t = self.limit(np.asarray(targets_rad, dtype=float), now_us)
        if isinstance(self.bus, IcsBus):
            res = self.bus.send(self.to_counts(t))
            self.reported_rad = self.from_counts(res.positions)
        else:
            res = self.bus.send([round(v * 1000.0) for v in t])
        self.sent_rad, self._last_us = t, now_us
        self.commands += 1
        if not res.ok:
            self.faults += 1
            self.last_error = res.error
        return res

    def close(self) -> None:
        self.bus.close()
