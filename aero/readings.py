"""What an autopilot reads, by name: a typed view of the readings array that
``aero.Quadrotor.fast_readings``, ``twin.cosim.plant.Plant.readings`` and a MAVLink vehicle's
telemetry lay out, and the one forward-speed function.

The array stays the controller's input (``aero.controller.FlightController.update`` reads it
compiled); everything else reads it through :class:`Readings`, so that no module outside this
one knows which index is the pitch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import overload

import numpy as np

# the layout: north, east, down (m), v_north, v_east, v_down (m/s), roll, pitch, yaw (rad),
# p, q, r (FRD rad/s), battery voltage (V) and current (A)
POS_NED = slice(0, 3)
VEL_NED = slice(3, 6)
ROLL, PITCH, YAW = 6, 7, 8
RATES_FRD = slice(9, 12)
P, Q, R = 9, 10, 11
BATTERY_V, BATTERY_A = 12, 13
N_READINGS = 14


@overload
def forward_speed(v_x: float, v_y: float, heading_rad: float) -> float: ...
@overload
def forward_speed(v_x: np.ndarray, v_y: np.ndarray, heading_rad: np.ndarray) -> np.ndarray: ...
def forward_speed(v_x, v_y, heading_rad):
    """A horizontal velocity's component along a heading (m/s).  The same formula in both of
    the project's frames: world (x, y, heading counter-clockwise from x) and NED (north, east,
    yaw clockwise from north).  Scalars, or arrays of headings (a recorded series)."""
    if isinstance(heading_rad, np.ndarray):
        return v_x * np.cos(heading_rad) + v_y * np.sin(heading_rad)
    return v_x * math.cos(heading_rad) + v_y * math.sin(heading_rad)


class Readings:
    """A view of one readings array (no copy: it follows the array).  NED position of the CG
    above the origin on the ground, NED velocity, Euler angles, FRD body rates, battery.
    Of an array, or of the tuple ``aero.Quadrotor.fast_readings`` returns."""

    __slots__ = ("array",)

    def __init__(self, array: np.ndarray | Sequence[float]):
        if len(array) != N_READINGS:
            raise ValueError(f"readings have {N_READINGS} values, not {len(array)}")
        self.array = array

    @property
    def position_ned_m(self) -> tuple[float, float, float]:
        a = self.array
        return float(a[0]), float(a[1]), float(a[2])

    @property
    def velocity_ned_mps(self) -> tuple[float, float, float]:
        a = self.array
        return float(a[3]), float(a[4]), float(a[5])

    @property
    def euler_rad(self) -> tuple[float, float, float]:
        """Roll, pitch, yaw (NED: yaw clockwise from north)."""
        a = self.array
        return float(a[ROLL]), float(a[PITCH]), float(a[YAW])

    @property
    def rates_frd_radps(self) -> tuple[float, float, float]:
        a = self.array
        return float(a[P]), float(a[Q]), float(a[R])

    @property
    def height_m(self) -> float:
        """The CG's height above the ground (up)."""
        return -float(self.array[2])

    @property
    def climb_rate_mps(self) -> float:
        """Vertical speed, up."""
        return -float(self.array[5])

    @property
    def roll_rad(self) -> float:
        return float(self.array[ROLL])

    @property
    def pitch_rad(self) -> float:
        return float(self.array[PITCH])

    @property
    def yaw_rad(self) -> float:
        return float(self.array[YAW])

    @property
    def pitch_rate_radps(self) -> float:
        return float(self.array[Q])

    @property
    def yaw_rate_radps(self) -> float:
        return float(self.array[R])

    @property
    def tilt_cos(self) -> float:
        """The cosine of the body's tilt from level (its z axis against the vertical)."""
        a = self.array
        return math.cos(a[ROLL]) * math.cos(a[PITCH])

    @property
    def battery_v(self) -> float:
        return float(self.array[BATTERY_V])

    @property
    def battery_a(self) -> float:
        return float(self.array[BATTERY_A])

    @property
    def forward_speed_mps(self) -> float:
        """The CG's velocity along its heading."""
        a = self.array
        return forward_speed(a[3], a[4], a[YAW])

    def copy(self) -> Readings:
        return Readings(self.array.copy())
