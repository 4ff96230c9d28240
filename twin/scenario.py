"""Scripted flights (``configs/scenarios/*.yaml``): a list of segments and the reference path
they make, sampled at the physics rate before the run so that the loop only looks it up.

The reference is the hip's (the legs' base): where it should be, how fast it should move along
its heading, and the heading.  Speed changes ramp at ``accel_mps2`` (the body has to pitch to
accelerate), height changes at ``climb_mps``, the heading at each segment's yaw rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

_Pos = Annotated[float, Field(gt=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Segment(_Strict):
    """One part of the flight.  ``legs``: ``policy`` walks (the policy in the loop), ``stand``
    holds the zero posture (servo targets 0, as before take-off and after the stop)."""

    name: str
    duration_s: _Pos
    speed_mps: Annotated[float, Field(ge=0.0, le=1.8)]  # the policy's range (legs.yaml v_max)
    yaw_rate_dps: Annotated[float, Field(ge=-90.0, le=90.0)] = 0.0
    height_offset_m: Annotated[float, Field(ge=-0.05, le=0.5)] = 0.0  # from the ride height
    legs: Literal["policy", "stand"] = "policy"


class Scenario(_Strict):
    name: str
    description: str
    accel_mps2: _Pos
    climb_mps: _Pos
    # left out of a segment's figures after a change of speed, height or yaw rate
    settle_s: Annotated[float, Field(ge=0.0)]
    segments: Annotated[list[Segment], Field(min_length=1)]

    @field_validator("segments")
    @classmethod
    def _names_unique(cls, v: list[Segment]) -> list[Segment]:
        names = [s.name for s in v]
        twice = next((n for n in names if names.count(n) > 1), None)
        if twice is not None:  # a flight's figures are reported, and checked, by segment name
            raise ValueError(f"segment name {twice!r} is used more than once")
        return v

    @property
    def duration_s(self) -> float:
        return sum(s.duration_s for s in self.segments)


@dataclass(frozen=True)
class Reference:
    """The reference sampled at every physics step (arrays of length ``n``), world frame
    (x forward at the start, y left, z up), hip point."""

    dt_s: float
    position_m: np.ndarray  # (n, 3)
    velocity_mps: np.ndarray  # (n, 3)
    speed_mps: np.ndarray  # (n,) along the heading
    yaw_rad: np.ndarray  # (n,) counter-clockwise from x
    segment: np.ndarray  # (n,) index into scenario.segments
    steady: np.ndarray  # (n,) bool: speed and height at the segment's value for settle_s
    stand: np.ndarray  # (n,) bool: legs hold the zero posture

    @property
    def n(self) -> int:
        return len(self.segment)

    def head(self, n: int) -> Reference:
        """The first ``n`` steps."""
        return Reference(
            self.dt_s,
            self.position_m[:n],
            self.velocity_mps[:n],
            self.speed_mps[:n],
            self.yaw_rad[:n],
            self.segment[:n],
            self.steady[:n],
            self.stand[:n],
        )


def _ramp(x: float, target: float, step: float) -> float:
    return min(x + step, target) if target > x else max(x - step, target)


def reference(
    scenario: Scenario, ride_height_m: float, dt_s: float, walk_offset_m: float = 0.0
) -> Reference:
    """Sample the scenario's reference at ``dt_s`` (the physics step); ``walk_offset_m``: the
    hip's height off the ride height in the segments where the legs walk (the walking mode's
    rig height, ``AutopilotConfig.walk_height_offset_m``), reached at the climb rate."""
    counts = [round(s.duration_s / dt_s) for s in scenario.segments]
    n = sum(counts)
    seg = np.repeat(np.arange(len(counts)), counts)
    pos = np.zeros((n, 3))
    vel = np.zeros((n, 3))
    speed = np.zeros(n)
    yaw = np.zeros(n)
    steady = np.zeros(n, dtype=bool)
    stand = np.zeros(n, dtype=bool)
    x = y = 0.0
    z = ride_height_m + scenario.segments[0].height_offset_m
    v = psi = 0.0
    rate = math.radians(scenario.segments[0].yaw_rate_dps)
    dv, dz = scenario.accel_mps2 * dt_s, scenario.climb_mps * dt_s
    settle_n = round(scenario.settle_s / dt_s)
    since_change = 0
    for k in range(n):
        s = scenario.segments[seg[k]]
        z_target = (
            ride_height_m + s.height_offset_m + (walk_offset_m if s.legs == "policy" else 0.0)
        )
        v_prev, z_prev, rate_prev = v, z, rate
        v = _ramp(v, s.speed_mps, dv)
        z = _ramp(z, z_target, dz)
        rate = math.radians(s.yaw_rate_dps)
        psi += rate * dt_s
        c, si = math.cos(psi), math.sin(psi)
        x += v * c * dt_s
        y += v * si * dt_s
        # a turn's start or reversal at the same speed settles as a change of speed does
        settled = v == v_prev == s.speed_mps and z == z_prev == z_target and rate == rate_prev
        since_change = since_change + 1 if settled else 0
        pos[k] = (x, y, z)
        vel[k] = (v * c, v * si, (z - z_prev) / dt_s)
        speed[k] = v
        yaw[k] = psi
        steady[k] = since_change > settle_n
        stand[k] = s.legs == "stand"
    return Reference(dt_s, pos, vel, speed, yaw, seg, steady, stand)
