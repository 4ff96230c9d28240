"""The body-velocity estimator: a Kalman filter (filterpy) on motion-capture positions.

It gives the policy the body's forward velocity now, from mocap frames that describe the body
one latency ago, and gates out marker swaps. ``VelocityEstimator`` runs in the twin's loop;
``estimate_series`` runs the same filter over a recorded mocap log, to tune it offline.

Motion model (Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and
Navigation", Wiley 2001, ch. 6; section numbers from memory, not checked here). The state is
in the world frame (x forward, y left, z up), the three axes independent and stacked by
derivative: ``[p_x, p_y, p_z, v_x, v_y, v_z]`` (``constant_velocity``) or with
``[a_x, a_y, a_z]`` appended (``constant_acceleration``). Per axis, over a step ``dt``:

- ``constant_velocity``: continuous white-noise acceleration of power spectral density ``q``
  (m^2/s^3, sec. 6.2.2), discretised exactly:
  ``F = [[1, dt], [0, 1]]``, ``Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]``.
- ``constant_acceleration``: continuous white-noise jerk (Wiener-process acceleration) of
  spectral density ``q_j`` (m^2/s^5, sec. 6.2.3):
  ``F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]]``,
  ``Q = q_j [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2], [dt^3/6, dt^2/2, dt]]``.

The 3-axis matrices are ``kron(F_axis, I3)`` and ``kron(Q_axis, I3)``. The measurement is the
position, ``H = [I3 0]``, ``R = sigma^2 I3``. Because the discretisation is exact, predicting
over ``a`` then ``b`` equals predicting over ``a + b``: a dropped or rejected frame costs
nothing but the information it would have brought.

Latency: a frame describes the body at its capture time. The filter is kept at the capture
time of the latest processed frame and predicted forward to the present only in ``estimate``,
on copies, which is where the mocap latency is compensated.

Gating: the normalised innovation squared ``NIS = y^T S^-1 y`` (``y = z - H x``,
``S = H P H^T + R``, from the predicted state) is compared with the chi-square quantile of
``gate_probability`` with 3 degrees of freedom before anything is updated. If no frame has
been accepted for ``max_prediction_s`` and the gate still rejects, the filter is re-initialised
on that frame (position from the measurement, velocity and acceleration kept from the
prediction with their variance inflated), so that a real jump of the body, or a rigid body
redefined in Motive, cannot lock the filter out for good.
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
from scipy.stats import chi2

from twin.config import default_config, read_yaml, validate
from twin.onboard.mocap import MocapConfig, MocapFrame

_US_PER_S = 1_000_000
_EYE3 = np.eye(3)
_FQ_CACHE_SIZE = 256  # distinct step lengths kept; the loop only ever uses a handful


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


def _inv3(s: np.ndarray) -> np.ndarray:
    """:func:`_inv3_py`, compiled with numba on first use (the estimator runs at the mocap
    rate in the physics loop)."""
    global _inv3_compiled
    if _inv3_compiled is None:
        import numba

        _inv3_compiled = numba.njit(cache=True)(_inv3_py)
    return _inv3_compiled(s)


_inv3_compiled = None


class EstimatorConfig(BaseModel):
    """The velocity estimator's model and tuning (``estimator:``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    model: Literal["constant_velocity", "constant_acceleration"]
    # q of the constant-velocity model, m^2/s^3
    accel_noise_psd: Annotated[float, Field(gt=0.0, le=1e4)]
    # q_j of the constant-acceleration model, m^2/s^5
    jerk_noise_psd: Annotated[float, Field(gt=0.0, le=1e6)]
    # the filter's assumed R (per axis), not the mocap's true noise
    measurement_noise_std_m: Annotated[float, Field(gt=0.0, le=0.1)]
    gate_probability: Annotated[float, Field(gt=0.0, lt=1.0)]
    max_prediction_s: Annotated[float, Field(gt=0.0, le=10.0)]
    initial_velocity_std_mps: Annotated[float, Field(gt=0.0, le=100.0)]
    initial_acceleration_std_mps2: Annotated[float, Field(gt=0.0, le=100.0)]

    @property
    def gate_threshold(self) -> float:
        """The NIS gate: the chi-square quantile of ``gate_probability`` with 3 dof."""
        return float(chi2.ppf(self.gate_probability, df=3))


class EstimationFile(BaseModel):
    """The whole of ``configs/estimation.yaml``: the mocap model and the estimator."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    mocap: MocapConfig
    estimator: EstimatorConfig


def load_estimation(path: Path | None = None) -> EstimationFile:
    """Load ``configs/estimation.yaml`` (or ``path``); bad input raises ``InputError``."""
    path = Path(path) if path is not None else default_config("estimation.yaml")
    return validate(read_yaml(path), EstimationFile, str(path))


def transition(model: str, dt_s: float, psd: float) -> tuple[np.ndarray, np.ndarray]:
    """``F`` and ``Q`` of the 3-axis model over ``dt_s``, in closed form (module docstring)."""
    t = dt_s
    if model == "constant_velocity":
        f = np.array([[1.0, t], [0.0, 1.0]])
        q = psd * np.array([[t**3 / 3.0, t**2 / 2.0], [t**2 / 2.0, t]])
    else:
        f = np.array([[1.0, t, t * t / 2.0], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
        q = psd * np.array(
            [
                [t**5 / 20.0, t**4 / 8.0, t**3 / 6.0],
                [t**4 / 8.0, t**3 / 3.0, t**2 / 2.0],
                [t**3 / 6.0, t**2 / 2.0, t],
            ]
        )
    return np.kron(f, _EYE3), np.kron(q, _EYE3)


@dataclass(frozen=True)
class Estimate:
    """The body's estimated state at ``time_us`` (the present, latency compensated).

    ``cov`` is the full state covariance (6x6, or 9x9 with acceleration), ordered as the state.
    ``stale``: no frame accepted for longer than ``max_prediction_s`` (the age counts from the
    capture, so the latency is included), or not initialised. Before the first valid frame the
    state is zero, the position variance infinite and the velocity variance the prior's.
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
        return float(self.velocity_mps[0] * math.cos(yaw) + self.velocity_mps[1] * math.sin(yaw))

    def forward_velocity_std(self, yaw_rad: float | None = None) -> float:
        """Standard deviation of ``forward_velocity``: ``sqrt(h^T P_v h)``, m/s."""
        yaw = self.yaw_rad if yaw_rad is None else yaw_rad
        h = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        return float(math.sqrt(h @ self.cov[3:6, 3:6] @ h))


class VelocityEstimator:
    """One filterpy ``KalmanFilter`` on mocap positions, with latency compensation and a gate.

    Feed it every frame as it arrives (``update``) and ask for the state now (``estimate``).
    Counters: ``accepted``, ``rejected_outliers``, ``dropped`` (invalid frames),
    ``out_of_order`` (frames not newer than the last one seen), ``reinitialised``, and
    ``last_nis`` (of the latest valid frame). ``yaw_rad`` is the last valid measured yaw.
    """

    def __init__(self, cfg: EstimatorConfig) -> None:
        self.cfg = cfg
        self._n = 2 if cfg.model == "constant_velocity" else 3  # derivatives per axis
        self._psd = cfg.accel_noise_psd if self._n == 2 else cfg.jerk_noise_psd
        self.kf = KalmanFilter(dim_x=3 * self._n, dim_z=3)
        self.kf.H = np.hstack([_EYE3, np.zeros((3, 3 * self._n - 3))])
        self.kf.R = cfg.measurement_noise_std_m**2 * _EYE3
        # filterpy's documented hook for the inverse of S (3 x 3 here): numpy's general inverse
        # costs a third of an update in Python overhead alone
        self.kf.inv = _inv3
        self._r_var = cfg.measurement_noise_std_m**2
        self._gate = cfg.gate_threshold  # computed once: chi2.ppf is slow for a 100 Hz loop
        self._max_prediction_us = round(cfg.max_prediction_s * _US_PER_S)
        self._fq: dict[int, tuple[np.ndarray, np.ndarray]] = {}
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
        self.last_nis = float("nan")

    def _transition(self, dt_us: int) -> tuple[np.ndarray, np.ndarray]:
        fq = self._fq.get(dt_us)
        if fq is None:
            if len(self._fq) >= _FQ_CACHE_SIZE:
                self._fq.clear()
            fq = self._fq[dt_us] = transition(self.cfg.model, dt_us / _US_PER_S, self._psd)
        return fq

    def _initialise(self, frame: MocapFrame) -> None:
        dim = 3 * self._n
        x = np.zeros((dim, 1))
        x[:3, 0] = frame.position_m
        variances = [self._r_var] * 3 + [self.cfg.initial_velocity_std_mps**2] * 3
        if self._n == 3:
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
        if self._n == 3:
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
        self.yaw_rad = frame.yaw_rad
        if not self.initialised:
            self._initialise(frame)
            self._t_us = self._last_accepted_us = t
            self.accepted += 1
            self.last_nis = 0.0
            return True
        kf = self.kf
        f, q = self._transition(t - self._t_us)
        # Predicting to the capture time changes no information, only the time the state
        # describes: exact discretisation makes it the same as predicting later.
        kf.predict(F=f, Q=q)
        self._t_us = t
        # The gate on the innovation of this prediction: filterpy's update computes it (y, and
        # the inverse of S = H P H^T + R), so the update is made and undone if the frame fails
        # the gate (filterpy assigns new x and P arrays: the prior ones are kept by reference).
        x_prior, p_prior = kf.x, kf.P
        kf.update(frame.position_m)
        y = kf.y
        nis = float((y.T @ kf.SI @ y)[0, 0])
        self.last_nis = nis
        if nis > self._gate:
            kf.x, kf.P = x_prior, p_prior
            if t - self._last_accepted_us > self._max_prediction_us:
                self._reinitialise(frame)
                self._last_accepted_us = t
                self.accepted += 1
                return True
            self.rejected_outliers += 1
            return False
        self._last_accepted_us = t
        self.accepted += 1
        return True

    def estimate(self, time_us: int) -> Estimate:
        """The state predicted to ``time_us`` (the present), leaving the filter unchanged."""
        dim = 3 * self._n
        if not self.initialised:
            v_std = self.cfg.initial_velocity_std_mps
            cov = np.diag([math.inf] * 3 + [v_std**2] * (dim - 3))
            zero = np.zeros(3)
            return Estimate(
                time_us, zero, zero.copy(), cov, np.full(3, v_std), self.yaw_rad, True, False
            )
        dt_us = time_us - self._t_us
        if dt_us > 0:
            f, q = self._transition(dt_us)
            x = f @ self.kf.x[:, 0]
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
            yaw_rad=self.yaw_rad,
            stale=time_us - self._last_accepted_us > self._max_prediction_us,
            initialised=True,
        )


def estimate_series(
    frames: Iterable[MocapFrame],
    query_times_us: Sequence[int] | np.ndarray,
    cfg: EstimatorConfig,
) -> list[Estimate]:
    """Run the estimator over a recorded mocap log and estimate at each query time.

    Before each query, every frame that has arrived by then (``arrival_time_us <= t``) is fed
    in arrival order, as the live loop would. Query times must not decrease.
    """
    est = VelocityEstimator(cfg)
    pending = sorted(frames, key=lambda f: f.arrival_time_us)  # stable: keeps capture order
    i = 0
    out = []
    last = None
    for t in query_times_us:
        t = int(t)
        if last is not None and t < last:
            raise ValueError(f"query times must not decrease ({t} after {last})")
        last = t
        while i < len(pending) and pending[i].arrival_time_us <= t:
            est.update(pending[i])
            i += 1
        out.append(est.estimate(t))
    return out
