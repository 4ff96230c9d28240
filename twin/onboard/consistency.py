"""Is an estimator right about itself, and how late is it: NEES, NIS and their chi-square
intervals, and the lag of an estimate against the truth.  Pure functions on arrays, for the
flight's summary (``twin fly``), the checks that hold the estimator to its bars (``twin fly
--check``, ``twin legs check``: :func:`velocity_consistency`) and the tuning tool (``twin
estimator tune``).

Bar-Shalom, Li, Kirubarajan (2001), sec. 5.4: for a consistent filter the normalised estimation
error squared ``NEES = e^T P^-1 e`` (against the truth) and the normalised innovation squared
``NIS = y^T S^-1 y`` are chi-square distributed with the state's and the measurement's
dimension as degrees of freedom; the mean of ``n`` independent ones, times ``n``, is chi-square
with ``n`` times those.  Samples of one run are correlated in time: the interval for ``n``
samples is then narrower than it should be, a strict test.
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


def chi2_mean_interval(dof: int, n: int, probability: float = 0.95) -> tuple[float, float]:
    """The two-sided ``probability`` interval of the mean of ``n`` chi-square(``dof``)
    values (NaN for ``n`` = 0)."""
    if n <= 0:
        return (math.nan, math.nan)
    tail = 0.5 * (1.0 - probability)
    return (
        float(chi2.ppf(tail, dof * n) / n),
        float(chi2.ppf(1.0 - tail, dof * n) / n),
    )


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
) -> dict[str, float | int | list[float]]:
    """How good a scalar velocity estimate is and how right it is about itself, on recorded
    data: ``v_est`` with its standard deviation ``v_std`` and the truth ``v_true`` at the
    estimate times ``t_s``, the truth ``v_true_fine`` at the finer ``t_true_s`` (for the lag),
    and the NIS of the measurements in the same window (``nis_dof`` each).

    ``velocity_rmse_mps``, ``velocity_lag_ms`` (:func:`lag_s`; NaN where it cannot be told),
    ``nees_mean`` (1 dof, the samples with a positive finite variance) and ``nis_mean``, each
    with its two-sided ``probability`` chi-square interval (:func:`chi2_mean_interval`) and
    sample count.  NaN where there are no samples."""
    v_est, v_true = np.asarray(v_est, float), np.asarray(v_true, float)
    var = np.asarray(v_std, float) ** 2
    nis = np.asarray(nis, float)
    err = v_est - v_true
    ok = np.isfinite(var) & (var > 0.0)
    e = nees(err[ok], var[ok])
    lag = lag_s(t_s, v_est, t_true_s, v_true_fine)
    return {
        "velocity_rmse_mps": float(np.sqrt(np.mean(err**2))) if len(err) else math.nan,
        "velocity_lag_ms": lag * 1e3,
        "nees_mean": float(e.mean()) if len(e) else math.nan,
        "nees_interval": list(chi2_mean_interval(1, len(e), probability)),
        "nees_samples": len(e),
        "nis_mean": float(nis.mean()) if len(nis) else math.nan,
        "nis_interval": list(chi2_mean_interval(nis_dof, len(nis), probability)),
        "nis_samples": len(nis),
    }
