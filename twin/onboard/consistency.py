"""Is an estimator right about itself, and how late is it: NEES, NIS and their chi-square
intervals, and the lag of an estimate against the truth.  Pure functions on arrays, for the
flight's summary (``twin fly``), the checks that hold the estimator to its bars (``twin fly
--check``, ``twin legs check``: :func:`velocity_consistency`) and the tuning tool (``twin
estimator tune``).

Bar-Shalom, Li, Kirubarajan (2001), sec. 5.4: for a consistent filter the normalised estimation
error squared ``NEES = e^T P^-1 e`` (against the truth) and the normalised innovation squared
``NIS = y^T S^-1 y`` are chi-square distributed with the state's and the measurement's
dimension as degrees of freedom; the mean of ``n`` independent ones, times ``n``, is chi-square
with ``n`` times those.  That holds for independent samples: the NIS of an optimal filter's
innovations (white), not the NEES of its estimates a policy period apart, whose errors carry
over from one to the next.  The mean of ``n`` correlated NEES values varies as that of
``n_eff`` independent ones (Bayley and Hammersley, J. R. Stat. Soc. Suppl. 8(2), 1946: the
variance of a mean of a stationary series is ``sigma^2 / n`` times its integrated
autocorrelation time ``tau``, ``n_eff = n / tau``); for a 1-dof NEES, the square of a normalised
error ``z`` that is normal, the correlation of ``z_k^2`` and ``z_{k+j}^2`` is ``rho_j^2``
(Isserlis, Biometrika 12, 1918), ``rho`` the autocorrelation of ``z``, so
``tau = 1 + 2 sum_j rho_j^2``, summed over Sokal's automatic window (A. Sokal, "Monte Carlo
methods in statistical mechanics", 1997, sec. 3: the smallest ``M >= 5 tau(M)``).  Its interval is
the chi-square's with ``n_eff`` degrees of freedom over ``n_eff`` (mean 1, variance
``2 / n_eff``).  On a filter consistent by construction (the IMU-aided filter on its own
model's walking body, 24 flights of 600 estimates 50 ms apart: tests/twin/onboard/
test_estimator_imu.py) the flights' mean NEES scatter by 0.115 where 600 independent samples
would give 0.058, and the interval for independent samples leaves out 6 of the 24 flights,
``n_eff``'s 2 (``n_eff`` about 180-280 of the 600).  A gated filter's NIS is that of the
frames its gate let through, a chi-square cut at the gate (:func:`gated_chi2_mean_interval`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import chi2

# choice: a lag is only told from noise where the truth varies (its std over the window) by at
# least this many times the estimate's (robust) error scale at the best shift (on the default
# flight a standing body sways by 2-6 mm/s against a 2 mm/s error: its "lag" came out at
# 110-170 ms)
LAG_SIGNAL_TO_NOISE = 2.0


def chi2_mean_interval(dof: float, n: float, probability: float = 0.95) -> tuple[float, float]:
    """The two-sided ``probability`` interval of the mean of ``n`` independent
    chi-square(``dof``) values, or of values worth ``n`` independent ones (a fraction:
    :func:`effective_samples`); NaN for ``n`` = 0."""
    if n <= 0:
        return (math.nan, math.nan)
    tail = 0.5 * (1.0 - probability)
    return (
        float(chi2.ppf(tail, dof * n) / n),
        float(chi2.ppf(1.0 - tail, dof * n) / n),
    )


def gated_chi2_mean_interval(
    dof: int, n: float, gate_probability: float, probability: float = 0.95
) -> tuple[float, float]:
    """The two-sided ``probability`` interval of the mean of ``n`` independent
    chi-square(``dof``) values that passed a gate at their ``gate_probability`` quantile: the
    NIS of the frames a gated filter accepted, whose mean is below ``dof`` (3 dof at 0.999:
    2.985).  The truncated values' mean and variance (``E[X^r; X < g] = dof (dof + 2) ...
    (dof + 2r - 2) F_{dof+2r}(g)``, over ``F_dof(g)``) matched by a scaled chi-square
    (Satterthwaite): ``c chi2(k n) / n`` with ``c = var / 2m`` and ``k = 2 m^2 / var``; no gate
    (``gate_probability`` 1) is :func:`chi2_mean_interval`'s."""
    if gate_probability >= 1.0:
        return chi2_mean_interval(dof, n, probability)
    g = chi2.ppf(gate_probability, dof)
    m = dof * chi2.cdf(g, dof + 2) / gate_probability
    var = dof * (dof + 2) * chi2.cdf(g, dof + 4) / gate_probability - m * m
    lo, hi = chi2_mean_interval(2.0 * m * m / var, n, probability)
    c = var / (2.0 * m)
    return (float(c * lo), float(c * hi))


# Sokal's window: the autocorrelation summed to the first lag M >= SOKAL_WINDOW * tau(M)
SOKAL_WINDOW = 5.0


def effective_samples(z: np.ndarray) -> float:
    """How many independent samples the mean of ``z**2`` is worth (module docstring): ``n``
    over ``1 + 2 sum_j rho_j^2``, ``rho`` the sample autocorrelation of the normalised errors
    ``z`` (in time order), summed over Sokal's window.  ``n`` itself for fewer than 3 samples
    or a constant ``z``.  ``z`` of shape (n, d), each row a d-dof error whitened
    (:func:`whitened`): the NEES is the sum of the d squares, whose mean varies as ``2 sum_a
    tau_a / n`` (the cross-terms of axes uncorrelated at one time left out), that of ``n``
    over the axes' mean ``tau`` independent chi-square(d) values."""
    z = np.asarray(z, float)
    if z.ndim == 2:
        n = len(z)
        if n < 3 or z.shape[1] == 0:
            return float(n)
        taus = [n / effective_samples(z[:, a]) for a in range(z.shape[1])]
        return float(n / np.mean(taus))
    n = len(z)
    if n < 3:
        return float(n)
    x = z - z.mean()
    spec = np.fft.rfft(x, 2 * n)
    acov = np.fft.irfft(spec * np.conj(spec), 2 * n)[:n]
    if acov[0] <= 0.0:
        return float(n)
    rho2 = (acov[1:] / acov[0]) ** 2
    tau = 1.0 + 2.0 * np.cumsum(rho2)
    lags = np.arange(1, n)
    within = np.flatnonzero(lags >= SOKAL_WINDOW * tau)
    t = tau[within[0]] if len(within) else tau[-1]
    return float(n / max(t, 1.0))


def whitened(errors: np.ndarray, covs: np.ndarray) -> np.ndarray:
    """Errors (n, d) with covariances (n, d, d) as ``L^-1 e``, ``L`` each covariance's
    Cholesky factor: d normalised errors a sample, uncorrelated for a consistent filter,
    whose squares sum to the NEES."""
    errors = np.asarray(errors, dtype=float)
    chol = np.linalg.cholesky(np.asarray(covs, dtype=float))
    return np.linalg.solve(chol, errors[..., None])[..., 0]


def nees(errors: np.ndarray, covs: np.ndarray) -> np.ndarray:
    """``e^T P^-1 e`` per sample: errors (n, d) with covariances (n, d, d), or (n,) with
    variances (n,)."""
    errors = np.asarray(errors, dtype=float)
    covs = np.asarray(covs, dtype=float)
    if errors.ndim == 1:
        return errors**2 / covs
    sol = np.linalg.solve(covs, errors[..., None])[..., 0]
    return np.einsum("nd,nd->n", errors, sol)


def lag_s(
    t_est_s: np.ndarray,
    v_est: np.ndarray,
    t_true_s: np.ndarray,
    v_true: np.ndarray,
    max_lag_s: float = 0.2,
    step_s: float = 0.001,
) -> float:
    """How late the estimate ``v_est`` (at ``t_est_s``) follows the truth ``v_true`` (at the
    finer ``t_true_s``): the shift ``tau`` that minimises the mean square of
    ``v_est(t) - v_true(t - tau)``, on a grid of ``step_s`` refined by a parabola through the
    best three.  Positive: the estimate is late.  NaN with fewer than three estimates, a
    truth that varies less than ``LAG_SIGNAL_TO_NOISE`` times the residual, or a best shift at
    the edge of +-``max_lag_s`` (no lag found)."""
    t_est_s, v_est = np.asarray(t_est_s, float), np.asarray(v_est, float)
    t_true_s, v_true = np.asarray(t_true_s, float), np.asarray(v_true, float)
    if len(t_est_s) < 3 or len(t_true_s) < 2 or np.ptp(v_true) == 0.0:
        return math.nan
    taus = np.arange(-max_lag_s, max_lag_s + 0.5 * step_s, step_s)
    lo, hi = t_true_s[0], t_true_s[-1]
    # only the estimates whose shifted truth is inside the record for every shift
    keep = (t_est_s - max_lag_s >= lo) & (t_est_s + max_lag_s <= hi)
    if keep.sum() < 3:
        return math.nan
    te, ve = t_est_s[keep], v_est[keep]
    mse = np.array([np.mean((ve - np.interp(te - tau, t_true_s, v_true)) ** 2) for tau in taus])
    k = int(np.argmin(mse))
    v_at = np.interp(te - taus[k], t_true_s, v_true)
    # the residual's scale, robust (1.4826 MAD: the std of a normal): an estimator that does
    # not gate outliers still has a lag
    scale = 1.4826 * float(np.median(np.abs(ve - v_at)))
    if np.std(v_at) < LAG_SIGNAL_TO_NOISE * scale:
        return math.nan
    if 0 < k < len(taus) - 1:
        a, b, c = mse[k - 1], mse[k], mse[k + 1]
        den = a - 2.0 * b + c
        if den > 0.0:
            return float(taus[k] + 0.5 * step_s * (a - c) / den)
    return math.nan


def inside(value: float, interval: tuple[float, float] | list[float]) -> bool:
    """``lo <= value <= hi``; a value or interval that is not finite (no samples) is not."""
    lo, hi = interval
    return all(math.isfinite(x) for x in (value, lo, hi)) and lo <= value <= hi


def velocity_consistency(
    t_s: np.ndarray,
    v_est: np.ndarray,
    v_true: np.ndarray,
    v_std: np.ndarray,
    nis: np.ndarray,
    *,
    t_true_s: np.ndarray,
    v_true_fine: np.ndarray,
    nis_dof: int = 3,
    probability: float = 0.95,
    nis_gate_probability: float = 1.0,
) -> dict[str, float | int | list[float]]:
    """How good a scalar velocity estimate is and how right it is about itself, on recorded
    data: ``v_est`` with its standard deviation ``v_std`` and the truth ``v_true`` at the
    estimate times ``t_s``, the truth ``v_true_fine`` at the finer ``t_true_s`` (for the lag),
    and the NIS of the measurements in the same window (``nis_dof`` each).

    ``velocity_rmse_mps``, ``velocity_lag_ms`` (:func:`lag_s`; NaN where it cannot be told),
    ``nees_mean`` (1 dof, the samples with a positive finite variance) and ``nis_mean``, each
    with its two-sided ``probability`` chi-square interval (:func:`chi2_mean_interval`) and
    sample count; the NEES's for the independent samples its correlated ones are worth
    (``nees_effective_samples``, :func:`effective_samples`), the NIS's for independent ones
    (an optimal filter's innovations are white) that passed the filter's gate at
    ``nis_gate_probability`` (:func:`gated_chi2_mean_interval`; 1: no gate).  NaN where there
    are no samples."""
    v_est, v_true = np.asarray(v_est, float), np.asarray(v_true, float)
    var = np.asarray(v_std, float) ** 2
    nis = np.asarray(nis, float)
    err = v_est - v_true
    ok = np.isfinite(var) & (var > 0.0)
    e = nees(err[ok], var[ok])
    n_eff = effective_samples(err[ok] / np.sqrt(var[ok]))
    lag = lag_s(t_s, v_est, t_true_s, v_true_fine)
    return {
        "velocity_rmse_mps": float(np.sqrt(np.mean(err**2))) if len(err) else math.nan,
        "velocity_lag_ms": lag * 1e3,
        "nees_mean": float(e.mean()) if len(e) else math.nan,
        "nees_interval": list(chi2_mean_interval(1, n_eff, probability)),
        "nees_samples": len(e),
        "nees_effective_samples": n_eff,
        "nis_mean": float(nis.mean()) if len(nis) else math.nan,
        "nis_interval": list(
            gated_chi2_mean_interval(nis_dof, len(nis), nis_gate_probability, probability)
        ),
        "nis_samples": len(nis),
        "nis_gate_probability": nis_gate_probability,
    }
