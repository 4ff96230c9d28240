"""A multicopter flight controller shaped like PX4's cascade, run at the physics rate.

position (P) -> velocity (PID) -> acceleration and thrust -> attitude (quaternion P, as
mc_att_control) -> body rates (PID, as mc_rate_control) -> mixer -> ESC duties.
Modes enter the cascade at the matching level: ``POSITION``, ``VELOCITY``, ``ATTITUDE``,
``RATE``.

The cascade is compiled with numba, as PyFlyt compiles its motors: the controller's state lives
in one float64 array, its gains, limits and mixer in another, and one kernel (:func:`_update`)
runs the whole cascade on them.  :class:`FlightController` is the Python face of those arrays.
The kernels are plain Python until the first controller is built, which imports numba and
compiles them (``cache=True``: later processes load them from ``__pycache__``), so importing
this module stays cheap.  Each compiled kernel keeps its source as ``.py_func``.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from aero.config import ControllerConfig
from aero.frames import euler_to_quat as _euler_to_quat
from aero.frames import quat_body_z as _quat_body_z
from aero.frames import quat_from_axes as _quat_from_axes
from aero.frames import quat_mul as _quat_mul
from aero.quadrotor import G0_MPS2, N_ROTORS, VehicleParams
from aero.readings import N_READINGS, Readings

Vec3 = tuple[float, float, float]
F64Array = NDArray[np.float64]


class Mode(Enum):
    RATE = "rate"
    ATTITUDE = "attitude"
    VELOCITY = "velocity"
    POSITION = "position"


@dataclass
class Setpoint:
    """What the cascade should hold.  Fields that a mode does not use are ignored.

    ``yaw_rad`` None holds the yaw the vehicle had when armed (or last commanded).
    ``thrust_n`` None in RATE/ATTITUDE mode gives the hover thrust, tilt-compensated.
    ``velocity_ned_mps`` is the setpoint in VELOCITY mode and a feed-forward in POSITION mode.
    ``ground_contact`` (POSITION and VELOCITY modes): the vehicle stands on the ground with the
    thrust still on, as PX4's ``flying_but_ground_contact``: the horizontal velocity setpoint
    is zero and the horizontal velocity and body-rate integrators hold (reset them when the
    contact begins: :meth:`FlightController.reset_ground_integrators`), so that they do not
    wind up against the ground's friction and tilt the vehicle off its feet.  Height is
    controlled as usual.
    ``weight_support`` (POSITION and VELOCITY modes): the walking mode, a body-weight-support
    rig rather than a height hold.  The collective carries only the configured share of the
    weight (:meth:`FlightController.set_weight_support`) plus a spring-damper about the height
    setpoint with the mode's own gains, without the vertical integrator (which would take the
    legs' share back); the legs carry the rest.  Off by default; horizontal control as usual.
    """

    mode: Mode = Mode.POSITION
    position_ned_m: Vec3 = (0.0, 0.0, 0.0)
    velocity_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    yaw_rad: float | None = None
    rates_frd_radps: Vec3 = (0.0, 0.0, 0.0)
    thrust_n: float | None = None
    ground_contact: bool = False
    weight_support: bool = False


# N and N m: far above the rounding of the allocation round trip (1e-15 of ~10 N), far below
# any torque that matters (PX4 uses FLT_EPSILON on the same difference)
_ALLOC_TOL = 1e-9

# -- the arrays' layouts (module constants: numba folds them into the compiled code) ---------
# readings: aero.readings' layout (Quadrotor.fast_readings), read by index in the kernels alone

# setpoint: the mode's code, then the Setpoint's fields; a flag of 1 marks a field given
_MODE_RATE, _MODE_ATTITUDE, _MODE_VELOCITY, _MODE_POSITION = 0.0, 1.0, 2.0, 3.0
SP_MODE = 0
SP_POS = 1  # 3, NED m
SP_VEL = 4  # 3, NED m/s
SP_ROLL = 7  # rad
SP_PITCH = 8  # rad
SP_YAW = 9  # rad
SP_YAW_GIVEN = 10
SP_RATES = 11  # 3, FRD rad/s
SP_THRUST = 14  # N
SP_THRUST_GIVEN = 15
SP_GROUND = 16  # 1.0: ground contact (Setpoint.ground_contact)
SP_WEIGHT_SUPPORT = 17  # 1.0: the walking mode (Setpoint.weight_support)
N_SETPOINT = 18
_PACK_READINGS = struct.Struct(f"{N_READINGS}d").pack_into
_PACK_SETPOINT = struct.Struct(f"{N_SETPOINT}d").pack_into

# state: what the cascade carries from one step to the next, and what it last commanded
S_I_RATE = 0  # 3, rate integrators, rad/s^2 FRD
S_I_VEL = 3  # 3, velocity integrators, m/s^2 NED
S_RATE_PREV = 6  # 3, last measured rates (for the derivative)
S_RATE_D = 9  # 3, filtered rate derivative
S_VEL_PREV = 12  # 3
S_VEL_D = 15  # 3
S_RATE_PREV_SET = 18  # 0 until the first step after arming: no derivative kick
S_VEL_PREV_SET = 19
# what the mixer could not allocate last step, per axis and direction (roll, pitch, yaw), as
# PX4's control_allocator_status feeds mc_rate_control; 1.0 true, 0.0 false
S_SAT_POS = 20  # 3
S_SAT_NEG = 23  # 3
S_SAT_THRUST = 26  # +1 collective short of the demand, -1 above it
S_YAW_HOLD = 27  # rad
S_POS_HOLD = 28  # 3, NED m
S_THRUST = 31  # N, the collective the rotors give
S_ROTOR_THRUST = 32  # 4, N
S_ATT_SP = 36  # 4, quaternion (w, x, y, z)
S_RATE_SP = 40  # 3, FRD rad/s
S_ACCEL_SP = 43  # 3, NED m/s^2
S_THRUST_SP = 46  # N, the collective the cascade asked of the mixer
N_STATE = 47

# params: gains and limits (config), vehicle figures, and what follows from them
P_DT = 0  # s
P_MASS = 1  # kg, the thrust feed-forward's mass
P_INERTIA = 2  # 3, kg m^2
P_RATE_P = 5  # 3
P_RATE_I = 8  # 3
P_RATE_D = 11  # 3
P_RATE_I_LIM = 14  # 3
P_RATE_MAX = 17  # 3, rad/s
P_A_RATE_D = 20  # low-pass coefficient of the rate derivative
P_ATT_P = 21  # 3
P_YAW_WEIGHT = 24
P_VEL_P_XY = 25
P_VEL_I_XY = 26
P_VEL_D_XY = 27
P_VEL_P_Z = 28
P_VEL_I_Z = 29
P_VEL_D_Z = 30
P_VEL_I_LIM = 31
P_A_VEL_D = 32
P_POS_P_XY = 33
P_POS_P_Z = 34
P_TILT_MAX = 35  # rad
P_COS_TILT_MAX = 36
P_SIN_TILT_MAX = 37
P_ACCEL_MAX_XY = 38  # m/s^2: the acceleration limit and the tilt limit (tan(tilt) g)
P_SPEED_MAX_XY = 39
P_CLIMB_MAX = 40
P_DESCENT_MAX = 41
P_MIN_ROTOR_FRAC = 42
P_KE = 43  # V s/rad
P_R_MOTOR = 44  # ohm
P_I0 = 45  # A
P_K_THRUST = 46  # N / (rad/s)^2
P_K_TORQUE = 47  # N m / (rad/s)^2
P_R_BATT = 48  # ohm
P_R_EFF = 49  # ohm: a motor's resistance plus its share of the pack's, all four at full duty
P_B = 50  # 16, row-major: [T, tau_x, tau_y, tau_z] = B @ rotor thrusts
P_BINV = 66  # 16, row-major
P_TORQUE_FF = 82  # 3, N m FRD: a known steady moment to hold (FlightController.torque_feedforward)
# the walking mode (Setpoint.weight_support, FlightController.set_weight_support)
P_WS_SHARE = 85  # share of the weight the collective carries, 0..1
P_WS_POS_P_Z = 86  # 1/s, height error to vertical velocity
P_WS_VEL_P_Z = 87  # 1/s, vertical velocity error to acceleration
N_PARAMS = 88


def _lpf_alpha(cutoff_hz: float, dt: float) -> float:
    """First-order low-pass coefficient for a discrete filter y += a (x - y)."""
    rc = 1.0 / (2.0 * math.pi * cutoff_hz)
    return dt / (rc + dt)


# -- the kernels: plain floats and the arrays above, nothing numba cannot compile ------------
def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _position(p: F64Array, r: F64Array, sp: F64Array, walk: bool) -> tuple[float, float, float]:
    """Position error to a velocity setpoint (NED), the feed-forward added, speed-limited;
    ``walk``: the walking mode's height gain."""
    vx = p[P_POS_P_XY] * (sp[SP_POS] - r[0]) + sp[SP_VEL]
    vy = p[P_POS_P_XY] * (sp[SP_POS + 1] - r[1]) + sp[SP_VEL + 1]
    p_z = p[P_WS_POS_P_Z] if walk else p[P_POS_P_Z]
    vz = p_z * (sp[SP_POS + 2] - r[2]) + sp[SP_VEL + 2]
    n = math.hypot(vx, vy)
    v_max = p[P_SPEED_MAX_XY]
    if n > v_max:
        vx, vy = vx * v_max / n, vy * v_max / n
    vz = _clamp(vz, -p[P_CLIMB_MAX], p[P_DESCENT_MAX])
    return (vx, vy, vz)


def _velocity(
    s: F64Array,
    p: F64Array,
    r: F64Array,
    vsx: float,
    vsy: float,
    vsz: float,
    ground: bool,
    walk: bool,
) -> tuple[float, float, float]:
    """Velocity PID (derivative on the measurement) to an acceleration setpoint (NED);
    ``ground``: the horizontal integrators hold (see ``Setpoint.ground_contact``); ``walk``:
    the vertical axis is the walking mode's P loop, its integrator held and left out."""
    dt = p[P_DT]
    if s[S_VEL_PREV_SET] == 0.0:
        for k in range(3):
            s[S_VEL_PREV + k] = r[3 + k]
        s[S_VEL_PREV_SET] = 1.0
    a = p[P_A_VEL_D]
    for k in range(3):
        v = r[3 + k]
        s[S_VEL_D + k] += a * ((v - s[S_VEL_PREV + k]) / dt - s[S_VEL_D + k])
        s[S_VEL_PREV + k] = v
    ex, ey, ez = vsx - r[3], vsy - r[4], vsz - r[5]
    p_xy = p[P_VEL_P_XY]
    ax = p_xy * ex + s[S_I_VEL] - p[P_VEL_D_XY] * s[S_VEL_D]
    ay = p_xy * ey + s[S_I_VEL + 1] - p[P_VEL_D_XY] * s[S_VEL_D + 1]
    if walk:
        az = p[P_WS_VEL_P_Z] * ez
    else:
        az = p[P_VEL_P_Z] * ez + s[S_I_VEL + 2] - p[P_VEL_D_Z] * s[S_VEL_D + 2]
    a_max = p[P_ACCEL_MAX_XY]
    n = math.hypot(ax, ay)
    if n <= a_max:
        axl, ayl = ax, ay
    else:
        axl, ayl = ax * a_max / n, ay * a_max / n
    # anti-windup as PX4's velocity control: integrate the error less what the limit cut
    exl = ex - (ax - axl) / p_xy
    eyl = ey - (ay - ayl) / p_xy
    il = p[P_VEL_I_LIM]
    if not ground:
        s[S_I_VEL] = _clamp(s[S_I_VEL] + p[P_VEL_I_XY] * exl * dt, -il, il)
        s[S_I_VEL + 1] = _clamp(s[S_I_VEL + 1] + p[P_VEL_I_XY] * eyl * dt, -il, il)
    # z: stop integrating into a saturated collective (NED: ez < 0 asks for more thrust)
    sat = s[S_SAT_THRUST]
    if not walk and not ((sat > 0.0 and ez < 0.0) or (sat < 0.0 and ez > 0.0)):
        s[S_I_VEL + 2] = _clamp(s[S_I_VEL + 2] + p[P_VEL_I_Z] * ez * dt, -il, il)
    s[S_ACCEL_SP] = axl
    s[S_ACCEL_SP + 1] = ayl
    s[S_ACCEL_SP + 2] = az
    return (axl, ayl, az)


def _thrust_attitude(
    p: F64Array, yaw: float, ax: float, ay: float, az: float, g_share: float
) -> tuple[float, float, float, float, float]:
    """Acceleration setpoint (NED) to attitude (w, x, y, z) and collective thrust, as PX4's
    ``_accelerationControl`` and ``bodyzToAttitude``; the collective holds ``g_share`` of
    gravity (1 but in the walking mode)."""
    zx, zy, zz = -ax, -ay, G0_MPS2
    n = math.sqrt(zx * zx + zy * zy + zz * zz)
    zx, zy, zz = zx / n, zy / n, zz / n
    tilt = math.acos(_clamp(zz, -1.0, 1.0))
    if tilt > p[P_TILT_MAX]:
        k = p[P_SIN_TILT_MAX] / math.hypot(zx, zy)
        zx, zy, zz = zx * k, zy * k, p[P_COS_TILT_MAX]
    # zz >= cos(tilt limit) > 0 here
    thrust = max(p[P_MASS] * (g_share * G0_MPS2 - az) / zz, 0.0)
    cx, cy = math.cos(yaw), math.sin(yaw)
    # y_b = z_b x x_c with x_c = (cos yaw, sin yaw, 0), then x_b = y_b x z_b
    yx, yy, yz = -zz * cy, zz * cx, zx * cy - zy * cx
    ny = math.sqrt(yx * yx + yy * yy + yz * yz)
    yx, yy, yz = yx / ny, yy / ny, yz / ny
    xx, xy, xz = yy * zz - yz * zy, yz * zx - yx * zz, yx * zy - yy * zx
    qw, qx, qy, qz = _quat_from_axes((xx, xy, xz), (yx, yy, yz), (zx, zy, zz))
    return (qw, qx, qy, qz, thrust)


def _attitude(
    p: F64Array, r: F64Array, dw: float, dx: float, dy: float, dz: float
) -> tuple[float, float, float]:
    """PX4 mc_att_control: reduced attitude first, yaw mixed in with ``yaw_weight``; the
    desired attitude (dw, dx, dy, dz) to a body-rate setpoint (FRD)."""
    qw, qx, qy, qz = _euler_to_quat(r[6], r[7], r[8])
    # body z axes (third column of R) of the current and the desired attitude
    ex, ey, ez = _quat_body_z((qw, qx, qy, qz))
    edx, edy, edz = _quat_body_z((dw, dx, dy, dz))
    # shortest rotation taking ez to ezd (in the world frame)
    cx = ey * edz - ez * edy
    cy = ez * edx - ex * edz
    cz = ex * edy - ey * edx
    dot = ex * edx + ey * edy + ez * edz
    w = 1.0 + dot
    if w < 1e-6:  # z axes opposite: the shortest rotation is undefined (PX4 does the same)
        rw, rx, ry, rz = dw, dx, dy, dz
    else:
        nr = math.sqrt(w * w + cx * cx + cy * cy + cz * cz)
        rw, rx, ry, rz = _quat_mul((w / nr, cx / nr, cy / nr, cz / nr), (qw, qx, qy, qz))
    mw, mx, my, mz = _quat_mul((rw, -rx, -ry, -rz), (dw, dx, dy, dz))
    if mw < 0.0:
        mw, mx, my, mz = -mw, -mx, -my, -mz
    w0 = _clamp(mw, -1.0, 1.0)
    w3 = _clamp(mz, -1.0, 1.0)
    yw = p[P_YAW_WEIGHT]
    fw, fx, fy, fz = _quat_mul(
        (rw, rx, ry, rz), (math.cos(yw * math.acos(w0)), 0.0, 0.0, math.sin(yw * math.asin(w3)))
    )
    ew, ex, ey, ez = _quat_mul((qw, -qx, -qy, -qz), (fw, fx, fy, fz))
    sgn = 2.0 if ew >= 0.0 else -2.0
    rm0, rm1, rm2 = p[P_RATE_MAX], p[P_RATE_MAX + 1], p[P_RATE_MAX + 2]
    return (
        _clamp(sgn * ex * p[P_ATT_P], -rm0, rm0),
        _clamp(sgn * ey * p[P_ATT_P + 1], -rm1, rm1),
        _clamp(sgn * ez * p[P_ATT_P + 2], -rm2, rm2),
    )


def _rates(
    s: F64Array, p: F64Array, r: F64Array, spx: float, spy: float, spz: float, hold_i: bool
) -> tuple[float, float, float]:
    """PX4 mc_rate_control: PID with the derivative on the measured rate, as angular
    acceleration times inertia.  Anti-windup as PX4's RateControl::updateIntegral: in an
    axis the mixer saturated in one direction, the error may only drive the integrator the
    other way."""
    dt = p[P_DT]
    if s[S_RATE_PREV_SET] == 0.0:
        for k in range(3):
            s[S_RATE_PREV + k] = r[9 + k]
        s[S_RATE_PREV_SET] = 1.0
    a = p[P_A_RATE_D]
    out0 = out1 = out2 = 0.0
    for k in range(3):
        rate = r[9 + k]
        s[S_RATE_D + k] += a * ((rate - s[S_RATE_PREV + k]) / dt - s[S_RATE_D + k])
        s[S_RATE_PREV + k] = rate
        e = (spx if k == 0 else spy if k == 1 else spz) - rate
        ei = e
        if s[S_SAT_POS + k] != 0.0 and ei > 0.0:
            ei = 0.0
        elif s[S_SAT_NEG + k] != 0.0 and ei < 0.0:
            ei = 0.0
        lim = p[P_RATE_I_LIM + k]
        if hold_i:
            ei = 0.0
        ik = _clamp(s[S_I_RATE + k] + p[P_RATE_I + k] * ei * dt, -lim, lim)
        s[S_I_RATE + k] = ik
        u = p[P_INERTIA + k] * (p[P_RATE_P + k] * e + ik - p[P_RATE_D + k] * s[S_RATE_D + k])
        u += p[P_TORQUE_FF + k]
        if k == 0:
            out0 = u
        elif k == 1:
            out1 = u
        else:
            out2 = u
    return (out0, out1, out2)


def _max_rotor_thrust_n(p: F64Array, ocv_v: float) -> float:
    """As :meth:`aero.quadrotor.VehicleParams.max_rotor_thrust_n`."""
    ke, kq = p[P_KE], p[P_K_TORQUE]
    r_eff = p[P_R_EFF]
    a = r_eff * kq / ke
    c = r_eff * p[P_I0] - ocv_v
    if c >= 0.0:  # the pack cannot overcome the no-load current
        return 0.0
    w = (-ke + math.sqrt(ke * ke - 4.0 * a * c)) / (2.0 * a)
    return p[P_K_THRUST] * w * w


def _mix(
    s: F64Array,
    p: F64Array,
    thrust: float,
    tx: float,
    ty: float,
    tz: float,
    v_batt: float,
    i_batt: float,
    duties: F64Array,
) -> None:
    """The allocator: see :meth:`FlightController.mix`.  Writes ``duties``, the rotor thrusts
    and the saturation flags."""
    ke, rm, i0 = p[P_KE], p[P_R_MOTOR], p[P_I0]
    kt, kq = p[P_K_THRUST], p[P_K_TORQUE]
    t_max = _max_rotor_thrust_n(p, v_batt + p[P_R_BATT] * i_batt)
    t_min = p[P_MIN_ROTOR_FRAC] * t_max
    tc = _clamp(thrust, 4 * t_min, 4 * t_max)
    base = tc / 4.0
    t = s[S_ROTOR_THRUST : S_ROTOR_THRUST + 4]  # a view: the rotor thrusts are worked in place
    # yaw: the largest share k in [0, 1] that keeps every rotor inside the limits
    k = 1.0
    for i in range(4):
        rp = p[P_BINV + 4 * i + 1] * tx + p[P_BINV + 4 * i + 2] * ty  # roll/pitch part
        lo, hi = t_min - base - rp, t_max - base - rp
        y = p[P_BINV + 4 * i + 3] * tz  # yaw part
        if y > 0.0 and y * k > hi:
            k = max(0.0, hi / y)
        elif y < 0.0 and y * k < lo:
            k = max(0.0, lo / y)
    for i in range(4):
        rp = p[P_BINV + 4 * i + 1] * tx + p[P_BINV + 4 * i + 2] * ty
        t[i] = base + rp + k * (p[P_BINV + 4 * i + 3] * tz)
    hi = max(t[0], t[1], t[2], t[3])
    lo = min(t[0], t[1], t[2], t[3])
    if hi - lo > t_max - t_min:
        # roll/pitch cannot fit: keep the collective, scale the differential part
        mid = 0.5 * (t_max + t_min)
        g = (t_max - t_min) / (hi - lo)
        mean = (t[0] + t[1] + t[2] + t[3]) / 4.0
        for i in range(4):
            t[i] = mid + g * (t[i] - mean)
    elif hi > t_max:
        for i in range(4):
            t[i] = t[i] - (hi - t_max)
    elif lo < t_min:
        for i in range(4):
            t[i] = t[i] + (t_min - lo)
    qa = rm * kq / ke
    for i in range(4):
        w = math.sqrt(max(t[i], 0.0) / kt)
        d = (ke * w + rm * (kq * w * w / ke + i0)) / v_batt
        if d > 1.0 or d < 0.0:
            # the ESC clips it: the thrust this rotor really gives, from the motor
            # equation qa w^2 + ke w + (rm i0 - d V) = 0 at the clipped duty
            d = _clamp(d, 0.0, 1.0)
            c = rm * i0 - d * v_batt
            w = (-ke + math.sqrt(ke * ke - 4.0 * qa * c)) / (2.0 * qa) if c < 0.0 else 0.0
            t[i] = kt * w * w
        duties[i] = d
    # saturation per axis and direction from the demand less what the rotor thrusts give
    # (PX4: control_allocator_status.unallocated_torque)
    for j in range(4):
        b = P_B + 4 * j
        got = p[b] * t[0] + p[b + 1] * t[1] + p[b + 2] * t[2] + p[b + 3] * t[3]
        u = (thrust if j == 0 else tx if j == 1 else ty if j == 2 else tz) - got
        if j == 0:
            s[S_SAT_THRUST] = 1.0 if u > _ALLOC_TOL else -1.0 if u < -_ALLOC_TOL else 0.0
        else:
            s[S_SAT_POS + j - 1] = 1.0 if u > _ALLOC_TOL else 0.0
            s[S_SAT_NEG + j - 1] = 1.0 if u < -_ALLOC_TOL else 0.0
    s[S_THRUST] = t[0] + t[1] + t[2] + t[3]


def _update(s: F64Array, p: F64Array, r: F64Array, sp: F64Array, duties: F64Array) -> None:
    """One control step of the cascade: state ``s`` and params ``p`` (layouts above),
    readings ``r`` and setpoint ``sp`` in, four ESC duties written to ``duties``."""
    mode = sp[SP_MODE]
    if sp[SP_YAW_GIVEN] != 0.0:
        s[S_YAW_HOLD] = sp[SP_YAW]
    if mode == _MODE_POSITION or mode == _MODE_VELOCITY:
        walk = sp[SP_WEIGHT_SUPPORT] != 0.0
        if mode == _MODE_POSITION:
            vx, vy, vz = _position(p, r, sp, walk)
        else:
            vx, vy, vz = sp[SP_VEL], sp[SP_VEL + 1], sp[SP_VEL + 2]
        ground = sp[SP_GROUND] != 0.0
        if ground:
            vx, vy = 0.0, 0.0
        ax, ay, az = _velocity(s, p, r, vx, vy, vz, ground, walk)
        g_share = p[P_WS_SHARE] if walk else 1.0
        qw, qx, qy, qz, thrust = _thrust_attitude(p, s[S_YAW_HOLD], ax, ay, az, g_share)
    else:
        # hover thrust over cos(tilt), the tilt capped at the limit so that a vehicle on
        # its side does not ask for unbounded thrust
        tilt_c = max(math.cos(r[6]) * math.cos(r[7]), p[P_COS_TILT_MAX])
        if sp[SP_THRUST_GIVEN] != 0.0:
            thrust = sp[SP_THRUST]
        else:
            thrust = p[P_MASS] * G0_MPS2 / tilt_c
        qw, qx, qy, qz = _euler_to_quat(sp[SP_ROLL], sp[SP_PITCH], s[S_YAW_HOLD])
    if mode == _MODE_RATE:
        rx, ry, rz = sp[SP_RATES], sp[SP_RATES + 1], sp[SP_RATES + 2]
    else:
        rx, ry, rz = _attitude(p, r, qw, qx, qy, qz)
    s[S_ATT_SP] = qw
    s[S_ATT_SP + 1] = qx
    s[S_ATT_SP + 2] = qy
    s[S_ATT_SP + 3] = qz
    s[S_RATE_SP] = rx
    s[S_RATE_SP + 1] = ry
    s[S_RATE_SP + 2] = rz
    tx, ty, tz = _rates(s, p, r, rx, ry, rz, sp[SP_GROUND] != 0.0)
    s[S_THRUST_SP] = thrust
    _mix(s, p, thrust, tx, ty, tz, r[12], r[13], duties)


# what _compile swaps for numba dispatchers (tests swap them back for their .py_func); the
# quaternion helpers are aero.frames' own, compiled here as the kernels call them
_KERNELS = (
    "_clamp",
    "_euler_to_quat",
    "_quat_mul",
    "_quat_body_z",
    "_quat_from_axes",
    "_position",
    "_velocity",
    "_thrust_attitude",
    "_attitude",
    "_rates",
    "_max_rotor_thrust_n",
    "_mix",
    "_update",
)
_compiled = False
_warm = False


def _compile() -> None:
    """Put the numba-compiled kernels in place of the Python ones (once per process).

    Numba resolves a kernel's calls to other kernels when it compiles it, on the first call,
    so every name is swapped before any kernel runs compiled."""
    global _compiled
    if _compiled:
        return
    import numba

    g = globals()
    for name in _KERNELS:
        g[name] = numba.njit(cache=True)(g[name])
    _compiled = True


def _warm_up(params: F64Array) -> None:
    """Compile (or load from the cache) the entry points now, on scratch arrays, rather than
    in the first control step: that takes seconds without a cache.  Once per process."""
    global _warm
    if _warm:
        return
    r = np.zeros(N_READINGS)
    r[12] = 1.0  # any battery voltage: the duties are thrown away
    sp = np.zeros(N_SETPOINT)
    duties = np.zeros(N_ROTORS)
    _update(np.zeros(N_STATE), params, r, sp, duties)
    _mix(np.zeros(N_STATE), params, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, duties)
    _warm = True


class FlightController:
    """The cascade for one vehicle.  Call :meth:`arm` before the first :meth:`update`.

    ``update`` takes the readings of :meth:`aero.Quadrotor.fast_readings` (a tuple, or a
    float64 array of the same 14 values: the fast path) and returns four ESC duties.  Use it
    at the physics rate; the gains in ``config`` assume that.
    ``mass_kg`` is the mass its thrust feed-forward assumes: by default the vehicle's as JSBSim
    carries it; pass airframe + payload when the payload's weight comes in through the external
    load instead (``payload.point_mass`` false).
    """

    def __init__(
        self,
        config: ControllerConfig,
        vehicle: VehicleParams,
        dt: float,
        *,
        mass_kg: float | None = None,
    ):
        _compile()
        self._cfg = config
        self._vehicle = vehicle
        self._dt = dt
        self._params = self._pack_params(
            config, vehicle, dt, vehicle.mass_kg if mass_kg is None else mass_kg
        )
        self._state = np.zeros(N_STATE)
        self._sp = np.zeros(N_SETPOINT)
        self._readings = np.zeros(N_READINGS)  # where a tuple of readings is copied
        self._duties = np.zeros(N_ROTORS)
        self.arm(None)
        _warm_up(self._params)

    @staticmethod
    def _pack_params(
        config: ControllerConfig, vehicle: VehicleParams, dt: float, mass_kg: float
    ) -> F64Array:
        p = np.zeros(N_PARAMS)
        rate, att, vel, pos, lim = (
            config.rate,
            config.attitude,
            config.velocity,
            config.position,
            config.limits,
        )
        tilt_max = math.radians(lim.max_tilt_deg)
        p[P_DT] = dt
        p[P_MASS] = mass_kg
        p[P_INERTIA : P_INERTIA + 3] = vehicle.inertia_kgm2
        p[P_RATE_P : P_RATE_P + 3] = rate.p
        p[P_RATE_I : P_RATE_I + 3] = rate.i
        p[P_RATE_D : P_RATE_D + 3] = rate.d
        p[P_RATE_I_LIM : P_RATE_I_LIM + 3] = rate.i_limit_radps2
        p[P_RATE_MAX : P_RATE_MAX + 3] = [math.radians(v) for v in rate.max_rate_dps]
        p[P_A_RATE_D] = _lpf_alpha(rate.d_lpf_hz, dt)
        p[P_ATT_P : P_ATT_P + 3] = att.p
        p[P_YAW_WEIGHT] = att.yaw_weight
        p[P_VEL_P_XY], p[P_VEL_I_XY], p[P_VEL_D_XY] = vel.p_xy, vel.i_xy, vel.d_xy
        p[P_VEL_P_Z], p[P_VEL_I_Z], p[P_VEL_D_Z] = vel.p_z, vel.i_z, vel.d_z
        p[P_VEL_I_LIM] = vel.i_limit_mps2
        p[P_A_VEL_D] = _lpf_alpha(vel.d_lpf_hz, dt)
        p[P_POS_P_XY], p[P_POS_P_Z] = pos.p_xy, pos.p_z
        p[P_TILT_MAX] = tilt_max
        p[P_COS_TILT_MAX] = math.cos(tilt_max)
        p[P_SIN_TILT_MAX] = math.sin(tilt_max)
        p[P_ACCEL_MAX_XY] = min(lim.max_accel_xy_mps2, math.tan(tilt_max) * G0_MPS2)
        p[P_SPEED_MAX_XY] = lim.max_speed_xy_mps
        p[P_CLIMB_MAX] = lim.max_climb_mps
        p[P_DESCENT_MAX] = lim.max_descent_mps
        p[P_MIN_ROTOR_FRAC] = lim.min_rotor_thrust_frac
        p[P_KE] = vehicle.motor_ke_vs_per_rad
        p[P_R_MOTOR] = vehicle.motor_r_ohm
        p[P_I0] = vehicle.motor_i0_a
        p[P_K_THRUST] = vehicle.k_thrust
        p[P_K_TORQUE] = vehicle.k_torque
        p[P_R_BATT] = vehicle.battery_r_ohm
        p[P_R_EFF] = vehicle.motor_r_ohm + N_ROTORS * vehicle.battery_r_ohm
        # mixer: [T, tau_x, tau_y, tau_z] = B @ rotor thrusts, body FRD about the CG.  Thrust
        # acts along -z at (x, y): tau_x = -y T, tau_y = x T.  A rotor turning counter-
        # clockwise seen from above pushes the body clockwise (positive yaw in FRD).
        k_yaw = vehicle.k_torque / vehicle.k_thrust
        b = np.array(
            [
                [1.0] * 4,
                [-y for _, y in vehicle.rotor_xy_frd_m],
                [x for x, _ in vehicle.rotor_xy_frd_m],
                [k_yaw if ccw else -k_yaw for ccw in vehicle.rotor_ccw],
            ]
        )
        p[P_B : P_B + 16] = b.ravel()
        p[P_BINV : P_BINV + 16] = np.linalg.inv(b).ravel()
        return p

    # -- what it was built with -------------------------------------------------------------
    @property
    def cfg(self) -> ControllerConfig:
        return self._cfg

    @property
    def vehicle(self) -> VehicleParams:
        return self._vehicle

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def mass_kg(self) -> float:
        """The mass (kg) the thrust feed-forward assumes."""
        return float(self._params[P_MASS])

    @mass_kg.setter
    def mass_kg(self, value: float) -> None:
        self._params[P_MASS] = value

    @property
    def inertia(self) -> tuple[float, float, float]:
        """The body inertia (kg m^2, about FRD x, y, z) the rate loop's torques assume."""
        return tuple(self._params[P_INERTIA : P_INERTIA + 3].tolist())  # type: ignore[return-value]

    def reset_ground_integrators(self) -> None:
        """Zero the body-rate and the horizontal velocity integrators, as PX4 does when the
        vehicle has ground contact (``resetIntegral``): what they learnt in flight (a drag or
        wind trim, a rate trim) is no trim for a vehicle on its feet, and would tilt it.  The
        vertical velocity integrator, the hover thrust trim, is kept."""
        s = self._state
        s[S_I_RATE : S_I_RATE + 3] = 0.0
        s[S_I_VEL : S_I_VEL + 2] = 0.0

    @property
    def torque_feedforward_frd_nm(self) -> tuple[float, float, float]:
        """A steady body torque (N m, FRD) added to the rate loop's output: a moment the
        vehicle is known to need, such as a payload's weight hanging off the CG, which the rate
        integrators would otherwise take seconds to learn.  Zero by default."""
        return tuple(self._params[P_TORQUE_FF : P_TORQUE_FF + 3].tolist())  # type: ignore[return-value]

    @torque_feedforward_frd_nm.setter
    def torque_feedforward_frd_nm(self, value: tuple[float, float, float]) -> None:
        self._params[P_TORQUE_FF : P_TORQUE_FF + 3] = value

    def set_inertia(self, inertia_kgm2: tuple[float, float, float]) -> None:
        """Change the inertia the rate loop's torques assume (a gain schedule: the twin's robot
        turns as its bolted parts in flight and as a whole standing).  Bumpless: the rate
        integrators and their limits are rescaled so that the torque they give, and may give,
        stay what they were."""
        p, s = self._params, self._state
        for k in range(3):
            old, new = p[P_INERTIA + k], float(inertia_kgm2[k])
            if new <= 0.0:
                raise ValueError(f"inertia must be > 0, got {inertia_kgm2}")
            s[S_I_RATE + k] *= old / new
            # from the configured limit, so that going back gives it to the bit
            j0 = self.vehicle.inertia_kgm2[k]
            p[P_RATE_I_LIM + k] = self.cfg.rate.i_limit_radps2[k] * (j0 / new)
            p[P_INERTIA + k] = new

    def retune(self, config: ControllerConfig) -> None:
        """New gains and limits while flying (a ground station's PARAM_SET): the integrators,
        filters and holds carry on; the mass, the scheduled inertia and the torque feed-forward
        stay what they were."""
        p = self._params
        mass, inertia = float(p[P_MASS]), self.inertia
        ff = self.torque_feedforward_frd_nm
        p[:] = self._pack_params(config, self._vehicle, self._dt, mass)
        self._cfg = config
        p[P_TORQUE_FF : P_TORQUE_FF + 3] = ff
        j0 = self._vehicle.inertia_kgm2
        for k in range(3):
            p[P_INERTIA + k] = inertia[k]
            p[P_RATE_I_LIM + k] = config.rate.i_limit_radps2[k] * (j0[k] / inertia[k])

    def set_weight_support(self, share: float, pos_p_z: float, vel_p_z: float) -> None:
        """Configure the walking mode (``Setpoint.weight_support``): the collective carries
        ``share`` (0..1) of the weight the thrust feed-forward assumes, and the height loop is
        ``pos_p_z`` (1/s, height error to vertical speed) over ``vel_p_z`` (1/s, vertical speed
        error to acceleration), without integrator: a spring of ``mass * pos_p_z * vel_p_z``
        (N/m) and a damper of ``mass * vel_p_z`` (N s/m) about the height setpoint, as a
        body-weight-support rig.  Unused until a setpoint asks for the mode."""
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"weight-support share must be in [0, 1], got {share}")
        if pos_p_z < 0.0 or vel_p_z < 0.0:
            raise ValueError("weight-support height gains must be >= 0")
        p = self._params
        p[P_WS_SHARE], p[P_WS_POS_P_Z], p[P_WS_VEL_P_Z] = share, pos_p_z, vel_p_z

    @property
    def weight_support(self) -> tuple[float, float, float]:
        """The walking mode's (share, pos_p_z, vel_p_z), :meth:`set_weight_support`."""
        p = self._params
        return (float(p[P_WS_SHARE]), float(p[P_WS_POS_P_Z]), float(p[P_WS_VEL_P_Z]))

    def max_collective_thrust_n(self, v_batt: float, i_batt: float) -> float:
        """The most the four rotors give together now (N): the mixer's ceiling at the pack's
        open-circuit voltage from its loaded voltage and current."""
        p = self._params
        return N_ROTORS * _max_rotor_thrust_n(p, v_batt + p[P_R_BATT] * i_batt)

    # -- state ------------------------------------------------------------------------------
    def arm(self, readings: tuple[float, ...] | F64Array | None) -> None:
        """Reset integrators and filters (PX4 resets them on arming) and hold the current yaw
        and position."""
        s = self._state
        s[:] = 0.0
        if readings is not None:
            r = Readings(readings)
            s[S_YAW_HOLD] = r.yaw_rad
            s[S_POS_HOLD : S_POS_HOLD + 3] = r.position_ned_m
        thrust = self._params[P_MASS] * G0_MPS2
        s[S_THRUST] = thrust
        s[S_ROTOR_THRUST : S_ROTOR_THRUST + 4] = thrust / 4
        s[S_ATT_SP] = 1.0

    @property
    def yaw_hold(self) -> float:
        """The yaw (rad) held while no setpoint gives one."""
        return float(self._state[S_YAW_HOLD])

    @yaw_hold.setter
    def yaw_hold(self, value: float) -> None:
        self._state[S_YAW_HOLD] = value

    @property
    def position_hold(self) -> Vec3:
        """The position (NED m) the vehicle had when armed."""
        return tuple(self._state[S_POS_HOLD : S_POS_HOLD + 3].tolist())  # type: ignore[return-value]

    @position_hold.setter
    def position_hold(self, value: Vec3) -> None:
        self._state[S_POS_HOLD : S_POS_HOLD + 3] = value

    @property
    def last_thrust_n(self) -> float:
        """The collective thrust (N) the rotors give at the last duties."""
        return float(self._state[S_THRUST])

    @property
    def last_thrust_sp_n(self) -> float:
        """The collective thrust (N) the cascade asked of the mixer at the last update: with
        :attr:`last_attitude_sp`, what an autopilot's attitude loop is given (its own mixer
        then allocates it)."""
        return float(self._state[S_THRUST_SP])

    @property
    def last_rotor_thrust_n(self) -> list[float]:
        """Each rotor's thrust (N) at the last duties."""
        return self._state[S_ROTOR_THRUST : S_ROTOR_THRUST + 4].tolist()

    @property
    def last_attitude_sp(self) -> tuple[float, float, float, float]:
        """The last attitude setpoint, quaternion (w, x, y, z) FRD to NED."""
        return tuple(self._state[S_ATT_SP : S_ATT_SP + 4].tolist())  # type: ignore[return-value]

    @property
    def last_rate_sp(self) -> Vec3:
        """The last body-rate setpoint (rad/s, FRD)."""
        return tuple(self._state[S_RATE_SP : S_RATE_SP + 3].tolist())  # type: ignore[return-value]

    @property
    def last_accel_sp(self) -> Vec3:
        """The last acceleration setpoint (m/s^2, NED) of the velocity loop."""
        return tuple(self._state[S_ACCEL_SP : S_ACCEL_SP + 3].tolist())  # type: ignore[return-value]

    @property
    def saturation(self) -> dict[str, tuple[bool, bool, bool] | int]:
        """The mixer's saturation last step: ``positive`` and ``negative`` per axis (roll,
        pitch, yaw: the torque it could not give in that direction), ``thrust`` +1/-1/0."""
        s = self._state
        return {
            "positive": tuple(bool(v) for v in s[S_SAT_POS : S_SAT_POS + 3]),  # type: ignore[dict-item]
            "negative": tuple(bool(v) for v in s[S_SAT_NEG : S_SAT_NEG + 3]),  # type: ignore[dict-item]
            "thrust": int(s[S_SAT_THRUST]),
        }

    @property
    def integrators(self) -> dict[str, tuple[float, float, float]]:
        """The integrator states: ``rate`` (rad/s^2, FRD) and ``velocity`` (m/s^2, NED)."""
        s = self._state
        return {
            "rate": tuple(s[S_I_RATE : S_I_RATE + 3].tolist()),  # type: ignore[dict-item]
            "velocity": tuple(s[S_I_VEL : S_I_VEL + 3].tolist()),  # type: ignore[dict-item]
        }

    # -- the cascade ------------------------------------------------------------------------
    def update(self, r: tuple[float, ...] | F64Array, sp: Setpoint) -> list[float]:
        """One control step: readings in, four ESC duties out."""
        if type(r) is not np.ndarray:
            # struct packs a tuple into the buffer in a third of the time numpy takes
            _PACK_READINGS(self._readings, 0, *r)
            r = self._readings
        # the setpoint's fields, read afresh every step: callers change them in place
        mode = sp.mode
        if mode is Mode.POSITION:
            code = _MODE_POSITION
        elif mode is Mode.VELOCITY:
            code = _MODE_VELOCITY
        elif mode is Mode.RATE:
            code = _MODE_RATE
        else:
            code = _MODE_ATTITUDE
        px, py, pz = sp.position_ned_m
        vx, vy, vz = sp.velocity_ned_mps
        rx, ry, rz = sp.rates_frd_radps
        yaw, thrust = sp.yaw_rad, sp.thrust_n
        a = self._sp
        # in SP_* order
        _PACK_SETPOINT(
            a,
            0,
            code,
            px,
            py,
            pz,
            vx,
            vy,
            vz,
            sp.roll_rad,
            sp.pitch_rad,
            0.0 if yaw is None else yaw,
            0.0 if yaw is None else 1.0,
            rx,
            ry,
            rz,
            0.0 if thrust is None else thrust,
            0.0 if thrust is None else 1.0,
            1.0 if sp.ground_contact else 0.0,
            1.0 if sp.weight_support else 0.0,
        )
        _update(self._state, self._params, r, a, self._duties)
        return self._duties.tolist()

    def mix(self, thrust: float, torque: Vec3, v_batt: float, i_batt: float) -> list[float]:
        """The allocator on its own (``update`` calls it): collective thrust (N) and body
        torque (N m, FRD) to four ESC duties at the battery's voltage and current.

        Rotor thrusts from [T, torque], desaturated (yaw gives way first, then the
        collective, then roll and pitch), then ESC duties from the static motor model.  What
        could not be allocated (limits, or a duty the ESC clips) sets :attr:`saturation`.
        The ceiling is all four rotors at full duty on the sagging pack, the same formula the
        thrust-to-weight check uses, at the open-circuit voltage from the loaded voltage and
        the pack current (PX4 does the same with BAT_R_INTERNAL)."""
        tx, ty, tz = torque
        _mix(
            self._state,
            self._params,
            float(thrust),
            float(tx),
            float(ty),
            float(tz),
            float(v_batt),
            float(i_batt),
            self._duties,
        )
        return self._duties.tolist()
