"""The estimator's consistency figures (``twin.onboard.consistency.velocity_consistency``) on
synthetic data whose answer is known: a filterpy Kalman filter told the true noise of a
constant-velocity track is consistent (mean NEES about 1 per dof, NIS about its dof) and as
late as its steady-state gains say, one told the wrong noise is caught, a later estimate has
the extra lag."""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy.linalg import solve_discrete_are

from twin.onboard.consistency import (
    chi2_mean_interval,
    effective_samples,
    gated_chi2_mean_interval,
    inside,
    nees,
    velocity_consistency,
    whitened,
)

DT_S = 0.01  # the mocap's frame period
Q_TRUE = 0.2  # m^2/s^3, the track's white-noise acceleration
R_TRUE_M = 0.002  # the measurement's noise
EVERY = 10  # an estimate every tenth frame, as the policy reads it (samples less correlated)


def _track(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, true (position, velocity) and measured positions of a 1-axis constant-velocity
    track, its acceleration white noise of ``Q_TRUE`` (the exact discretisation)."""
    rng = np.random.default_rng(seed)
    q = Q_TRUE * np.array([[DT_S**3 / 3, DT_S**2 / 2], [DT_S**2 / 2, DT_S]])
    f = np.array([[1.0, DT_S], [0.0, 1.0]])
    w = rng.multivariate_normal(np.zeros(2), q, size=n)
    x = np.zeros((n, 2))
    for k in range(1, n):
        x[k] = f @ x[k - 1] + w[k]
    z = x[:, 0] + R_TRUE_M * rng.standard_normal(n)
    return np.arange(n) * DT_S, x, z


def _filter(z: np.ndarray, q: float, r_m: float):
    """filterpy's Kalman filter over the measurements: velocity, its std and the NIS of each
    frame."""
    kf = KalmanFilter(dim_x=2, dim_z=1)
    kf.F = np.array([[1.0, DT_S], [0.0, 1.0]])
    kf.Q = q * np.array([[DT_S**3 / 3, DT_S**2 / 2], [DT_S**2 / 2, DT_S]])
    kf.H = np.array([[1.0, 0.0]])
    kf.R = np.array([[r_m**2]])
    kf.x = np.array([[z[0]], [0.0]])
    kf.P = np.diag([r_m**2, 1.0])
    v, std, nis = np.zeros(len(z)), np.zeros(len(z)), np.zeros(len(z))
    for k in range(1, len(z)):
        kf.predict()
        kf.update(z[k])
        nis[k] = (kf.y.T @ kf.SI @ kf.y)[0, 0]
        v[k], std[k] = kf.x[1, 0], math.sqrt(kf.P[1, 1])
    return v, std, nis


@pytest.fixture(scope="module")
def track():
    return _track(12_000)


def _figures(track, q: float = Q_TRUE, r_m: float = R_TRUE_M, late_s: float = 0.0):
    t, x, z = track
    v, std, nis = _filter(z, q, r_m)
    keep = slice(200, None, EVERY)  # after the start-up transient
    shift = round(late_s / DT_S)
    t_est, v_est = t[keep], v[keep]
    if shift:  # the estimate of ``late_s`` ago, given now
        v_est = v[np.arange(len(t))[keep] - shift]
    return velocity_consistency(
        t_est, v_est, x[keep, 1], std[keep], nis[200:],
        t_true_s=t, v_true_fine=x[:, 1], nis_dof=1,
    )  # fmt: skip


def test_a_filter_told_the_true_noise_is_consistent(track) -> None:
    got = _figures(track)
    assert got["nees_samples"] == len(range(200, 12_000, EVERY))
    assert got["nis_samples"] == 12_000 - 200
    assert inside(got["nees_mean"], got["nees_interval"]), got
    assert inside(got["nis_mean"], got["nis_interval"]), got
    assert got["nees_mean"] == pytest.approx(1.0, abs=0.1)
    assert got["nis_mean"] == pytest.approx(1.0, abs=0.05)
    assert got["nees_samples"] / 2 < got["nees_effective_samples"] <= got["nees_samples"]
    assert got["nees_interval"] == pytest.approx(
        chi2_mean_interval(1, got["nees_effective_samples"])
    )
    # a causal filter is late: in steady state (gains alpha, beta) a ramp of acceleration a
    # leaves its velocity a T (alpha / beta - 1/2) behind, a lag of T (alpha / beta - 1/2)
    assert got["velocity_lag_ms"] == pytest.approx(_steady_state_lag_s() * 1e3, abs=1.0)


def _steady_state_lag_s() -> float:
    """``T (alpha / beta - 1/2)`` of the steady-state Kalman gain (the discrete Riccati
    equation of the track's model): the ramp's steady-state velocity error over its slope."""
    f = np.array([[1.0, DT_S], [0.0, 1.0]])
    q = Q_TRUE * np.array([[DT_S**3 / 3, DT_S**2 / 2], [DT_S**2 / 2, DT_S]])
    h = np.array([[1.0, 0.0]])
    prior = solve_discrete_are(f.T, h.T, q, np.array([[R_TRUE_M**2]]))
    k = prior @ h.T / (h @ prior @ h.T + R_TRUE_M**2)
    alpha, beta = k[0, 0], k[1, 0] * DT_S
    return DT_S * (alpha / beta - 0.5)


@pytest.mark.parametrize(
    ("q", "r_m", "nees", "nis"),
    [
        # told the camera is twice as noisy: it trusts the frames less than it should
        (Q_TRUE, 2 * R_TRUE_M, "below", "below"),
        # told the body moves ten times less: its covariance is far too small
        (Q_TRUE / 10, R_TRUE_M, "above", "above"),
        # told it moves ten times more: too large
        (Q_TRUE * 10, R_TRUE_M, "below", "below"),
    ],
)
def test_a_filter_told_the_wrong_noise_is_caught(track, q, r_m, nees, nis) -> None:
    got = _figures(track, q=q, r_m=r_m)
    for key, where in (("nees", nees), ("nis", nis)):
        if where is None:
            continue
        lo, hi = got[f"{key}_interval"]
        mean = got[f"{key}_mean"]
        assert not inside(mean, got[f"{key}_interval"])
        assert (mean < lo) if where == "below" else (mean > hi), (key, got)


def test_a_late_estimate_has_its_lag(track) -> None:
    on_time = _figures(track)
    got = _figures(track, late_s=0.03)
    assert got["velocity_lag_ms"] - on_time["velocity_lag_ms"] == pytest.approx(30.0, abs=1.0)
    # and its error grows: the NEES leaves its interval
    assert got["nees_mean"] > got["nees_interval"][1]


def test_the_interval_probability_is_the_callers(track) -> None:
    t, x, _ = track
    v = x[:, 1]
    narrow = velocity_consistency(
        t, v, v, np.ones_like(v), np.ones(10), t_true_s=t, v_true_fine=v, probability=0.5
    )
    wide = velocity_consistency(
        t, v, v, np.ones_like(v), np.ones(10), t_true_s=t, v_true_fine=v, probability=0.99
    )
    assert wide["nis_interval"][0] < narrow["nis_interval"][0] < 3.0
    assert 3.0 < narrow["nis_interval"][1] < wide["nis_interval"][1]


def test_no_samples_and_no_variance() -> None:
    empty = np.zeros(0)
    got = velocity_consistency(empty, empty, empty, empty, empty, t_true_s=empty, v_true_fine=empty)
    assert got["nees_samples"] == got["nis_samples"] == 0
    assert all(math.isnan(got[k]) for k in ("velocity_rmse_mps", "velocity_lag_ms",
                                             "nees_mean", "nis_mean"))  # fmt: skip
    assert not inside(got["nees_mean"], got["nees_interval"])
    # an estimate without a variance (not initialised: infinite, or zero) is no NEES sample
    t = np.arange(4.0)
    got = velocity_consistency(
        t, np.ones(4), np.zeros(4), np.array([1.0, 0.0, math.inf, 2.0]), np.ones(3),
        t_true_s=t, v_true_fine=np.zeros(4),
    )  # fmt: skip
    assert got["nees_samples"] == 2 and got["nees_mean"] == pytest.approx((1.0 + 0.25) / 2)
    assert got["velocity_rmse_mps"] == 1.0


def test_inside() -> None:
    assert inside(1.0, (0.9, 1.1)) and inside(0.9, [0.9, 1.1])
    assert not inside(1.2, (0.9, 1.1)) and not inside(0.8, (0.9, 1.1))
    assert not inside(math.nan, (0.9, 1.1)) and not inside(1.0, (math.nan, math.nan))


def _steady_state_errors(tracks: int, n: int, seed: int) -> np.ndarray:
    """The normalised velocity errors ``(n, tracks)`` of the steady-state Kalman filter (the
    discrete Riccati equation's gain and covariance) on ``tracks`` independent tracks of the
    model it is told, one estimate a frame: consistent by construction, its errors correlated
    from frame to frame."""
    rng = np.random.default_rng(seed)
    f = np.array([[1.0, DT_S], [0.0, 1.0]])
    q = Q_TRUE * np.array([[DT_S**3 / 3, DT_S**2 / 2], [DT_S**2 / 2, DT_S]])
    h = np.array([[1.0, 0.0]])
    prior = solve_discrete_are(f.T, h.T, q, np.array([[R_TRUE_M**2]]))
    s = (h @ prior @ h.T)[0, 0] + R_TRUE_M**2
    k = (prior @ h.T)[:, 0] / s
    post = prior - np.outer(k, k) * s
    x = np.zeros((tracks, 2))
    est = rng.multivariate_normal(np.zeros(2), post, size=tracks)  # the steady state's error
    z = np.zeros((n, tracks))
    for t in range(n):
        x = x @ f.T + rng.multivariate_normal(np.zeros(2), q, size=tracks)
        meas = x[:, 0] + R_TRUE_M * rng.standard_normal(tracks)
        est = est @ f.T
        est += np.outer(meas - est[:, 0], k)
        z[t] = (est[:, 1] - x[:, 1]) / math.sqrt(post[1, 1])
    return z


def test_the_nees_interval_holds_its_probability_on_correlated_estimates() -> None:
    """A consistent filter read at every frame (its errors carry over): the interval for the
    independent samples the estimates are worth leaves out about 5 % of the tracks, as a 95 %
    interval should; the one for as many independent samples leaves out about 19 %.  A filter
    whose variance is 1.44 times too small is still caught on nearly every track."""
    z = _steady_state_errors(400, 600, seed=0)

    def left_out(scale: float, independent: bool) -> float:
        out = 0
        for col in z.T:
            zz = scale * col
            n = len(zz) if independent else effective_samples(zz)
            out += not inside(float(np.mean(zz**2)), chi2_mean_interval(1, n))
        return out / z.shape[1]

    assert 0.02 <= left_out(1.0, independent=False) <= 0.08
    assert left_out(1.0, independent=True) > 0.12
    assert left_out(1.2, independent=False) >= 0.95


def test_effective_samples_of_independent_and_of_correlated_values() -> None:
    rng = np.random.default_rng(0)
    white = rng.standard_normal(2000)
    assert 0.9 * 2000 < effective_samples(white) <= 2000
    # a normal AR(1) series, rho_j = phi^j: tau = 1 + 2 sum phi^(2j) = (1 + phi^2) / (1 - phi^2)
    phi, n = 0.8, 4000
    ar = np.zeros(n)
    for k in range(1, n):
        ar[k] = phi * ar[k - 1] + math.sqrt(1 - phi**2) * rng.standard_normal()
    tau = (1 + phi**2) / (1 - phi**2)
    assert effective_samples(ar) == pytest.approx(n / tau, rel=0.2)
    assert effective_samples(np.ones(10)) == 10.0
    assert effective_samples(np.array([1.0, 2.0])) == 2.0


def _ar1(rng: np.random.Generator, phi: float, shape: tuple[int, ...]) -> np.ndarray:
    """Unit-variance normal AR(1) series along axis 0 (``rho_j = phi^j``)."""
    x = np.zeros(shape)
    x[0] = rng.standard_normal(shape[1:])
    for k in range(1, shape[0]):
        x[k] = phi * x[k - 1] + math.sqrt(1 - phi**2) * rng.standard_normal(shape[1:])
    return x


def test_a_3_dof_nees_interval_holds_its_probability_on_correlated_estimates() -> None:
    """``twin estimator tune``'s velocity NEES (3 dof, a full covariance): errors whitened by
    their covariance, correlated from sample to sample (three AR(1) axes of different memory,
    seen through a covariance that mixes them), are worth ``n`` over the axes' mean ``tau``;
    the chi-square(3) interval for that many leaves out about 5 % of the tracks, the one for
    ``n`` independent samples far more.  One axis alone is the 1-dof figure."""
    rng = np.random.default_rng(1)
    tracks, n = 600, 600
    phis = np.array([0.9, 0.7, 0.5])
    w = np.stack([_ar1(rng, p, (n, tracks)) for p in phis], axis=2)  # (n, tracks, 3)
    a = rng.standard_normal((3, 3)) + 2.0 * np.eye(3)
    cov = np.broadcast_to(a @ a.T, (n, 3, 3))
    chol = np.linalg.cholesky(cov[0])
    tau = np.mean((1 + phis**2) / (1 - phis**2))
    out_eff = out_iid = 0
    for t in range(tracks):
        err = w[:, t] @ chol.T  # errors whose covariance is cov
        z = whitened(err, cov)
        np.testing.assert_allclose(np.einsum("nd,nd->n", z, z), nees(err, cov), rtol=1e-9)
        n_eff = effective_samples(z)
        if t < 20:
            assert n_eff == pytest.approx(n / tau, rel=0.35)
        mean = float(nees(err, cov).mean())
        out_eff += not inside(mean, chi2_mean_interval(3, n_eff))
        out_iid += not inside(mean, chi2_mean_interval(3, n))
    assert 0.02 <= out_eff / tracks <= 0.08
    assert out_iid / tracks > 0.2
    assert effective_samples(w[:, 0, :1]) == effective_samples(w[:, 0, 0])


def test_a_gated_filters_nis_interval_holds_its_probability() -> None:
    """The NIS of the frames a gate at 0.999 let through is a chi-square cut at the gate (mean
    2.985 for 3 dof, not 3): its interval holds 95 % of 2000 flights of 2800 such frames,
    centred on that mean."""
    from scipy.stats import chi2

    gate = chi2.ppf(0.999, 3)
    rng = np.random.default_rng(0)
    draws = rng.chisquare(3, size=(2000, 2900))
    means = np.array([d[d < gate][:2800].mean() for d in draws])
    lo, hi = gated_chi2_mean_interval(3, 2800, 0.999)
    left_out = np.mean((means < lo) | (means > hi))
    assert 0.04 <= left_out <= 0.06, left_out
    assert lo < 2.985 < hi and (lo, hi) != pytest.approx(chi2_mean_interval(3, 2800))
    assert gated_chi2_mean_interval(3, 2800, 1.0) == chi2_mean_interval(3, 2800)  # no gate
    # the gated mean, to the truncated chi-square's
    assert np.mean(means) == pytest.approx(3 * chi2.cdf(gate, 5) / 0.999, abs=2e-3)
    gated_lo, gated_hi = gated_chi2_mean_interval(3, 200_000, 0.999)
    assert 0.5 * (gated_lo + gated_hi) == pytest.approx(2.9846, abs=2e-4)
