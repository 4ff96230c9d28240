"""The body-velocity estimator: a Kalman filter (filterpy) on motion-capture positions, alone
or aided by the flight controller's accelerometer.

It gives the policy the body's forward velocity now, from mocap frames that describe the body
one latency ago, and gates out marker swaps. ``VelocityEstimator`` runs in the twin's loop;
``estimate_series`` runs the same filter over a recorded mocap log (and IMU log), to tune it
offline (``twin estimator tune``, ``twin.onboard.tuning``).

Motion models (Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and
Navigation", Wiley 2001, ch. 6 and 8.2; section numbers from memory, not checked here). The
state is in the world frame (x forward, y left, z up), the three axes independent and stacked
by derivative: ``[p_x, p_y, p_z, v_x, v_y, v_z]`` (``constant_velocity``) or with
``[a_x, a_y, a_z]`` appended (``constant_acceleration``, ``singer``). Per axis, over ``dt``:

- ``constant_velocity``: continuous white-noise acceleration of power spectral density ``q``
  (m^2/s^3), discretised exactly: ``F = [[1, dt], [0, 1]]``,
  ``Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]``.
- ``constant_acceleration``: continuous white-noise jerk of spectral density ``q_j``
  (m^2/s^5): ``F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]]``,
  ``Q = q_j [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2], [dt^3/6, dt^2/2, dt]]``.
- ``singer`` (R. A. Singer, IEEE Trans. AES-6(4), 1970): the acceleration a first-order
  Gauss-Markov process, ``da/dt = -a / tau + w``, of standard deviation ``sigma_m``
  (``w``'s spectral density ``2 sigma_m^2 / tau``); F and Q by Van Loan's method (IEEE Trans.
  AC-23(3), 1978: the matrix exponential of ``[[-A, G q G^T], [0, A^T]] dt``), exact.

The 3-axis matrices are ``kron(F_axis, I3)`` and ``kron(Q_axis, I3)``. Because the
discretisation is exact, predicting over ``a`` then ``b`` equals predicting over ``a + b``: a
dropped or rejected frame costs nothing but the information it would have brought.

IMU-aided (``aiding: imu``): the state is ``[p (3), v (3), b (3)]``, ``b`` the accelerometer's
bias in body axes, and the accelerometer is the filter's control input (a strapdown
prediction, as in Groves, "Principles of GNSS, Inertial, and Multisensor Integrated
Navigation Systems", 2nd ed., Artech House 2013, ch. 14, loosely coupled; from memory, not
checked here): each reading ``f`` with its attitude ``R`` (body to world) is held until the
next, ``a = R (f - b) + g``, and over a hold of ``h``: ``p += v h + a h^2 / 2``, ``v += a h``
(a body that moves continuously under a constant ``a``), or ``p += v h + a h (h + s) / 2`` for
one whose velocity changes in steps of ``s`` (``imu.motion_step_s``: the twin's plant, whose
semi-implicit integrator moves the position with each 1 ms step's new velocity, ``s / 2`` of
the velocity's change ahead of the continuous body's).  Either composes: predicting over ``a``
then ``b`` is predicting over ``a + b``.  (Moved as ``v h`` with the new ``v``, the twin's
walking-part mean NEES came out up to 0.14 higher at its 200 Hz readings, the mean NIS over its
interval on some seeds: docs/runs/gait_study.md, "The estimator on a natural gait".)  An
autopilot's integrated reading (``ImuSample.interval_us``: the mean over the interval that ends
at its stamp) holds
from its interval's start to the next reading's; where the next starts inside twice its
interval (stamps that jitter) its specific force is scaled by its interval over that hold (its
change of velocity is its own, gravity acts over the time that passes), past its interval (a
gap, or the newest reading) its acceleration is held, its change a white jerk
(``imu.hold_jerk_psd_m2ps5``).  A reading that arrives late (older than the last) is put in its
place while the filter has not passed it (``imu_reordered``), else dropped (``imu_late``): the
same live (:meth:`VelocityEstimator.add_imu`) as in a replay (:func:`run_series`, which feeds
the readings in their order of arrival).  The accelerometer's white noise (density ``n``) makes
the velocity a random walk (``Q`` of the constant-velocity model with ``q = n^2``), the bias
walks (``Q_b = w^2 h``). The prediction between frames is the product
of those holds, handed to filterpy's ``predict`` as ``F``, ``B u`` and ``Q``.

Latency: a frame describes the body at its capture time. The filter is kept at the capture time
of the latest processed frame and predicted forward to the present only in ``estimate``, on
copies. The prediction carries the whole state: the position, and the velocity through the
acceleration the model has (``constant_acceleration``, ``singer``) or the IMU has measured
since the capture (``aiding: imu``); ``constant_velocity`` can carry only the position.

Gating: the normalised innovation squared ``NIS = y^T S^-1 y`` (``y = z - H x``,
``S = H P H^T + R``, from the predicted state) is compared with the chi-square quantile of
``gate_probability`` with 3 degrees of freedom before anything is updated. If no frame has
been accepted for ``max_prediction_s`` and the gate still rejects, the filter is re-initialised
on that frame (position from the measurement, velocity and acceleration kept from the
prediction with their variance inflated), so that a real jump of the body, or a rigid body
redefined in Motive, cannot lock the filter out for good. Every estimate whose newest accepted
frame is older than ``max_prediction_s`` (the dropout length) is flagged ``stale``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from filterpy.kalman import KalmanFilter
from pydantic import BaseModel, ConfigDict, Field
from scipy.linalg import expm
from scipy.stats import chi2

from aero.frames import quat_yaw
from aero.quadrotor import G0_MPS2
from aero.readings import forward_speed
from twin.config import default_config, read_yaml, validate
from twin.onboard.imu import ImuBlock, ImuConfig, ImuSample
from twin.onboard.mocap import MocapConfig, MocapFrame

_US_PER_S = 1_000_000
_EYE3 = np.eye(3)
_FQ_CACHE_SIZE = 256  # distinct step lengths kept; the loop only ever uses a handful
# IMU readings kept between the filter's time and now: 4 s at the twin's 1 kHz; a longer
# dropout folds the oldest into the filter as a prediction (exact: nothing is lost)
_IMU_BUFFER = 4096


def _inv3_py(s: np.ndarray) -> np.ndarray:
    """The inverse of a 3 x 3 matrix by its cofactors (S = H P H^T + R, well conditioned:
    R is a fixed positive diagonal)."""
    a, b, c = s[0, 0], s[0, 1], s[0, 2]
    d, e, f = s[1, 0], s[1, 1], s[1, 2]
    g, h, i = s[2, 0], s[2, 1], s[2, 2]
    co_a, co_b, co_c = e * i - f * h, f * g - d * i, d * h - e * g
    inv_det = 1.0 / (a * co_a + b * co_b + c * co_c)
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = co_a, c * h - b * i, b * f - c * e
    out[1, 0], out[1, 1], out[1, 2] = co_b, a * i - c * g, c * d - a * f
    out[2, 0], out[2, 1], out[2, 2] = co_c, b * g - a * h, a * e - b * d
    return out * inv_det


def _det3(s: np.ndarray) -> float:
    """The determinant of a 3 x 3 matrix (S, for the likelihood), by its cofactors."""
    (a, b, c), (d, e, f), (g, h, i) = s.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _inv3(s: np.ndarray) -> np.ndarray:
    """:func:`_inv3_py`, compiled with numba on first use (the estimator runs at the mocap
    rate in the physics loop)."""
    global _inv3_compiled
    if _inv3_compiled is None:
        import numba

        _inv3_compiled = numba.njit(cache=True)(_inv3_py)
    return _inv3_compiled(s)


_inv3_compiled = None


class ImuAidingConfig(BaseModel):
    """What the IMU-aided filter assumes of the accelerometer (``estimator.imu``): set it to
    the part's datasheet figures, as ``imu:`` sets the simulated part's."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    accel_noise_density_mps2_rthz: Annotated[float, Field(gt=0.0, le=1.0)]
    # the world-vertical axis's, where the plant's motion and the accelerometer disagree most;
    # None: the same as the horizontal
    vertical_noise_density_mps2_rthz: Annotated[float, Field(gt=0.0, le=1.0)] | None = None
    accel_bias_std_mps2: Annotated[float, Field(gt=0.0, le=5.0)]  # the prior on the bias
    accel_bias_walk_mps2_rts: Annotated[float, Field(ge=0.0, le=1.0)]
    # an autopilot's integrated readings (ImuSample.interval_us): past the newest one the
    # acceleration it measured is held, its change a white jerk of this spectral density
    # (m^2/s^5); None: none (the twin's own readings hold until the next, always there)
    hold_jerk_psd_m2ps5: Annotated[float, Field(ge=0.0, le=1e7)] | None = None
    # the step (s) in which the body's velocity changes: 0 for a real body (it moves
    # continuously); the twin's plant moves in its physics steps, each position step with the
    # step's new velocity, and its robot sets this to that step (twin.robot.Robot)
    motion_step_s: Annotated[float, Field(ge=0.0, le=0.1)] = 0.0


class EstimatorConfig(BaseModel):
    """The velocity estimator's model and tuning (``estimator:``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # none: mocap only (the paper's robot had no IMU link); imu: the accelerometer as input
    aiding: Literal["none", "imu"] = "none"
    # the mocap-only motion model (aiding: none)
    model: Literal["constant_velocity", "constant_acceleration", "singer"]
    # q of the constant-velocity model, m^2/s^3
    accel_noise_psd: Annotated[float, Field(gt=0.0, le=1e4)]
    # q_j of the constant-acceleration model, m^2/s^5
    jerk_noise_psd: Annotated[float, Field(gt=0.0, le=1e6)]
    # the Singer model's manoeuvre time constant (s) and acceleration std (m/s^2)
    singer_tau_s: Annotated[float, Field(gt=0.0, le=100.0)] = 0.1
    singer_accel_std_mps2: Annotated[float, Field(gt=0.0, le=100.0)] = 1.0
    # the filter's assumed R (per axis)
    measurement_noise_std_m: Annotated[float, Field(gt=0.0, le=0.1)]
    gate_probability: Annotated[float, Field(gt=0.0, lt=1.0)]
    # the dropout length: past it every estimate is stale and the gate may re-initialise
    max_prediction_s: Annotated[float, Field(gt=0.0, le=10.0)]
    initial_velocity_std_mps: Annotated[float, Field(gt=0.0, le=100.0)]
    initial_acceleration_std_mps2: Annotated[float, Field(gt=0.0, le=100.0)]
    imu: ImuAidingConfig | None = None

    def model_post_init(self, _context) -> None:
        if self.aiding == "imu" and self.imu is None:
            raise ValueError("aiding: imu needs the estimator.imu section")

    @property
    def gate_threshold(self) -> float:
        """The NIS gate: the chi-square quantile of ``gate_probability`` with 3 dof."""
        return float(chi2.ppf(self.gate_probability, df=3))

    @property
    def dim_x(self) -> int:
        """The state's size: 6 (constant velocity), 9 (acceleration states or IMU bias)."""
        return 6 if self.aiding == "none" and self.model == "constant_velocity" else 9


class EstimationFile(BaseModel):
    """The whole of ``configs/estimation.yaml``: the mocap model, the IMU model, the
    estimator."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    mocap: MocapConfig
    imu: ImuConfig | None = None  # the simulated accelerometer; the twin needs it when aided
    estimator: EstimatorConfig

    def model_post_init(self, _context) -> None:
        if self.estimator.aiding == "imu" and self.imu is None:
            raise ValueError("imu: the section is needed by estimator.aiding: imu")


def load_estimation(path: Path | None = None) -> EstimationFile:
    """Load ``configs/estimation.yaml`` (or ``path``); bad input raises ``InputError``."""
    path = Path(path) if path is not None else default_config("estimation.yaml")
    return validate(read_yaml(path), EstimationFile, str(path))


def transition(model: str, dt_s: float, psd: float, tau_s: float = 1.0):
    """``F`` and ``Q`` of the 3-axis model over ``dt_s`` (module docstring). ``psd`` is ``q``,
    ``q_j`` or, for ``singer``, ``sigma_m^2`` (``tau_s`` its time constant)."""
    t = dt_s
    if model == "constant_velocity":
        f = np.array([[1.0, t], [0.0, 1.0]])
        q = psd * np.array([[t**3 / 3.0, t**2 / 2.0], [t**2 / 2.0, t]])
    elif model == "constant_acceleration":
        f = np.array([[1.0, t, t * t / 2.0], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
        q = psd * np.array(
            [
                [t**5 / 20.0, t**4 / 8.0, t**3 / 6.0],
                [t**4 / 8.0, t**3 / 3.0, t**2 / 2.0],
                [t**3 / 6.0, t**2 / 2.0, t],
            ]
        )
    elif model == "singer":
        a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau_s]])
        gqg = np.zeros((3, 3))
        gqg[2, 2] = 2.0 * psd / tau_s
        m = np.zeros((6, 6))
        m[:3, :3], m[:3, 3:], m[3:, 3:] = -a, gqg, a.T
        e = expm(m * t)
        f = e[3:, 3:].T
        q = f @ e[:3, 3:]
        q = 0.5 * (q + q.T)
    else:
        raise ValueError(f"unknown motion model {model!r}")
    return np.kron(f, _EYE3), np.kron(q, _EYE3)


def _imu_prediction_py(
    times, quats, forces, intervals, lo, n, t0, t1, g, q_acc, q_bias, q_hold, step,
    f_out, u_out, q_out,
):  # fmt: skip
    """The IMU-aided prediction from ``t0`` to ``t1`` (us) over the readings ``[lo, n)``:
    ``x(t1) = F x(t0) + u``, ``P(t1) = F P F^T + Q``, into ``f_out``, ``u_out``, ``q_out``.

    Reading ``i`` (specific force ``forces[i]``, body FLU, with the attitude ``quats[i]``, body
    to world, w x y z) holds from ``times[i]`` to ``times[i + 1]``; the first also back to
    ``t0``, the last on to ``t1``.  An integrated reading (``intervals[i]`` > 0 us) whose
    next starts inside twice its interval has its force scaled by its interval over that hold
    (its own change of velocity); past its interval (a gap, or the newest) it is held on, the
    change of the acceleration it measured a white jerk of density ``q_hold`` over that span.
    The position takes ``h (h + step) / 2`` of a hold's acceleration (``step``: the motion's,
    ``ImuAidingConfig.motion_step_s``).
    Its rotation matrix is ``aero.frames.quat_to_rotmat``'s,
    written out here because this loop is compiled (the IMU-aided tests check the two agree
    through the prediction's exactness)."""
    rot = np.zeros((3, 3))
    accw = np.zeros(3)
    f_out[:, :] = 0.0
    for k in range(9):
        f_out[k, k] = 1.0
    u_out[:] = 0.0
    q_out[:, :] = 0.0
    fk = np.zeros((9, 9))
    qk = np.zeros((9, 9))
    dk = np.zeros(9)
    for i in range(lo, n):
        s = times[i] if i > lo else min(times[i], t0)
        e = times[i + 1] if i + 1 < n else max(t1, times[i])
        a_us = max(s, t0)
        b_us = min(e, t1)
        if b_us <= a_us:
            continue
        h = (b_us - a_us) * 1e-6
        k_f = 1.0
        h_u = 0.0  # of this hold, past the reading's own interval (s)
        d_i = intervals[i]
        if d_i > 0:
            if i + 1 < n and times[i] < times[i + 1] < times[i] + 2 * d_i:
                k_f = d_i / (times[i + 1] - times[i])
            end_i = times[i] + d_i
            if b_us > end_i:
                h_u = (b_us - max(a_us, end_i)) * 1e-6
        w, x, y, z = quats[i, 0], quats[i, 1], quats[i, 2], quats[i, 3]
        rot[0, 0], rot[0, 1], rot[0, 2] = (
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
        )
        rot[1, 0], rot[1, 1], rot[1, 2] = (
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
        )
        rot[2, 0], rot[2, 1], rot[2, 2] = (
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        )
        for r in range(3):
            accw[r] = (
                rot[r, 0] * forces[i, 0] + rot[r, 1] * forces[i, 1] + rot[r, 2] * forces[i, 2]
            ) * k_f
        accw[2] -= g
        fk[:, :] = 0.0
        # the position's share of the acceleration over the hold: h^2 / 2 for a body that moves
        # continuously, h (h + step) / 2 for one whose velocity changes in steps of ``step``
        # (an integrator's: the position moves with each step's new velocity)
        h_p = h * (h + step) / 2.0
        for k in range(9):
            fk[k, k] = 1.0
        for r in range(3):
            fk[r, 3 + r] = h
            for c in range(3):
                fk[r, 6 + c] = -h_p * rot[r, c] * k_f
                fk[3 + r, 6 + c] = -h * rot[r, c] * k_f
            dk[r] = h_p * accw[r]
            dk[3 + r] = h * accw[r]
            dk[6 + r] = 0.0
        qk[:, :] = 0.0
        for r in range(3):
            qk[r, r] = q_acc[r] * h**3 / 3.0
            qk[r, 3 + r] = qk[3 + r, r] = q_acc[r] * h**2 / 2.0
            qk[3 + r, 3 + r] = q_acc[r] * h
            qk[6 + r, 6 + r] = q_bias * h
            if h_u > 0.0:
                qk[r, r] += q_hold * h_u**5 / 20.0
                qk[r, 3 + r] += q_hold * h_u**4 / 8.0
                qk[3 + r, r] += q_hold * h_u**4 / 8.0
                qk[3 + r, 3 + r] += q_hold * h_u**3 / 3.0
        f_new = fk @ f_out
        f_out[:, :] = f_new
        u_new = fk @ u_out + dk
        u_out[:] = u_new
        q_new = fk @ q_out @ fk.T + qk
        q_out[:, :] = q_new


def _imu_prediction_kernel():
    """:func:`_imu_prediction_py`, compiled with numba on first use."""
    global _imu_prediction_compiled
    if _imu_prediction_compiled is None:
        import numba

        _imu_prediction_compiled = numba.njit(cache=True)(_imu_prediction_py)
    return _imu_prediction_compiled


def _imu_prediction(*args) -> None:
    """:func:`_imu_prediction_py`, compiled."""
    _imu_prediction_kernel()(*args)


_imu_prediction_compiled = None


@dataclass(frozen=True)
class Estimate:
    """The body's estimated state at ``time_us`` (the present, latency compensated).

    ``cov`` is the full state covariance (6x6, or 9x9 with acceleration or IMU bias), ordered
    as the state. ``yaw_rad``: the heading now (``VelocityEstimator.heading_rad``).
    ``stale``: no frame accepted for longer than ``max_prediction_s`` (the age
    counts from the capture, so the latency is included), or not initialised. Before the first
    valid frame the state is zero, the position variance infinite and the velocity variance the
    prior's.
    """

    time_us: int
    position_m: np.ndarray
    velocity_mps: np.ndarray
    cov: np.ndarray
    velocity_std_mps: np.ndarray
    yaw_rad: float
    stale: bool
    initialised: bool

    def forward_velocity(self, yaw_rad: float | None = None) -> float:
        """Velocity along the heading ``yaw_rad`` (default: the last measured yaw), m/s."""
        yaw = self.yaw_rad if yaw_rad is None else yaw_rad
        return float(forward_speed(self.velocity_mps[0], self.velocity_mps[1], yaw))

    def forward_velocity_std(self, yaw_rad: float | None = None) -> float:
        """Standard deviation of ``forward_velocity``: ``sqrt(h^T P_v h)``, m/s."""
        yaw = self.yaw_rad if yaw_rad is None else yaw_rad
        h = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        return float(math.sqrt(h @ self.cov[3:6, 3:6] @ h))


class VelocityEstimator:
    """One filterpy ``KalmanFilter`` on mocap positions, with latency compensation and a gate,
    aided by the accelerometer when ``cfg.aiding`` is ``imu`` (feed it with ``add_imu``).

    Feed it every frame as it arrives (``update``) and ask for the state now (``estimate``).
    Counters: ``accepted``, ``rejected_outliers``, ``dropped`` (invalid frames),
    ``out_of_order`` (frames not newer than the last one seen, or older than the filter's
    time), ``reinitialised``, and ``last_nis`` (of the latest valid frame). ``yaw_rad`` is the
    last valid measured yaw. ``nis_log`` holds ``(capture time us, NIS, accepted)`` of every
    valid frame after the first, for consistency checks (a Python tuple a frame, about 100
    bytes: 36 MB an hour at 100 Hz; set it to None to keep none); ``log_likelihood`` sums
    filterpy's log-likelihood of the accepted ones, ``log_likelihood_all`` that of all of them
    (``processed``), rejected or not.
    """

    def __init__(self, cfg: EstimatorConfig) -> None:
        self.cfg = cfg
        self._imu_aided = cfg.aiding == "imu"
        dim = cfg.dim_x
        self._dim = dim
        if cfg.model == "constant_velocity":
            self._psd = cfg.accel_noise_psd
        elif cfg.model == "constant_acceleration":
            self._psd = cfg.jerk_noise_psd
        else:
            self._psd = cfg.singer_accel_std_mps2**2
        self.kf = KalmanFilter(dim_x=dim, dim_z=3)
        self.kf.H = np.hstack([_EYE3, np.zeros((3, dim - 3))])
        self.kf.R = cfg.measurement_noise_std_m**2 * _EYE3
        # filterpy's documented hook for the inverse of S (3 x 3 here): numpy's general inverse
        # costs a third of an update in Python overhead alone
        self.kf.inv = _inv3
        self._r_var = cfg.measurement_noise_std_m**2
        self._gate = cfg.gate_threshold  # computed once: chi2.ppf is slow for a 100 Hz loop
        self._max_prediction_us = round(cfg.max_prediction_s * _US_PER_S)
        self._fq: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        if self._imu_aided:
            assert cfg.imu is not None
            n_h = cfg.imu.accel_noise_density_mps2_rthz
            n_v = cfg.imu.vertical_noise_density_mps2_rthz or n_h
            self._q_acc = np.array([n_h**2, n_h**2, n_v**2])  # world x, y, z
            self._q_bias = cfg.imu.accel_bias_walk_mps2_rts**2
            self._q_hold = cfg.imu.hold_jerk_psd_m2ps5 or 0.0
            self._motion_step_s = cfg.imu.motion_step_s
            self._imu_t = np.zeros(_IMU_BUFFER, dtype=np.int64)
            self._imu_quat = np.zeros((_IMU_BUFFER, 4))
            self._imu_force = np.zeros((_IMU_BUFFER, 3))
            self._imu_d = np.zeros(_IMU_BUFFER, dtype=np.int64)  # integrated readings' intervals
            self._imu_f = np.eye(9)
            self._imu_u = np.zeros(9)
            self._imu_q = np.zeros((9, 9))
            self._b_eye = np.eye(9)
            self._kernel = _imu_prediction_kernel()
        self._imu_n = 0
        self._imu_lo = 0  # the first reading still needed: the one holding at the filter's time
        self._have_imu = False
        self.initialised = False
        self._t_us = 0  # the filter's time: capture time of the latest processed valid frame
        self._last_accepted_us = 0
        self._last_seen_us: int | None = None  # capture time of the latest frame of any kind
        self.yaw_rad = 0.0
        self.accepted = 0
        self.rejected_outliers = 0
        self.dropped = 0
        self.out_of_order = 0
        self.reinitialised = 0
        self.imu_reordered = 0  # readings that came after a newer one, put in their place
        self.imu_late = 0  # readings older than the filter's time (or repeated): dropped
        self.last_nis = float("nan")
        self.log_likelihood = 0.0
        self.log_likelihood_all = 0.0
        self.processed = 0  # valid frames after the first, accepted or not
        # None: not kept (a flight of unbounded length, ``twin sitl``)
        self.nis_log: list[tuple[int, float, bool]] | None = []
        # set to a list to keep each innovation, normalised per axis (whiteness checks)
        self.innovations: list[np.ndarray] | None = None

    # --- the models ---------------------------------------------------------------------------
    def _transition(self, dt_us: int) -> tuple[np.ndarray, np.ndarray]:
        fq = self._fq.get(dt_us)
        if fq is None:
            if len(self._fq) >= _FQ_CACHE_SIZE:
                self._fq.clear()
            fq = self._fq[dt_us] = transition(
                self.cfg.model, dt_us / _US_PER_S, self._psd, self.cfg.singer_tau_s
            )
        return fq

    @property
    def heading_rad(self) -> float:
        """The heading now: the attitude of the latest IMU reading when aided (no latency, and
        it goes on through mocap dropouts: in a turn at 1 rad/s a 140 ms dropout leaves the
        last measured yaw 0.14 rad behind), else the last measured yaw."""
        if not self._have_imu:
            return self.yaw_rad
        w, x, y, z = self._imu_quat[self._imu_n - 1]
        return quat_yaw(w, x, y, z)

    def add_imu(self, sample: ImuSample) -> None:
        """One accelerometer reading (``aiding: imu``; ignored otherwise), before the frames
        captured after it.  One older than the last is put in its place while the filter has
        not passed its start (``imu_reordered``), else dropped (``imu_late``), as are repeats."""
        if not self._imu_aided:
            return
        d = int(sample.interval_us)
        start = int(sample.time_us) - d
        n = self._imu_n
        i = n
        if n and start <= self._imu_t[n - 1]:
            i = int(np.searchsorted(self._imu_t[:n], start, side="left"))
            if (i < n and self._imu_t[i] == start) or (self.initialised and start <= self._t_us):
                self.imu_late += 1
                return
            self.imu_reordered += 1
        if n == _IMU_BUFFER:
            self._fold_imu()
            i -= n - self._imu_n
            n = self._imu_n
            if i < 0:  # its place was folded into the filter
                self.imu_late += 1
                return
        if i < n:  # in its place: the newer ones move up one
            self._imu_t[i + 1 : n + 1] = self._imu_t[i:n].copy()
            self._imu_quat[i + 1 : n + 1] = self._imu_quat[i:n].copy()
            self._imu_force[i + 1 : n + 1] = self._imu_force[i:n].copy()
            self._imu_d[i + 1 : n + 1] = self._imu_d[i:n].copy()
        self._imu_t[i] = start
        self._imu_quat[i] = sample.quat
        self._imu_force[i] = sample.specific_force_flu_mps2
        self._imu_d[i] = d
        self._imu_n = n + 1
        self._have_imu = True

    def add_imu_block(self, block: ImuBlock) -> None:
        """:meth:`add_imu` of every reading of ``block`` (readings, in time order, that the
        autopilot's stream brought since the last; those not newer than the last are dropped)."""
        if not self._imu_aided or not len(block):
            return
        times = block.times_us
        quat, force = block.quat, block.specific_force_flu_mps2
        n, m = self._imu_n, len(times)
        i = int(np.searchsorted(times, self._imu_t[n - 1], side="right")) if n else 0
        while i < m:
            if n == _IMU_BUFFER:
                self._fold_imu()
                n = self._imu_n
            k = min(m - i, _IMU_BUFFER - n)
            self._imu_t[n : n + k] = times[i : i + k]
            self._imu_quat[n : n + k] = quat[i : i + k]
            self._imu_force[n : n + k] = force[i : i + k]
            self._imu_d[n : n + k] = 0
            n += k
            i += k
            self._imu_n = n
            self._have_imu = True

    def _fold_imu(self) -> None:
        # The buffer is full: a long dropout (or no frame yet).  Predict the filter through the
        # older half of the readings (exact: nothing is lost) and move them out.
        half = _IMU_BUFFER // 2
        t_new = int(self._imu_t[half])
        if self.initialised and t_new > self._t_us:
            self._predict_to(t_new)
        self._drop_imu_before(max(t_new, self._t_us), compact=True)

    def _drop_imu_before(self, t_us: int, compact: bool = False) -> None:
        """Forget the readings that end before ``t_us`` (keep the one that holds at it): they
        are skipped at once and moved out of the buffer once they fill half of it (or now,
        with ``compact``)."""
        n = self._imu_n
        j = int(np.searchsorted(self._imu_t[:n], t_us, side="right")) - 1
        self._imu_lo = max(j, 0)
        if j > 0 and (compact or j > _IMU_BUFFER // 2):
            m = n - j
            self._imu_t[:m] = self._imu_t[j:n]
            self._imu_quat[:m] = self._imu_quat[j:n]
            self._imu_force[:m] = self._imu_force[j:n]
            self._imu_d[:m] = self._imu_d[j:n]
            self._imu_n = m
            self._imu_lo = 0

    def _prediction(self, t0_us: int, t1_us: int):
        """(F, B u, Q) of the prediction from ``t0_us`` to ``t1_us``; ``u`` is None without
        IMU aiding."""
        if not self._imu_aided:
            f, q = self._transition(t1_us - t0_us)
            return f, None, q
        if self._imu_n == 0:
            # no reading yet: hold the velocity, with the noise the part would have added
            dt_s = (t1_us - t0_us) / _US_PER_S
            fx, qx = np.eye(9), np.zeros((9, 9))
            fx[:3, 3:6] = dt_s * _EYE3
            for r in range(3):  # the constant-velocity model's Q, axis by axis
                q = self._q_acc[r]
                qx[r, r], qx[3 + r, 3 + r] = q * dt_s**3 / 3.0, q * dt_s
                qx[r, 3 + r] = qx[3 + r, r] = q * dt_s**2 / 2.0
            qx[6:, 6:] = self._q_bias * dt_s * _EYE3
            return fx, np.zeros(9), qx
        self._kernel(
            self._imu_t,
            self._imu_quat,
            self._imu_force,
            self._imu_d,
            self._imu_lo,
            self._imu_n,
            t0_us,
            t1_us,
            G0_MPS2,
            self._q_acc,
            self._q_bias,
            self._q_hold,
            self._motion_step_s,
            self._imu_f,
            self._imu_u,
            self._imu_q,
        )
        # views of the kernel's buffers: each caller uses them before the next prediction
        return self._imu_f, self._imu_u, self._imu_q

    def _predict_to(self, t_us: int) -> None:
        f, u, q = self._prediction(self._t_us, t_us)
        if u is None:
            self.kf.predict(F=f, Q=q)
        else:
            # a column, as filterpy's x is: a flat u would broadcast B u + F x to 9 x 9
            self.kf.predict(u=u[:, None], B=self._b_eye, F=f, Q=q)
        self._t_us = t_us

    # --- frames -------------------------------------------------------------------------------
    def _initialise(self, frame: MocapFrame) -> None:
        dim = self._dim
        x = np.zeros((dim, 1))
        x[:3, 0] = frame.position_m
        variances = [self._r_var] * 3 + [self.cfg.initial_velocity_std_mps**2] * 3
        if self._imu_aided:
            assert self.cfg.imu is not None
            variances += [self.cfg.imu.accel_bias_std_mps2**2] * 3
        elif dim == 9:
            variances += [self.cfg.initial_acceleration_std_mps2**2] * 3
        self.kf.x = x
        self.kf.P = np.diag(variances)
        self.initialised = True

    def _reinitialise(self, frame: MocapFrame) -> None:
        # Keep the predicted motion (a position jump says little about velocity), restart the
        # position from the measurement and make the motion states quick to correct again.
        self.kf.x[:3, 0] = frame.position_m
        p = self.kf.P.copy()
        p[:3, :] = 0.0
        p[:, :3] = 0.0
        p[:3, :3] = self._r_var * _EYE3
        p[3:6, 3:6] += self.cfg.initial_velocity_std_mps**2 * _EYE3
        if self._dim == 9 and not self._imu_aided:
            p[6:9, 6:9] += self.cfg.initial_acceleration_std_mps2**2 * _EYE3
        self.kf.P = p
        self.reinitialised += 1

    def update(self, frame: MocapFrame) -> bool:
        """Process one arrived frame; True if it was accepted as a measurement."""
        t = frame.capture_time_us
        if self._last_seen_us is not None and t <= self._last_seen_us:
            self.out_of_order += 1
            return False
        self._last_seen_us = t
        if not frame.valid:
            # Tracking lost: nothing to learn; estimate() keeps predicting from the last frame.
            self.dropped += 1
            return False
        if self.initialised and t < self._t_us:
            # older than the filter's time (a dropout longer than the IMU buffer moved it on)
            self.out_of_order += 1
            return False
        self.yaw_rad = frame.yaw_rad
        if not self.initialised:
            self._initialise(frame)
            self._t_us = self._last_accepted_us = t
            if self._imu_aided:
                self._drop_imu_before(t)
            self.accepted += 1
            self.last_nis = 0.0
            return True
        kf = self.kf
        # Predicting to the capture time changes no information, only the time the state
        # describes: exact discretisation makes it the same as predicting later.
        self._predict_to(t)
        if self._imu_aided:
            self._drop_imu_before(t)
        # The gate on the innovation of this prediction: filterpy's update computes it (y, and
        # the inverse of S = H P H^T + R), so the update is made and undone if the frame fails
        # the gate (filterpy assigns new x and P arrays: the prior ones are kept by reference).
        x_prior, p_prior = kf.x, kf.P
        kf.update(frame.position_m)
        y = kf.y
        nis = float((y.T @ kf.SI @ y)[0, 0])
        self.last_nis = nis
        if self.innovations is not None:
            self.innovations.append(y[:, 0] / np.sqrt(np.diag(kf.S)))
        det_s = _det3(kf.S)
        # S no longer positive definite (a far-out tuning): no likelihood
        log_det_s = math.log(det_s) if det_s > 0.0 else math.inf
        # every valid frame's, rejected or not: tuning on it gains nothing by rejecting frames
        self.log_likelihood_all += -0.5 * (nis + log_det_s + 3 * _LOG_2PI)
        self.processed += 1
        if nis > self._gate:
            kf.x, kf.P = x_prior, p_prior
            if self.nis_log is not None:
                self.nis_log.append((t, nis, False))
            if t - self._last_accepted_us > self._max_prediction_us:
                self._reinitialise(frame)
                self._last_accepted_us = t
                self.accepted += 1
                return True
            self.rejected_outliers += 1
            return False
        if self.nis_log is not None:
            self.nis_log.append((t, nis, True))
        # filterpy's log-likelihood of this innovation, from its own y and S (its
        # log_likelihood property recomputes S's log-determinant: written out it is the same)
        self.log_likelihood += -0.5 * (nis + log_det_s + 3 * _LOG_2PI)
        self._last_accepted_us = t
        self.accepted += 1
        return True

    def estimate(self, time_us: int) -> Estimate:
        """The state predicted to ``time_us`` (the present), leaving the filter unchanged."""
        dim = self._dim
        if not self.initialised:
            v_std = self.cfg.initial_velocity_std_mps
            cov = np.diag([math.inf] * 3 + [v_std**2] * (dim - 3))
            zero = np.zeros(3)
            return Estimate(
                time_us, zero, zero.copy(), cov, np.full(3, v_std), self.yaw_rad, True, False
            )
        dt_us = time_us - self._t_us
        if dt_us > 0:
            f, u, q = self._prediction(self._t_us, time_us)
            x = f @ self.kf.x[:, 0]
            if u is not None:
                x = x + u
            p = f @ self.kf.P @ f.T + q
        else:
            # Asked for the past of the latest frame (it arrived with no latency): the filter's
            # own state is the best there is; a negative-step prediction would be a smoother.
            x = self.kf.x[:, 0].copy()
            p = self.kf.P.copy()
        return Estimate(
            time_us=time_us,
            position_m=x[:3],
            velocity_mps=x[3:6],
            cov=p,
            velocity_std_mps=np.sqrt(np.diag(p)[3:6]),
            yaw_rad=self.heading_rad,
            stale=time_us - self._last_accepted_us > self._max_prediction_us,
            initialised=True,
        )


_LOG_2PI = math.log(2.0 * math.pi)


def estimate_series(
    frames: Iterable[MocapFrame],
    query_times_us: Sequence[int] | np.ndarray,
    cfg: EstimatorConfig,
    imu: Iterable[ImuSample] = (),
) -> list[Estimate]:
    """Run the estimator over a recorded mocap log (and, for ``aiding: imu``, the IMU log) and
    estimate at each query time.

    Before each query, every frame that has arrived by then (``arrival_time_us <= t``) is fed
    in arrival order, as the live loop would, each after the IMU readings that arrived before it
    (``ImuSample.arrival_us``, default its stamp). Query times must not decrease.
    """
    est = VelocityEstimator(cfg)
    return run_series(est, frames, query_times_us, imu)


def _arrival(sample: ImuSample) -> int:
    return sample.time_us if sample.arrival_us is None else sample.arrival_us


def run_series(
    est: VelocityEstimator,
    frames: Iterable[MocapFrame],
    query_times_us: Sequence[int] | np.ndarray,
    imu: Iterable[ImuSample] = (),
) -> list[Estimate]:
    """:func:`estimate_series` with a given (fresh) estimator, to read its counters after."""
    pending = sorted(frames, key=lambda f: f.arrival_time_us)  # stable: keeps capture order
    # in their order of arrival, as the live loop took them (not sorted by stamp: a reading
    # that came late is handled as add_imu handles it live)
    readings = sorted(imu, key=_arrival)
    arrivals = [_arrival(s) for s in readings]
    i = j = 0
    out = []
    last = None
    for t in query_times_us:
        t = int(t)
        if last is not None and t < last:
            raise ValueError(f"query times must not decrease ({t} after {last})")
        last = t
        while i < len(pending) and pending[i].arrival_time_us <= t:
            arrival = pending[i].arrival_time_us
            while j < len(readings) and arrivals[j] < arrival:
                est.add_imu(readings[j])
                j += 1
            est.update(pending[i])
            i += 1
        while j < len(readings) and arrivals[j] < t:
            est.add_imu(readings[j])
            j += 1
        out.append(est.estimate(t))
    return out
