"""Tune the velocity estimator on recorded data (``twin estimator tune``) and report how it and
three classic differentiators do on the same frames.

Figures of one estimator on a :class:`twin.estimation.sources.Recording` (:func:`figures`):
forward-velocity RMSE against the truth, or, for recorded data, against a Rauch-Tung-Striebel
smoothed reference (filterpy's ``rts_smoother`` with the tuned motion model, on the frames the
filter accepted: how far the causal filter is from what the whole take allows); the median
absolute error (the RMSE of the ungated baselines is the outliers'); lag
(``twin.onboard.consistency.lag_s``); mean NEES of the velocity (3 dof, against the truth) and
mean NIS (3 dof), each with its chi-square 95 % interval (the NEES's for the independent samples
its estimates, correlated from frame to frame, are worth:
``twin.onboard.consistency.effective_samples``);
innovation whiteness (normalised autocorrelation at lags 1-20 against +-1.96/sqrt(N));
outliers rejected; frames lost and the RMSE while the estimate is stale.

The search (:func:`tune`, Optuna's TPE sampler, seeded) is over the motion model (constant
velocity, constant acceleration, Singer) and its noise, or, with an accelerometer in the data,
the IMU-aided filter's noise. The objective is the Gaussian negative log-likelihood: of the
truth under the estimate (velocity; this is NEES plus the log-determinant: small errors that
the filter also predicts) where there is truth, of the innovations (filterpy's
log-likelihood, maximum likelihood) where there is none, over a fixed set of frames: every
valid frame, rejected by the trial's gate or not (so that rejecting gains nothing), but for the
outliers that the given filter rejects, taken out once before the search (marker swaps would
otherwise swamp the likelihood). Where the truth is known the mocap's
noise is too (a twin run): R stays at it. On recorded data R stays at the given config's (set
it to the camera's noise, as Motive's calibration reports it) unless asked to search it: with
a motion model that cannot follow the body's jolts, the likelihood trades R for process noise
(on the sample take a constant-velocity model's most likely R is 15 um, q 3 m^2/s^3).

Baselines (:func:`baselines`), each causal on the frames as they arrive, outliers not gated:
central finite difference ``(p[k] - p[k-2]) / (t[k] - t[k-2])`` (it describes frame k-1: half
a frame late on top of the latency), the same low-passed by a 2nd-order Butterworth (scipy,
cut-off ``cutoff_hz``), and an alpha-beta filter with Kalata's gains (P. R. Kalata, IEEE
Trans. AES-20(2), 1984: tracking index ``lambda = sigma_w T^2 / sigma_v``, from memory, not
checked here) for the constant-velocity model's ``q`` and R. The Kalata bound is that filter's
steady-state velocity standard deviation (the discrete Riccati equation of the same model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from filterpy.kalman import KalmanFilter, rts_smoother
from scipy.linalg import solve_discrete_are
from scipy.signal import butter, lfilter

from aero.readings import forward_speed
from twin.estimation.sources import Recording
from twin.onboard.consistency import (
    chi2_mean_interval,
    effective_samples,
    gated_chi2_mean_interval,
    lag_s,
    nees,
    whitened,
)
from twin.onboard.estimator import EstimatorConfig, VelocityEstimator, run_series, transition

_US_PER_S = 1_000_000
_SETTLE_S = 1.0  # figures skip the first second: the filters' start-up transient
_WHITENESS_LAGS = 20
_BUTTER_ORDER = 2
DEFAULT_CUTOFF_HZ = 5.0  # the filtered difference's cut-off: above the legs' 1.5-2 Hz sway


@dataclass
class Series:
    """One estimator's forward velocity at the query times, and what the figures need."""

    name: str
    t_s: np.ndarray
    v_forward_mps: np.ndarray
    velocity_mps: np.ndarray  # (n, 3) world
    cov_v: np.ndarray | None  # (n, 3, 3)
    stale: np.ndarray  # (n,) bool
    est: VelocityEstimator | None = None


@dataclass
class Reference:
    """What the estimates are compared with: the truth, or the smoothed reference."""

    kind: str  # "truth" or "RTS-smoothed reference"
    t_s: np.ndarray
    velocity_mps: np.ndarray  # (n, 3)


def query_times_us(rec: Recording) -> np.ndarray:
    """One estimate as each frame arrives (what the policy could read then), after the
    start-up second."""
    t = np.array(sorted({f.arrival_time_us for f in rec.frames}), dtype=np.int64)
    return t[t >= t[0] + round(_SETTLE_S * _US_PER_S)]


def _headings(rec: Recording, times_us: np.ndarray) -> np.ndarray:
    """The last measured heading known at each time."""
    arr = np.array([f.arrival_time_us for f in rec.frames])
    yaw = np.array([f.yaw_rad for f in rec.frames])
    idx = np.clip(np.searchsorted(arr, times_us, side="right") - 1, 0, len(yaw) - 1)
    return yaw[idx]


def on_recording(cfg: EstimatorConfig, rec: Recording) -> EstimatorConfig:
    """``cfg`` with the IMU-aided filter told the step of the recording's motion
    (``Recording.motion_step_s``: a twin run's physics step)."""
    if cfg.imu is None or cfg.imu.motion_step_s == rec.motion_step_s:
        return cfg
    imu = cfg.imu.model_copy(update={"motion_step_s": rec.motion_step_s})
    return cfg.model_copy(update={"imu": imu})


def run_kalman(rec: Recording, cfg: EstimatorConfig, name: str = "Kalman") -> Series:
    """The estimator of ``cfg`` over the recording, as the live loop would run it."""
    est = VelocityEstimator(on_recording(cfg, rec))
    est.innovations = []
    q = query_times_us(rec)
    out = run_series(est, rec.frames, q, rec.imu if cfg.aiding == "imu" else ())
    v = np.array([e.velocity_mps for e in out])
    yaw = np.array([e.yaw_rad for e in out])
    fwd = forward_speed(v[:, 0], v[:, 1], yaw)
    cov = np.array([e.cov[3:6, 3:6] for e in out])
    stale = np.array([e.stale for e in out])
    return Series(name, q / _US_PER_S, fwd, v, cov, stale, est)


def reference(rec: Recording, cfg: EstimatorConfig | None = None) -> Reference:
    """The truth if the recording has one, else the RTS-smoothed fit of the valid frames with
    ``cfg``'s mocap-only motion model and R (the tuned one: the data's most likely), without
    the frames that ``cfg``'s filter rejects as outliers."""
    if rec.has_truth:
        assert rec.truth_velocity_mps is not None and rec.truth_times_us is not None
        return Reference("truth", rec.truth_times_us / _US_PER_S, rec.truth_velocity_mps)
    assert cfg is not None
    mocap_only = cfg.model_copy(update={"aiding": "none"})
    est = VelocityEstimator(mocap_only)
    for f in rec.frames:
        est.update(f)
    rejected = {t for t, _, ok in est.nis_log if not ok}
    good = [f for f in rec.frames if f.valid and f.capture_time_us not in rejected]
    dim = mocap_only.dim_x
    kf = KalmanFilter(dim_x=dim, dim_z=3)
    kf.H = np.hstack([np.eye(3), np.zeros((3, dim - 3))])
    kf.R = cfg.measurement_noise_std_m**2 * np.eye(3)
    kf.x = np.zeros((dim, 1))
    kf.x[:3, 0] = good[0].position_m
    kf.P = np.diag([cfg.measurement_noise_std_m**2] * 3 + [1.0] * (dim - 3))
    fs, qs, mu, cov = [], [], [], []
    prev = good[0].capture_time_us
    for f in good:
        fk, qk = est._transition(max(f.capture_time_us - prev, 1))
        prev = f.capture_time_us
        kf.predict(F=fk, Q=qk)
        kf.update(f.position_m)
        fs.append(fk)
        qs.append(qk)
        mu.append(kf.x.copy())
        cov.append(kf.P.copy())
    # filterpy's rts_smoother takes Fs[k] (and Qs[k]) as the step from frame k to k + 1
    xs, _, _, _ = rts_smoother(np.array(mu), np.array(cov), fs[1:] + fs[-1:], qs[1:] + qs[-1:])
    t = np.array([f.capture_time_us for f in good]) / _US_PER_S
    return Reference("RTS-smoothed reference", t, xs[:, 3:6, 0])


def baselines(
    rec: Recording, cfg: EstimatorConfig, cutoff_hz: float = DEFAULT_CUTOFF_HZ
) -> list[Series]:
    """Central difference, filtered central difference, Kalata alpha-beta (module docstring),
    at the Kalman filter's query times."""
    q = query_times_us(rec)
    yaw = _headings(rec, q)
    good = [f for f in rec.frames if f.valid]
    t = np.array([f.capture_time_us for f in good]) / _US_PER_S
    arr = np.array([f.arrival_time_us for f in good])
    p = np.array([f.position_m for f in good])
    # central difference at frame k-1, known when frame k arrives
    cd = np.zeros_like(p)
    cd[2:] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    period_s = float(np.median(np.diff(t)))
    b, a = butter(_BUTTER_ORDER, cutoff_hz * 2.0 * period_s)  # normalised to Nyquist
    fcd = np.zeros_like(cd)
    fcd[2:] = lfilter(b, a, cd[2:], axis=0)
    # alpha-beta, Kalata's gains for the CV model's q and R at the frame period
    sigma_w = math.sqrt(cfg.accel_noise_psd / period_s)
    alpha, beta = kalata_gains(sigma_w * period_s**2 / cfg.measurement_noise_std_m)
    ab = np.zeros_like(p)
    x, v = p[0].copy(), np.zeros(3)
    for k in range(1, len(p)):
        dt = t[k] - t[k - 1]
        x_pred = x + v * dt
        res = p[k] - x_pred
        x = x_pred + alpha * res
        v = v + beta / dt * res
        ab[k] = v
    idx = np.clip(np.searchsorted(arr, q, side="right") - 1, 0, len(p) - 1)
    out = []
    for name, vel in (
        ("central difference", cd),
        (f"filtered difference ({cutoff_hz:g} Hz)", fcd),
        (f"alpha-beta (Kalata, a={alpha:.3f} b={beta:.3f})", ab),
    ):
        vq = vel[idx]
        fwd = forward_speed(vq[:, 0], vq[:, 1], yaw)
        out.append(Series(name, q / _US_PER_S, fwd, vq, None, np.zeros(len(q), bool)))
    return out


def kalata_gains(tracking_index: float) -> tuple[float, float]:
    """Kalata's steady-state alpha and beta for the tracking index ``lambda``."""
    lam = tracking_index
    r = (4.0 + lam - math.sqrt(8.0 * lam + lam * lam)) / 4.0
    alpha = 1.0 - r * r
    return alpha, 2.0 * (2.0 - alpha) - 4.0 * math.sqrt(1.0 - alpha)


def kalata_bound_mps(cfg: EstimatorConfig, period_s: float, latency_s: float) -> float:
    """The constant-velocity Kalman filter's steady-state velocity standard deviation for its
    ``q`` and R at ``period_s`` (discrete Riccati equation), predicted over the latency: the
    least RMSE it can reach on motion of its own model."""
    f, q = transition("constant_velocity", period_s, cfg.accel_noise_psd)
    f1, q1 = f[::3, ::3], q[::3, ::3]
    h = np.array([[1.0, 0.0]])
    r = np.array([[cfg.measurement_noise_std_m**2]])
    prior = solve_discrete_are(f1.T, h.T, q1, r)
    post = prior - prior @ h.T @ np.linalg.inv(h @ prior @ h.T + r) @ h @ prior
    fl, ql = transition("constant_velocity", latency_s, cfg.accel_noise_psd)
    fl1, ql1 = fl[::3, ::3], ql[::3, ::3]
    now = fl1 @ post @ fl1.T + ql1
    return float(math.sqrt(now[1, 1]))


def figures(s: Series, ref: Reference, rec: Recording) -> dict[str, Any]:
    """The figures of one estimator against the reference (module docstring)."""
    v_ref = np.stack([np.interp(s.t_s, ref.t_s, ref.velocity_mps[:, i]) for i in range(3)], 1)
    yaw = _headings(rec, np.round(s.t_s * _US_PER_S).astype(np.int64))
    fwd_ref = forward_speed(v_ref[:, 0], v_ref[:, 1], yaw)
    inside = (s.t_s >= ref.t_s[0]) & (s.t_s <= ref.t_s[-1])
    err = s.v_forward_mps - fwd_ref
    yaw_fine = np.interp(ref.t_s, s.t_s, yaw)
    ref_fwd_fine = forward_speed(ref.velocity_mps[:, 0], ref.velocity_mps[:, 1], yaw_fine)
    lag = lag_s(s.t_s[inside], s.v_forward_mps[inside], ref.t_s, ref_fwd_fine)
    out: dict[str, Any] = {
        "estimator": s.name,
        "rmse_mps": _rms(err[inside]),
        "median_abs_error_mps": float(np.median(np.abs(err[inside]))) if inside.any() else None,
        "lag_ms": lag * 1e3 if math.isfinite(lag) else None,
        "stale_frac": float(s.stale.mean()) if len(s.stale) else 0.0,
        "rmse_stale_mps": _rms(err[inside & s.stale]) if (inside & s.stale).any() else None,
    }
    if s.cov_v is not None and ref.kind == "truth":
        err_v, cov_v = s.velocity_mps[inside] - v_ref[inside], s.cov_v[inside]
        e = nees(err_v, cov_v)
        n_eff = effective_samples(whitened(err_v, cov_v))
        out["nees_mean"] = float(e.mean())
        # for the independent samples the estimates a frame apart are worth
        out["nees_interval_95"] = list(chi2_mean_interval(3, n_eff))
        out["nees_effective_samples"] = n_eff
    else:
        out["nees_mean"], out["nees_interval_95"] = None, None
        out["nees_effective_samples"] = None
    est = s.est
    if est is not None:
        nis = np.array([v for t, v, ok in est.nis_log if ok])
        out["nis_mean"] = float(nis.mean()) if len(nis) else None
        # of the frames its gate let through
        gate = est.cfg.gate_probability
        out["nis_interval_95"] = list(gated_chi2_mean_interval(3, len(nis), gate))
        ac = whiteness(np.array(est.innovations))
        out["innovation_autocorr_lag1"] = ac["lag1"]
        out["innovation_white_frac"] = ac["inside_frac"]
        out["outliers_rejected"] = est.rejected_outliers
        out["frames_dropped"] = est.dropped
        out["reinitialised"] = est.reinitialised
    else:
        for k in ("nis_mean", "nis_interval_95", "innovation_autocorr_lag1",
                  "innovation_white_frac", "outliers_rejected", "reinitialised"):  # fmt: skip
            out[k] = None
        out["frames_dropped"] = sum(not f.valid for f in rec.frames)
    return out


def whiteness(innov: np.ndarray, lags: int = _WHITENESS_LAGS) -> dict[str, Any]:
    """Normalised autocorrelation of the (per-axis normalised) innovations at lags 1..``lags``,
    averaged over the axes: its value at lag 1 and the share of lags inside +-1.96/sqrt(N), the
    95 % band of white noise."""
    if len(innov) <= lags + 1:
        return {"lag1": None, "inside_frac": None, "autocorr": []}
    x = innov - innov.mean(axis=0)
    den = (x * x).sum(axis=0)
    ac = np.array([((x[k:] * x[:-k]).sum(axis=0) / den).mean() for k in range(1, lags + 1)])
    band = 1.96 / math.sqrt(len(innov))
    return {"lag1": float(ac[0]), "inside_frac": float(np.mean(np.abs(ac) <= band)),
            "autocorr": ac.tolist()}  # fmt: skip


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


OBJECTIVES = ("likelihood", "rmse")


def objective(rec: Recording, cfg: EstimatorConfig, kind: str = "likelihood") -> float:
    """Lower is better.  ``likelihood``: the negative log-likelihood per sample (module
    docstring); ``rmse``: the forward-velocity RMSE against the truth (recordings with one),
    accuracy alone, whatever the covariance says."""
    s = run_kalman(rec, cfg)
    est = s.est
    assert est is not None
    if kind == "rmse":
        if not rec.has_truth:
            raise ValueError("the rmse objective needs the truth")
        ref = reference(rec)
        return figures(s, ref, rec)["rmse_mps"]
    if rec.has_truth:
        ref = reference(rec)
        v_ref = np.stack(
            [np.interp(s.t_s, ref.t_s, ref.velocity_mps[:, i]) for i in range(3)], axis=1
        )
        assert s.cov_v is not None
        e = nees(s.velocity_mps - v_ref, s.cov_v)
        logdet = np.linalg.slogdet(s.cov_v)[1]
        return float(np.mean(0.5 * (e + logdet)))
    return float(-est.log_likelihood_all / max(est.processed, 1))


def suggest(trial, base: EstimatorConfig, *, imu: bool, search_r: bool) -> EstimatorConfig:
    """One trial's estimator: the search space (module docstring) over ``base``.  The bounds
    (log-uniform) are choices: two decades or more either side of the shipped figures and of the
    sweeps in ``configs/estimation.yaml``'s comments; R from 10 um (a lab system's jitter) to
    10 mm (a poorly calibrated one)."""
    upd: dict[str, Any] = {}
    if imu:
        assert base.imu is not None
        upd["aiding"] = "imu"
        upd["imu"] = base.imu.model_copy(
            update={
                "accel_noise_density_mps2_rthz": trial.suggest_float(
                    "accel_noise_density_mps2_rthz", 1e-3, 0.2, log=True
                ),
                "vertical_noise_density_mps2_rthz": trial.suggest_float(
                    "vertical_noise_density_mps2_rthz", 1e-3, 0.2, log=True
                ),
                "accel_bias_walk_mps2_rts": trial.suggest_float(
                    "accel_bias_walk_mps2_rts", 1e-5, 1e-2, log=True
                ),
            }
        )
    else:
        upd["aiding"] = "none"
        model = trial.suggest_categorical(
            "model", ["constant_velocity", "constant_acceleration", "singer"]
        )
        upd["model"] = model
        if model == "constant_velocity":
            upd["accel_noise_psd"] = trial.suggest_float("accel_noise_psd", 1e-3, 1e2, log=True)
        elif model == "constant_acceleration":
            upd["jerk_noise_psd"] = trial.suggest_float("jerk_noise_psd", 1e-2, 1e5, log=True)
        else:
            upd["singer_tau_s"] = trial.suggest_float("singer_tau_s", 0.01, 2.0, log=True)
            upd["singer_accel_std_mps2"] = trial.suggest_float(
                "singer_accel_std_mps2", 0.05, 30.0, log=True
            )
    if search_r:
        upd["measurement_noise_std_m"] = trial.suggest_float(
            "measurement_noise_std_m", 1e-5, 1e-2, log=True
        )
    return EstimatorConfig.model_validate(base.model_copy(update=upd).model_dump())


def without_outliers(rec: Recording, cfg: EstimatorConfig) -> Recording:
    """The recording with the frames that ``cfg``'s filter rejects as outliers marked invalid."""
    import dataclasses

    est = VelocityEstimator(on_recording(cfg, rec))
    run_series(est, rec.frames, [rec.frames[-1].arrival_time_us], rec.imu)
    out = {t for t, _, ok in est.nis_log if not ok}
    frames = [dataclasses.replace(f, valid=False) if f.capture_time_us in out else f
              for f in rec.frames]  # fmt: skip
    return dataclasses.replace(rec, frames=frames)


def tune(
    rec: Recording,
    base: EstimatorConfig,
    *,
    trials: int,
    seed: int,
    storage: Any,
    study_name: str = "twin-estimator-tune",
    imu: bool = False,
    search_r: bool = False,
    objective_kind: str = "likelihood",
    progress=None,
) -> tuple[EstimatorConfig, Any]:
    """Search with Optuna (TPE, seeded) in ``storage`` (an Optuna storage, as
    ``twin.studies.open_storage`` opens one, or its URL); returns the best estimator and the
    study.  A study of that name already in the storage is continued (several workers on one
    PostgreSQL storage share it).  ``objective_kind``: one of ``OBJECTIVES``.
    ``search_r``: search R as well (recorded data whose mocap noise is not known); else R stays
    at the twin run's mocap noise or at ``base``'s."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    search_r = search_r and not rec.has_truth
    if not rec.has_truth:
        rec = without_outliers(rec, base if rec.imu else base.model_copy(update={"aiding": "none"}))
    if rec.mocap is not None:
        base = base.model_copy(update={"measurement_noise_std_m": rec.mocap.position_noise_std_m})
    study = optuna.create_study(
        study_name=study_name,
        storage=storage,
        sampler=optuna.samplers.TPESampler(seed=seed),
        direction="minimize",
        load_if_exists=True,
    )

    def run(trial) -> float:
        cfg = suggest(trial, base, imu=imu, search_r=search_r)
        try:
            # far-out figures can break the covariance (negative variances): scored worst
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                value = objective(rec, cfg, objective_kind)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            value = math.inf  # numerically broken at these figures: the worst score
        if progress is not None:
            progress()
        return value if math.isfinite(value) else 1e12

    study.optimize(run, n_trials=trials)
    best = suggest(optuna.trial.FixedTrial(study.best_params), base, imu=imu, search_r=search_r)
    return best, study


def compare(
    rec: Recording, before: EstimatorConfig, after: EstimatorConfig | None
) -> tuple[list[dict[str, Any]], list[Series], Reference]:
    """The part-1 table: the Kalman filter before (and after) tuning and the baselines (alpha-
    beta with ``before``'s q and R), on the same frames against the same reference (the RTS
    reference with ``before``'s model, independent of the search)."""
    ref = reference(rec, before)
    series = [run_kalman(rec, before, "Kalman (given config)")]
    if after is not None:
        series.append(run_kalman(rec, after, "Kalman (tuned)"))
    series += baselines(rec, before)
    rows = [figures(s, ref, rec) for s in series]
    return rows, series, ref


def table(rows: list[dict[str, Any]], ref_kind: str) -> str:
    """The comparison as a text table."""

    def f(v, fmt="{:.4f}"):
        missing = v is None or (isinstance(v, float) and not math.isfinite(v))
        return "-" if missing else fmt.format(v)

    def interval(v):
        return "-" if v is None else f"[{v[0]:.2f}, {v[1]:.2f}]"

    head = (
        f"{'estimator':<42} {'RMSE m/s':>9} {'med|e|':>7} {'lag ms':>7} {'NEES':>7} {'95 %':>13} "
        f"{'NIS':>6} {'95 %':>13} {'ac(1)':>6} {'white':>5} {'outl':>4} {'drop':>4}"
    )
    lines = [f"against the {ref_kind}", head]
    for r in rows:
        lines.append(
            f"{r['estimator'][:42]:<42} {f(r['rmse_mps']):>9} "
            f"{f(r['median_abs_error_mps']):>7} {f(r['lag_ms'], '{:.1f}'):>7} "
            f"{f(r['nees_mean'], '{:.3f}'):>7} {interval(r['nees_interval_95']):>13} "
            f"{f(r['nis_mean'], '{:.3f}'):>6} {interval(r['nis_interval_95']):>13} "
            f"{f(r['innovation_autocorr_lag1'], '{:.2f}'):>6} "
            f"{f(r['innovation_white_frac'], '{:.2f}'):>5} "
            f"{f(r['outliers_rejected'], '{}'):>4} {f(r['frames_dropped'], '{}'):>4}"
        )
    return "\n".join(lines)


def plot(series: list[Series], ref: Reference, rec: Recording, folder: Path) -> list[Path]:
    """``velocity.png`` (each estimator against the reference), ``nis.png`` (the Kalman
    filters' NIS over time with the 3-dof 95 % band) and ``innovation_autocorr.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.stats import chi2

    paths = []
    fig, ax = plt.subplots(figsize=(11, 4.5))
    yaw = _headings(rec, np.round(ref.t_s * _US_PER_S).astype(np.int64))
    fwd_ref = forward_speed(ref.velocity_mps[:, 0], ref.velocity_mps[:, 1], yaw)
    ax.plot(ref.t_s, fwd_ref, "k", lw=1.5, label=ref.kind)
    for s in series:
        ax.plot(s.t_s, s.v_forward_mps, lw=0.8, label=s.name)
    ax.set(xlabel="t (s)", ylabel="forward velocity (m/s)")
    ax.legend(fontsize=7)
    paths.append(folder / "velocity.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    kal = [s for s in series if s.est is not None]
    fig, ax = plt.subplots(figsize=(11, 3.5))
    for s in kal:
        assert s.est is not None
        log = np.array([(t / _US_PER_S, v) for t, v, _ in s.est.nis_log]).reshape(-1, 2)
        ax.semilogy(log[:, 0], log[:, 1], ".", ms=2, label=s.name)
    lo, hi = chi2.ppf([0.025, 0.975], 3)
    ax.axhspan(lo, hi, color="g", alpha=0.15, label="chi-square 3 dof, 95 %")
    ax.set(xlabel="capture time (s)", ylabel="NIS")
    ax.legend(fontsize=7)
    paths.append(folder / "nis.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for s in kal:
        assert s.est is not None and s.est.innovations is not None
        w = whiteness(np.array(s.est.innovations))
        if w["autocorr"]:
            ax.plot(range(1, len(w["autocorr"]) + 1), w["autocorr"], "o-", ms=3, label=s.name)
            band = 1.96 / math.sqrt(len(s.est.innovations))
            ax.axhspan(-band, band, color="g", alpha=0.1)
    ax.set(xlabel="lag (frames)", ylabel="innovation autocorrelation")
    ax.legend(fontsize=7)
    paths.append(folder / "innovation_autocorr.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
