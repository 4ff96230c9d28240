"""A model of the flight controller's accelerometer as the onboard computer reads it, for the
IMU-aided velocity estimator.

The plant's accelerometer (MuJoCo's, at the airframe's CG) is exact; a real MEMS part adds white
noise and a turn-on bias that wanders slowly.  ``ImuModel.read`` turns one exact reading into
what the estimator gets: specific force (body FLU, m/s^2) with that noise and bias, and the
attitude (body FLU to world) the autopilot reports with it (MAVLink ATTITUDE on hardware; here
the plant's, taken as exact: an attitude error of e rad tilts gravity into e * 9.8 m/s^2 of
horizontal acceleration, which the filter sees as bias).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

_US_PER_S = 1_000_000
# the twin's IMU noise: its own random stream of the flight's seed, default_rng((seed,
# IMU_STREAM)), so that the mocap's stream (default_rng(seed)) is unchanged by it
IMU_STREAM = 1
_BLOCK = 1024  # readings' draws made at once: the same stream as one reading at a time


class ImuConfig(BaseModel):
    """The accelerometer's noise and bias (``imu:`` of ``configs/estimation.yaml``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # white noise, m/s^2 per sqrt(Hz); per sample its std is this times sqrt(sample rate)
    accel_noise_density_mps2_rthz: Annotated[float, Field(ge=0.0, le=1.0)]
    # turn-on bias, std per axis, m/s^2 (drawn once per flight from the seed)
    accel_bias_std_mps2: Annotated[float, Field(ge=0.0, le=5.0)]
    # bias random walk, m/s^2 per sqrt(s)
    accel_bias_walk_mps2_rts: Annotated[float, Field(ge=0.0, le=1.0)]


@dataclass(slots=True)
class ImuSample:
    """One accelerometer reading: ``specific_force_flu_mps2`` (body FLU; +g up at rest) held
    from ``time_us`` until the next sample, with the attitude ``quat`` (w, x, y, z; body FLU to
    world) of the same instant.

    ``interval_us`` > 0: an autopilot's integrated reading instead, the mean specific force
    over the ``interval_us`` that end at ``time_us`` (stamped at its end on the autopilot's
    clock, PX4's sensor_combined and the built-in vehicle's HIGHRES_IMU): its change of velocity
    is the force times that interval, wherever its neighbours' stamps fall.  ``arrival_us``:
    when it reached the robot's computer (default ``time_us``), for a replay in the order the
    live loop had (``twin.onboard.estimator.run_series``)."""

    time_us: int
    specific_force_flu_mps2: np.ndarray
    quat: np.ndarray
    interval_us: int = 0
    arrival_us: int | None = None


class ImuModel:
    """Noise and bias on exact readings.  One bias per model (a flight), then a random walk;
    three normal draws per reading for the noise and three for the walk, so a seed gives the
    same stream whatever the figures."""

    def __init__(self, cfg: ImuConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self._rng = rng
        self._bias0 = cfg.accel_bias_std_mps2 * rng.standard_normal(3)  # the turn-on bias
        self._last_us: int | None = None
        # the draws of a block of readings (the same stream as one reading at a time), and
        # what they add to the readings from ``_next`` on at the interval ``_dt_us``
        self._draws = np.zeros((0, 6))
        self._offset = np.zeros((0, 3))
        self._bias = np.zeros((0, 3))
        self._next = 0
        self._dt_us = -1

    @property
    def bias_mps2(self) -> np.ndarray:
        """The bias of the latest reading (the turn-on bias before the first)."""
        return self._bias[self._next - 1] if self._next else self._bias0

    def _plan(self, dt_us: int) -> None:
        """Noise and bias walk of the block's remaining readings at the interval ``dt_us``."""
        cfg = self.cfg
        dt_s = dt_us / _US_PER_S
        walk = cfg.accel_bias_walk_mps2_rts * math.sqrt(dt_s) if dt_s > 0 else 0.0
        std = cfg.accel_noise_density_mps2_rthz / math.sqrt(dt_s) if dt_s > 0 else 0.0
        d = self._draws[self._next :]
        bias = self.bias_mps2 + np.cumsum(walk * d[:, 3:], axis=0)
        self._bias[self._next :] = bias
        self._offset[self._next :] = bias + std * d[:, :3]
        self._dt_us = dt_us

    def _advance(self, time_us: int) -> np.ndarray:
        """The noise and bias of the reading at ``time_us`` (the next of the stream)."""
        dt_us = time_us - self._last_us if self._last_us is not None else 0
        self._last_us = time_us
        if self._next == len(self._draws):
            bias = self.bias_mps2.copy()
            self._draws = self._rng.standard_normal((_BLOCK, 6))
            self._offset = np.zeros((_BLOCK, 3))
            self._bias = np.zeros((_BLOCK, 3))
            self._next = 0
            self._bias0 = bias
            self._dt_us = -1
        if dt_us != self._dt_us:
            self._plan(dt_us)
        offset = self._offset[self._next]
        self._next += 1
        return offset

    def read(self, time_us: int, specific_force_flu_mps2: np.ndarray, quat) -> ImuSample:
        """The reading of the exact specific force at ``time_us`` (samples must be newer than
        the last; the noise's std and the bias's step follow from the interval since it)."""
        f = specific_force_flu_mps2 + self._advance(time_us)
        return ImuSample(int(time_us), f, np.array(quat, dtype=float))

    def read_block(self, block: ImuBlock) -> None:
        """:meth:`read` of every reading of ``block`` at once, its exact specific force turned
        into the reading in place: the same stream as one reading at a time."""
        exact, t0, dt = block.specific_force_flu_mps2, block.time0_us, block.dt_us
        m, i = len(exact), 0
        while i < m:
            t = t0 + i * dt
            if (
                self._last_us is None
                or t - self._last_us != self._dt_us
                or self._next == len(self._draws)
            ):
                # what one reading at a time handles: the first, a new interval, new draws
                exact[i] += self._advance(t)
                i += 1
                continue
            k = min(m - i, len(self._draws) - self._next)
            exact[i : i + k] += self._offset[self._next : self._next + k]
            self._next += k
            i += k
            self._last_us = t0 + (i - 1) * dt


class ImuBlock:
    """Readings taken every ``dt_us`` from ``time0_us``: ``rows`` holds, per reading, the
    attitude (w, x, y, z; body FLU to world) and then, ``force_at`` columns on, the specific
    force (body FLU).  What an autopilot's IMU stream brings in one batch (HIGHRES_IMU with
    ATTITUDE_QUATERNION over MAVLink), and what the twin collects between two uses of the
    estimator: filled a row per physics step, given to the estimator when a frame or the
    policy needs it."""

    __slots__ = ("time0_us", "dt_us", "_rows", "_n", "_force_at")

    def __init__(self, capacity: int, width: int, force_at: int, dt_us: int) -> None:
        self._rows = np.zeros((capacity, width))
        self._force_at = force_at
        self.dt_us = dt_us
        self.clear()

    def clear(self) -> None:
        self._n = 0
        self.time0_us = 0

    def __len__(self) -> int:
        return self._n

    @property
    def full(self) -> bool:
        return self._n == len(self._rows)

    def add(self, time_us: int, row: np.ndarray) -> None:
        """One reading (``row``: the attitude and the specific force, laid out as above)."""
        n = self._n
        if n == 0:
            self.time0_us = time_us
        elif time_us != self.time0_us + n * self.dt_us:
            raise ValueError(f"IMU reading at {time_us} us is off the block's {self.dt_us} us grid")
        self._rows[n] = row
        self._n = n + 1

    @property
    def times_us(self) -> np.ndarray:
        return self.time0_us + self.dt_us * np.arange(self._n, dtype=np.int64)

    @property
    def quat(self) -> np.ndarray:
        return self._rows[: self._n, 0:4]

    @property
    def specific_force_flu_mps2(self) -> np.ndarray:
        a = self._force_at
        return self._rows[: self._n, a : a + 3]
