"""The one place where frames are converted: NED / body FRD (MAVLink, JSBSim's local frame) and
the twin's MuJoCo world (x forward = north, y left, z up) with body FLU, plus quaternion helpers.

Quaternions are (w, x, y, z), Hamilton convention, rotating body vectors into the world:
``v_world = q * v_body * q^-1``.  Euler angles are the aerospace z-y-x (yaw, pitch, roll) set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Quat = tuple[float, float, float, float]
Vec = NDArray[np.float64]


def ned_to_world(v_ned: ArrayLike) -> Vec:
    """A vector in NED to the twin's z-up world (x north, y west, z up)."""
    n, e, d = v_ned  # unpacked, not np.asarray: these run every physics step
    return np.array([n, -e, -d])


def world_to_ned(v_world: ArrayLike) -> Vec:
    """A vector in the twin's z-up world to NED."""
    x, y, z = v_world  # unpacked, not np.asarray: these run every physics step
    return np.array([x, -y, -z])


def yaw_ned_to_world(yaw_ned_rad: float) -> float:
    """Heading clockwise from north (NED yaw) to counter-clockwise from the world's x (z up)."""
    return -yaw_ned_rad


def yaw_world_to_ned(yaw_world_rad: float) -> float:
    """Heading counter-clockwise from the world's x to NED yaw (the same involution)."""
    return -yaw_world_rad


def frd_to_flu(v_frd: ArrayLike) -> Vec:
    """A body vector from FRD (forward, right, down) to FLU (forward, left, up)."""
    x, y, z = v_frd  # unpacked, not np.asarray: these run every physics step
    return np.array([x, -y, -z])


def flu_to_frd(v_flu: ArrayLike) -> Vec:
    """A body vector from FLU to FRD."""
    x, y, z = v_flu  # unpacked, not np.asarray: these run every physics step
    return np.array([x, -y, -z])


def quat_ned_to_world(q_frd_to_ned: Sequence[float]) -> Quat:
    """Attitude FRD->NED to FLU->world.  Both frames flip y and z (a half turn about x), so
    R_world = C R_ned C with C = diag(1, -1, -1), which for the quaternion negates y and z."""
    w, x, y, z = q_frd_to_ned
    return (w, x, -y, -z)


def quat_world_to_ned(q_flu_to_world: Sequence[float]) -> Quat:
    """Attitude FLU->world to FRD->NED (the same involution)."""
    w, x, y, z = q_flu_to_world
    return (w, x, -y, -z)


def euler_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    """z-y-x Euler angles (rad) to a unit quaternion."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def quat_to_euler(q: Sequence[float]) -> tuple[float, float, float]:
    """Unit quaternion to z-y-x Euler angles (roll, pitch, yaw) in rad."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quat_mul(a: Sequence[float], b: Sequence[float]) -> Quat:
    """Hamilton product a * b."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_conj(q: Sequence[float]) -> Quat:
    w, x, y, z = q
    return (w, -x, -y, -z)


def quat_to_rotmat(q: Sequence[float]) -> Vec:
    """Rotation matrix R with v_world = R @ v_body."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_from_axes(xb: Sequence[float], yb: Sequence[float], zb: Sequence[float]) -> Quat:
    """Unit quaternion of the rotation whose matrix has the body axes (in the world frame) as
    its columns, by Shepperd's method (stable for every attitude)."""
    m00, m10, m20 = xb
    m01, m11, m21 = yb
    m02, m12, m22 = zb
    tr = m00 + m11 + m22
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        return (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    if m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        return ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    if m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        return ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
    return ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)


def quat_body_z(q: Sequence[float]) -> tuple[float, float, float]:
    """The body z axis in the world frame (third column of the rotation matrix), as floats:
    the controller needs it every step, without building the whole matrix."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


def quat_roll(q: Sequence[float]) -> float:
    """The roll angle (rad) of the z-y-x Euler set of ``q``."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def quat_yaw(w: float, x: float, y: float, z: float) -> float:
    """The yaw angle (rad) of the z-y-x Euler set of (w, x, y, z)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def rotate_many(quats: ArrayLike, vectors: ArrayLike) -> Vec:
    """:func:`rotate` for n quaternions (n, 4) and n vectors (n, 3), vectorised (recorders)."""
    w, x, y, z = np.asarray(quats, dtype=float).T
    vx, vy, vz = np.asarray(vectors, dtype=float).T
    return np.stack(
        [
            (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - w * z) * vy + 2 * (x * z + w * y) * vz,
            2 * (x * y + w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - w * x) * vz,
            2 * (x * z - w * y) * vx + 2 * (y * z + w * x) * vy + (1 - 2 * (x * x + y * y)) * vz,
        ],
        axis=1,
    )


def yaw_many(quats: ArrayLike) -> Vec:
    """:func:`quat_yaw` for n quaternions (n, 4), vectorised."""
    w, x, y, z = np.asarray(quats, dtype=float).T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def rotate(q: Sequence[float], v: ArrayLike) -> Vec:
    """Rotate a body vector into the world frame of ``q``."""
    return quat_to_rotmat(q) @ np.asarray(v, dtype=float)


# -- JSBSim's structural frame (x aft, y right, z up; origin at the airframe CG here) --------
def frd_to_structural(v_frd: ArrayLike) -> Vec:
    """A body FRD position to JSBSim's structural axes (same unit; x aft, y right, z up)."""
    x, y, z = v_frd  # unpacked, not np.asarray: these run every physics step
    return np.array([-x, y, -z])


def structural_to_frd(v_structural: ArrayLike) -> Vec:
    """JSBSim structural axes to body FRD (the same involution)."""
    x, y, z = np.asarray(v_structural, dtype=float)
    return np.array([-x, y, -z])


# -- OptiTrack Motive's global frame (right-handed, y up; x and z on the floor as the --------
# calibration square set them), Motive's x taken as the twin's forward
def motive_to_world(xyz_motive: ArrayLike) -> Vec:
    """Motive (y up) to the twin's world: ``(x, y, z)_twin = (x, -z, y)_Motive``; one vector
    (3,) or many (n, 3)."""
    xyz = np.asarray(xyz_motive, dtype=float)
    return np.stack([xyz[..., 0], -xyz[..., 2], xyz[..., 1]], axis=-1)


def world_to_motive(xyz_world: ArrayLike) -> Vec:
    """The twin's world to Motive (y up): ``(x, y, z)_Motive = (x, z, -y)_twin``."""
    xyz = np.asarray(xyz_world, dtype=float)
    return np.stack([xyz[..., 0], xyz[..., 2], -xyz[..., 1]], axis=-1)


def quat_motive_to_world(q_body_to_motive: Sequence[float]) -> Quat:
    """Attitude body->Motive (w, x, y, z) to body->world: the axis map of
    :func:`motive_to_world` on the vector part."""
    w, x, y, z = q_body_to_motive
    return (w, x, -z, y)


def quat_world_to_motive(q_body_to_world: Sequence[float]) -> Quat:
    """Attitude body->world to body->Motive (w, x, y, z), the inverse of
    :func:`quat_motive_to_world`."""
    w, x, y, z = q_body_to_world
    return (w, x, z, -y)


# -- geodetic to a local NED plane ---------------------------------------------------------
_WGS84_A_M = 6378137.0  # WGS84 semi-major axis (NIMA TR8350.2)
_WGS84_E2 = 6.69437999014e-3  # WGS84 first eccentricity squared (NIMA TR8350.2)


class LocalNed:
    """A local tangent plane at a geodetic origin: latitude/longitude/height to NED metres.

    First order in the offsets (meridian and prime-vertical radii at the origin): over the
    tens of metres the twin flies, the error is far below a millimetre.
    """

    __slots__ = ("lat0", "lon0", "h0", "r_north", "r_east")

    def __init__(self, lat0_rad: float, lon0_rad: float, h0_m: float):
        self.lat0, self.lon0, self.h0 = lat0_rad, lon0_rad, h0_m
        s = math.sin(lat0_rad)
        w = math.sqrt(1.0 - _WGS84_E2 * s * s)
        self.r_north = _WGS84_A_M * (1.0 - _WGS84_E2) / w**3 + h0_m  # meridian radius
        self.r_east = (_WGS84_A_M / w + h0_m) * math.cos(lat0_rad)  # prime vertical, projected

    def to_ned(self, lat_rad: float, lon_rad: float, h_m: float) -> tuple[float, float, float]:
        return (
            (lat_rad - self.lat0) * self.r_north,
            (lon_rad - self.lon0) * self.r_east,
            self.h0 - h_m,
        )

    def to_geodetic(self, north: float, east: float, down: float) -> tuple[float, float, float]:
        return (
            self.lat0 + north / self.r_north,
            self.lon0 + east / self.r_east,
            self.h0 - down,
        )


# -- the plant's edges, on floats (they run every physics step) -------------------------------
def velocity_flu_to_frd(v_flu: Sequence[float]) -> tuple[float, float, float]:
    """A body vector FLU to FRD, as floats (:func:`flu_to_frd` without the array)."""
    x, y, z = v_flu
    return float(x), float(-y), float(-z)


def wrench_frd_to_flu(w_frd: Sequence[float]) -> tuple[float, ...]:
    """Force and moment (six values) from body FRD to FLU, as floats."""
    fx, fy, fz, mx, my, mz = w_frd
    return fx, -fy, -fz, mx, -my, -mz


def readings_from_sensors(
    out: NDArray[np.float64],
    s: NDArray[np.float64],
    i_pos: int,
    i_vel: int,
    i_quat: int,
    i_rates: int,
) -> None:
    """A z-up world state, read from a sensor array at the given offsets (position, velocity,
    attitude quaternion FLU to world, body rates FLU), to a flight controller's NED readings,
    written into ``out[0:12]``: north, east, down (m), v_n, v_e, v_d (m/s), roll, pitch, yaw
    (rad), p, q, r (rad/s, FRD).  NED's origin is the world's.  Compiled with numba by
    :func:`compiled_readings_from_sensors` for the physics loop."""
    out[0] = s[i_pos]
    out[1] = -s[i_pos + 1]
    out[2] = -s[i_pos + 2]
    out[3] = s[i_vel]
    out[4] = -s[i_vel + 1]
    out[5] = -s[i_vel + 2]
    # quat_world_to_ned then quat_to_euler
    w, x, y, z = s[i_quat], s[i_quat + 1], -s[i_quat + 2], -s[i_quat + 3]
    out[6] = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    out[7] = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    out[8] = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    out[9] = s[i_rates]
    out[10] = -s[i_rates + 1]
    out[11] = -s[i_rates + 2]


_compiled_readings = None


def compiled_readings_from_sensors():
    """:func:`readings_from_sensors` compiled with numba (once per process, cached on disk)."""
    global _compiled_readings
    if _compiled_readings is None:
        import numba

        _compiled_readings = numba.njit(cache=True)(readings_from_sensors)
    return _compiled_readings


# WGS 84 (NIMA TR8350.2): semi-major axis and flattening.  The local tangent plane about a
# home point (the ground stations' and autopilots' small-area convention, as PX4's
# map_projection): metres north and east from the meridian and prime-vertical radii of
# curvature at the home latitude, good to millimetres over a flight's hundreds of metres.
_WGS84_A_M = 6378137.0
_WGS84_F = 1.0 / 298.257223563
_WGS84_E2 = _WGS84_F * (2.0 - _WGS84_F)


def _radii_m(lat_deg: float) -> tuple[float, float]:
    s = math.sin(math.radians(lat_deg))
    w = math.sqrt(1.0 - _WGS84_E2 * s * s)
    meridian = _WGS84_A_M * (1.0 - _WGS84_E2) / w**3
    prime_vertical = _WGS84_A_M / w
    return meridian, prime_vertical


def geodetic_to_ned(
    lat_deg: float, lon_deg: float, alt_m: float, home: tuple[float, float, float]
) -> tuple[float, float, float]:
    """Latitude, longitude (degrees) and altitude (m) to NED metres about ``home``
    (latitude, longitude, altitude of the NED origin)."""
    lat0, lon0, alt0 = home
    rm, rn = _radii_m(lat0)
    n = math.radians(lat_deg - lat0) * rm
    e = math.radians(lon_deg - lon0) * rn * math.cos(math.radians(lat0))
    return n, e, alt0 - alt_m


def ned_to_geodetic(
    n: float, e: float, d: float, home: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The inverse of :func:`geodetic_to_ned`."""
    lat0, lon0, alt0 = home
    rm, rn = _radii_m(lat0)
    lat = lat0 + math.degrees(n / rm)
    lon = lon0 + math.degrees(e / (rn * math.cos(math.radians(lat0))))
    return lat, lon, alt0 - d
