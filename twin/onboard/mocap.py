"""A motion-capture model of the OptiTrack Flex 3 set-up that tracks the robot's body.

It turns the true body pose into the frames a Motive rigid-body stream delivers: on a fixed
capture grid, late by the system latency, with white position and yaw noise, dropped frames
(single ones and bursts, as when the legs occlude markers) and outliers (marker swaps, ghost
markers). Use ``MocapModel`` inside the twin's clock loop and ``simulate`` on recorded poses.

Frames are in the twin's world frame (x forward, y left, z up; yaw counter-clockwise from x).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

_US_PER_S = 1_000_000


class MocapConfig(BaseModel):
    """Rate, latency, noise and fault rates of the motion-capture system (``mocap:``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    rate_hz: Annotated[int, Field(gt=0, le=10_000)]
    latency_s: Annotated[float, Field(ge=0.0, le=1.0)]
    position_noise_std_m: Annotated[float, Field(ge=0.0, le=0.1)]
    yaw_noise_std_rad: Annotated[float, Field(ge=0.0, le=1.0)]
    dropout_prob: Annotated[float, Field(ge=0.0, lt=1.0)]
    burst_prob: Annotated[float, Field(ge=0.0, lt=1.0)]
    burst_frames: tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]]
    outlier_prob: Annotated[float, Field(ge=0.0, lt=1.0)]
    outlier_magnitude_m: Annotated[float, Field(ge=0.0, le=10.0)]

    @field_validator("rate_hz")
    @classmethod
    def _whole_microseconds(cls, v: int) -> int:
        # DESIGN.md, Time: one master clock in integer microseconds; captures must fall on it
        if _US_PER_S % v:
            raise ValueError(
                f"the capture period 1/{v} s is not a whole number of microseconds (the master"
                " clock's unit); use a rate that divides 1000000"
            )
        return v

    @field_validator("latency_s")
    @classmethod
    def _latency_whole_microseconds(cls, v: float) -> float:
        # The twin also checks that it is a whole number of its physics steps.
        if abs(v * _US_PER_S - round(v * _US_PER_S)) > 1e-6:
            raise ValueError(
                f"{v} s is not a whole number of microseconds (the master clock's unit)"
            )
        return v

    @field_validator("burst_frames")
    @classmethod
    def _burst_range(cls, v: tuple[int, int]) -> tuple[int, int]:
        if v[0] > v[1]:
            raise ValueError(f"need [min, max] with min <= max (got {list(v)})")
        return v

    @property
    def period_us(self) -> int:
        """The capture period in integer microseconds."""
        return _US_PER_S // self.rate_hz

    @property
    def latency_us(self) -> int:
        """The latency from capture (mid-exposure) to arrival, in integer microseconds."""
        return round(self.latency_s * _US_PER_S)


@dataclass(frozen=True)
class MocapFrame:
    """One rigid-body frame of the stream.

    ``position_m`` and ``yaw_rad`` describe the body at ``capture_time_us``; the frame is
    available to a consumer from ``arrival_time_us``. An invalid frame (tracking lost) carries
    the last valid reported pose, as Motive holds an untracked rigid body at its last known
    pose: consumers must check ``valid``. ``outlier`` is ground truth for tests and logs only;
    a real stream does not have it and the estimator must not read it.
    """

    capture_time_us: int
    arrival_time_us: int
    position_m: np.ndarray
    yaw_rad: float
    valid: bool
    outlier: bool


class MocapModel:
    """The motion-capture system in the twin's clock loop.

    Each tick: ``if m.due(t): m.capture(t, pos, yaw)``, then ``for f in m.poll(t): ...``.
    ``capture`` draws everything random at capture time, a fixed number of draws per frame, so
    a seed gives the same stream whatever the fault rates. ``poll`` is O(1) when nothing
    arrives.
    """

    def __init__(self, cfg: MocapConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self._rng = rng
        self._period_us = cfg.period_us
        self._latency_us = cfg.latency_us
        self._queue: deque[MocapFrame] = deque()
        self._burst_left = 0  # frames still to drop in the current burst
        self._last_position_m = np.zeros(3)
        self._last_yaw_rad = 0.0

    def due(self, time_us: int) -> bool:
        """True when a capture happens at this tick (every capture period, exactly)."""
        return time_us % self._period_us == 0

    def capture(self, time_us: int, position_m: np.ndarray, yaw_rad: float) -> MocapFrame:
        """Capture the true pose at ``time_us``; the frame arrives ``latency`` later."""
        cfg = self.cfg
        gauss = self._rng.standard_normal(7)  # position noise (3), yaw noise, direction (3)
        u = self._rng.random(4)  # dropout, burst start, outlier, burst length
        if self._burst_left > 0:
            self._burst_left -= 1
            valid = False
        elif u[1] < cfg.burst_prob:
            lo, hi = cfg.burst_frames
            self._burst_left = lo + int(u[3] * (hi - lo + 1)) - 1  # this frame is the first
            valid = False
        else:
            valid = not (u[0] < cfg.dropout_prob)
        outlier = valid and u[2] < cfg.outlier_prob
        if valid:
            pos = np.asarray(position_m, dtype=float) + cfg.position_noise_std_m * gauss[:3]
            if outlier:
                # a marker swap or ghost marker: a jump of fixed size in a random direction
                pos += cfg.outlier_magnitude_m * gauss[4:] / np.linalg.norm(gauss[4:])
            yaw = _wrap(yaw_rad + cfg.yaw_noise_std_rad * gauss[3])
            self._last_position_m, self._last_yaw_rad = pos, yaw
        else:
            pos, yaw = self._last_position_m.copy(), self._last_yaw_rad
        frame = MocapFrame(time_us, time_us + self._latency_us, pos, yaw, valid, outlier)
        self._queue.append(frame)
        return frame

    def poll(self, time_us: int) -> list[MocapFrame]:
        """The frames whose arrival time has come, oldest first."""
        q = self._queue
        if not q or q[0].arrival_time_us > time_us:
            return []
        out = []
        while q and q[0].arrival_time_us <= time_us:
            out.append(q.popleft())
        return out


def simulate(
    times_us: Sequence[int] | np.ndarray,
    positions_m: np.ndarray,
    yaws_rad: Sequence[float] | np.ndarray,
    cfg: MocapConfig,
    rng: np.random.Generator,
) -> list[MocapFrame]:
    """The frames a recorded true trajectory would give, in capture order.

    Captures happen at the sample times that fall on the capture grid, so record at a rate that
    the capture rate divides (the twin's 1 kHz physics or 100 Hz log). Every captured frame is
    returned, including those that would arrive after the last sample.
    """
    model = MocapModel(cfg, rng)
    positions_m = np.asarray(positions_m, dtype=float)
    frames = []
    for i, t in enumerate(times_us):
        t = int(t)
        if model.due(t):
            frames.append(model.capture(t, positions_m[i], float(yaws_rad[i])))
    return frames


def _wrap(angle_rad: float) -> float:
    """Angle into [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
