"""The velocity estimator against known answers: exact ramps, the steady-state Kalman filter,
dropouts, outliers, latency compensation, the project's forward-velocity bar."""

import math

import numpy as np
import pytest
import yaml
from filterpy.common import Q_continuous_white_noise
from scipy.linalg import solve_discrete_are

from twin.config import validate
from twin.errors import InputError
from twin.onboard.estimator import (
    EstimationFile,
    EstimatorConfig,
    VelocityEstimator,
    estimate_series,
    load_estimation,
    transition,
)
from twin.onboard.mocap import MocapConfig, MocapFrame, MocapModel, simulate

PERIOD_US = 10_000  # 100 Hz mocap
DT_S = PERIOD_US / 1e6


@pytest.fixture(scope="module")
def files() -> EstimationFile:
    return load_estimation()


@pytest.fixture(scope="module")
def cfg(files) -> EstimatorConfig:
    """The mocap-only filter (``aiding: none``), as configured otherwise."""
    return files.estimator.model_copy(update={"aiding": "none"})


def _clean_mocap(files, **update) -> MocapConfig:
    faults = {"dropout_prob": 0.0, "burst_prob": 0.0, "outlier_prob": 0.0}
    return files.mocap.model_copy(update={**faults, **update})


def _frame(k: int, position_m, valid: bool = True, latency_us: int = 0) -> MocapFrame:
    t = k * PERIOD_US
    return MocapFrame(t, t + latency_us, np.asarray(position_m, dtype=float), 0.0, valid, False)


def _steady_state_axis(cfg: EstimatorConfig) -> tuple[np.ndarray, np.ndarray]:
    """The closed-form steady-state prior and posterior of one CV axis at 100 Hz."""
    f1 = np.array([[1.0, DT_S], [0.0, 1.0]])
    q1 = cfg.accel_noise_psd * np.array([[DT_S**3 / 3, DT_S**2 / 2], [DT_S**2 / 2, DT_S]])
    h1 = np.array([[1.0, 0.0]])
    r1 = np.array([[cfg.measurement_noise_std_m**2]])
    prior = solve_discrete_are(f1.T, h1.T, q1, r1)
    post = prior - prior @ h1.T @ np.linalg.inv(h1 @ prior @ h1.T + r1) @ h1 @ prior
    return prior, post


def _axis_block(p: np.ndarray, axis: int) -> np.ndarray:
    idx = [axis, 3 + axis]
    return p[np.ix_(idx, idx)]


# -- the model -------------------------------------------------------------------------------


@pytest.mark.parametrize(("model", "dim"), [("constant_velocity", 2), ("constant_acceleration", 3)])
def test_transition_matches_filterpy_and_composes_exactly(model, dim):
    f, q = transition(model, 0.013, 2.0)
    ref = Q_continuous_white_noise(dim, 0.013, 2.0, block_size=3, order_by_dim=False)
    np.testing.assert_allclose(q, ref, rtol=1e-12)
    # exact discretisation: predicting over a then b is predicting over a + b, which is why a
    # dropped or rejected frame needs no special handling
    fa, qa = transition(model, 0.01, 2.0)
    fb, qb = transition(model, 0.03, 2.0)
    fab, qab = transition(model, 0.04, 2.0)
    np.testing.assert_allclose(fb @ fa, fab, rtol=1e-12)
    np.testing.assert_allclose(fb @ qa @ fb.T + qb, qab, rtol=1e-9, atol=1e-18)


# -- 1. exact on noise-free ramps ------------------------------------------------------------


def test_constant_velocity_is_tracked_exactly(cfg):
    est = VelocityEstimator(cfg)
    v = np.array([0.7, 0.2, 0.0])
    for k in range(201):  # 2 s
        assert est.update(_frame(k, np.array([0.3, -0.1, 1.5]) + v * k * DT_S))
    e = est.estimate(200 * PERIOD_US)
    np.testing.assert_allclose(e.velocity_mps, v, atol=1e-6)
    assert e.forward_velocity(0.0) == pytest.approx(0.7, abs=1e-6)
    assert e.forward_velocity(math.pi / 2) == pytest.approx(0.2, abs=1e-6)
    assert est.accepted == 201 and est.rejected_outliers == 0


def test_constant_acceleration_is_tracked_exactly_by_the_ca_model(cfg):
    ca = cfg.model_copy(update={"model": "constant_acceleration"})
    est = VelocityEstimator(ca)
    assert est.kf.dim_x == 9
    v0, a = np.array([0.2, 0.0, 0.0]), np.array([0.5, -0.2, 0.1])
    n = 301  # 3 s: the CA filter's slowest mode is slower than the CV filter's
    for k in range(n):
        t = k * DT_S
        est.update(_frame(k, v0 * t + 0.5 * a * t * t))
    t_end = (n - 1) * DT_S
    e = est.estimate((n - 1) * PERIOD_US)
    np.testing.assert_allclose(e.velocity_mps, v0 + a * t_end, atol=1e-6)
    np.testing.assert_allclose(est.kf.x[6:9, 0], a, atol=1e-4)


# -- 2. the steady-state Kalman filter ---------------------------------------------------------


def test_covariance_converges_to_the_closed_form_steady_state(cfg):
    est = VelocityEstimator(cfg)
    for k in range(1000):
        est.update(_frame(k, np.zeros(3)))
    prior, post = _steady_state_axis(cfg)
    for axis in range(3):
        np.testing.assert_allclose(_axis_block(est.kf.P, axis), post, rtol=1e-6)
        # predicted one period on, the estimate carries the steady-state prior
        p_next = est.estimate(1000 * PERIOD_US).cov
        np.testing.assert_allclose(_axis_block(p_next, axis), prior, rtol=1e-6)
    assert np.allclose(est.kf.P[:3, 3:], np.diag(np.diag(est.kf.P[:3, 3:])))  # axes independent


def test_velocity_error_variance_matches_the_steady_state_posterior(cfg):
    # Simulate the truth from the filter's own model (white-noise acceleration of the same q),
    # so that the filter's covariance is the honest prediction of its error.
    rng = np.random.default_rng(3)
    n, burn_in = 20000, 200
    f1, q1 = transition("constant_velocity", DT_S, cfg.accel_noise_psd)
    f1, q1 = f1[::3, ::3], q1[::3, ::3]  # one axis
    chol = np.linalg.cholesky(q1)
    state = np.zeros((3, 2))  # per axis [p, v]
    noise_m = cfg.measurement_noise_std_m
    est = VelocityEstimator(cfg)
    errors = np.empty((n - burn_in, 3))
    for k in range(n):
        state = state @ f1.T + rng.standard_normal((3, 2)) @ chol.T
        est.update(_frame(k, state[:, 0] + noise_m * rng.standard_normal(3)))
        if k >= burn_in:
            errors[k - burn_in] = est.kf.x[3:6, 0] - state[:, 1]
    _, post = _steady_state_axis(cfg)
    assert np.abs(errors.mean(axis=0)).max() < 0.1 * math.sqrt(post[1, 1])
    # the error is correlated over ~10 frames: ~6000 independent samples, a few % of scatter
    assert errors.var() == pytest.approx(post[1, 1], rel=0.10)
    assert est.rejected_outliers <= 0.003 * n  # the 0.999 gate: ~0.1 % good frames rejected


# -- 3. a dropout burst ------------------------------------------------------------------------


def test_dropout_burst_predicts_grows_uncertainty_goes_stale_and_recovers(cfg, files):
    rng = np.random.default_rng(5)
    noise_m = files.mocap.position_noise_std_m
    est = VelocityEstimator(cfg)
    p, v = np.zeros(3), np.array([0.5, 0.0, 0.0])
    burst = range(300, 330)  # 30 frames, 0.3 s
    stds, stale = [], []
    for k in range(450):
        if k in burst:
            v = v + np.array([0.5, 0.0, 0.0]) * DT_S  # the body accelerates while unseen
        p = p + v * DT_S
        valid = k not in burst
        assert est.update(_frame(k, p + noise_m * rng.standard_normal(3), valid)) == valid
        if k == 299:
            before = est.estimate(k * PERIOD_US)
        if k in burst:
            e = est.estimate(k * PERIOD_US)
            # open loop: the velocity holds, the position advances at it
            np.testing.assert_allclose(e.velocity_mps, before.velocity_mps, rtol=1e-12)
            expected = before.position_m + before.velocity_mps * (k - 299) * DT_S
            np.testing.assert_allclose(e.position_m, expected, atol=1e-12)
            stds.append(e.velocity_std_mps[0])
            stale.append(e.stale)
        if k == 339:
            after = est.estimate(k * PERIOD_US)
    assert est.dropped == 30
    assert np.all(np.diff(stds) > 0)
    # stale once the newest accepted frame is more than max_prediction_s (0.1 s) old
    assert stale == [(k - 299) * DT_S > cfg.max_prediction_s + 1e-9 for k in burst]
    assert not after.stale
    # 0.15 m/s off at the burst's end; 10 frames later back inside 3 sigma of steady state
    _, post = _steady_state_axis(cfg)
    sigma_v = math.sqrt(post[1, 1])  # the configured filter's steady-state velocity std
    assert abs(before.velocity_mps[0] - 0.5) < 3 * sigma_v
    assert abs(v[0] - before.velocity_mps[0] - 0.15) < 3 * sigma_v
    assert abs(after.velocity_mps[0] - v[0]) < 3 * math.sqrt(post[1, 1])
    assert est.rejected_outliers == 0 and est.reinitialised == 0


# -- 4. outliers and the gate ------------------------------------------------------------------


def _steady(cfg, v, n=300, seed=0, noise_m=0.0005):
    rng = np.random.default_rng(seed)
    est = VelocityEstimator(cfg)
    for k in range(n):
        est.update(_frame(k, v * k * DT_S + noise_m * rng.standard_normal(3)))
    return est


def test_a_10cm_outlier_is_rejected_without_moving_the_estimate(cfg):
    v = np.array([0.6, 0.0, 0.0])
    with_outlier, without = _steady(cfg, v), _steady(cfg, v)
    jump = 0.10 * np.array([0.0, 0.6, 0.8])
    assert not with_outlier.update(_frame(300, v * 3.0 + jump))
    without.update(_frame(300, v * 3.0, valid=False))  # the same frame, simply missing
    assert with_outlier.rejected_outliers == 1
    assert with_outlier.last_nis > 10 * cfg.gate_threshold  # rejected by far, not by a hair
    for k in range(301, 305):
        for est in (with_outlier, without):
            est.update(_frame(k, v * k * DT_S))
    a, b = with_outlier.estimate(305 * PERIOD_US), without.estimate(305 * PERIOD_US)
    assert np.abs(a.velocity_mps - b.velocity_mps).max() < 1e-3
    assert np.abs(a.position_m - b.position_m).max() < 1e-6


def test_a_real_velocity_step_is_accepted(cfg):
    # 0.05 m/s in one frame is 5 m/s^2 for 10 ms, near the most a Phantom-class quadrotor can
    # do (g tan 35 deg = 6.9 m/s^2): the gate must let it through.
    v = np.array([0.5, 0.0, 0.0])
    rng = np.random.default_rng(1)
    est = VelocityEstimator(cfg)
    p = np.zeros(3)
    for k in range(400):
        if k == 300:
            v = v + np.array([0.05, 0.0, 0.0])
        p = p + v * DT_S
        assert est.update(_frame(k, p + 0.0005 * rng.standard_normal(3)))
    _, post = _steady_state_axis(cfg)
    assert abs(est.estimate(400 * PERIOD_US).velocity_mps[0] - 0.55) < 3 * math.sqrt(post[1, 1])


def test_a_persistent_jump_reinitialises_after_max_prediction(cfg):
    # e.g. the rigid body redefined in Motive: every frame from now on is 10 cm off
    v = np.array([0.6, 0.0, 0.0])
    est = _steady(cfg, v, noise_m=0.0)
    offset = np.array([0.0, 0.10, 0.0])
    accepted = [est.update(_frame(k, v * k * DT_S + offset)) for k in range(300, 330)]
    # rejected while the newest accepted frame is at most max_prediction_s old, then taken
    n_rejected = round(cfg.max_prediction_s / DT_S)
    assert accepted == [False] * n_rejected + [True] * (30 - n_rejected)
    assert est.reinitialised == 1 and est.rejected_outliers == n_rejected
    e = est.estimate(329 * PERIOD_US)
    assert not e.stale
    np.testing.assert_allclose(e.position_m, v * 3.29 + offset, atol=1e-3)
    np.testing.assert_allclose(e.velocity_mps, v, atol=0.01)


def test_out_of_order_and_repeated_frames_are_rejected_and_counted(cfg):
    est = _steady(cfg, np.array([0.5, 0.0, 0.0]), n=100)
    x = est.kf.x.copy()
    assert not est.update(_frame(99, [0.5, 0.0, 0.0]))  # same capture time again
    assert not est.update(_frame(50, [0.25, 0.0, 0.0]))  # older
    assert est.out_of_order == 2 and np.array_equal(est.kf.x, x)


# -- 5. latency compensation -------------------------------------------------------------------


def test_estimate_now_compensates_the_mocap_latency(files, cfg):
    mocap_cfg = _clean_mocap(files)
    assert mocap_cfg.latency_us == 10_000
    model = MocapModel(mocap_cfg, np.random.default_rng(2))
    est = VelocityEstimator(cfg)
    v = np.array([0.7, 0.2, 0.0])
    errors_now, errors_capture = [], []
    for t in range(0, 3_000_000, 1000):  # the twin's 1 kHz loop
        if model.due(t):
            model.capture(t, v * t / 1e6, 0.0)
        for frame in model.poll(t):
            est.update(frame)
        if t % 50_000 == 0 and t >= 1_000_000:  # the 20 Hz policy asks
            e = est.estimate(t)
            errors_now.append(np.linalg.norm(e.position_m - v * t / 1e6))
            errors_capture.append(np.linalg.norm(est.kf.x[:3, 0] - v * t / 1e6))
    lag_m = np.linalg.norm(v) * mocap_cfg.latency_s  # 7.3 mm
    # the filter itself sits at the capture time, one latency behind ...
    assert np.mean(errors_capture) == pytest.approx(lag_m, rel=0.1)
    # ... and estimate(now) brings it to the present, to within the noise (0.5 mm per axis)
    assert np.sqrt(np.mean(np.square(errors_now))) < 0.15 * lag_m


# -- 6. determinism, recorded data, config -----------------------------------------------------


def test_estimate_series_is_deterministic_and_equals_the_live_loop(files, cfg):
    t = np.arange(0, 2_000_000, 1000)
    pos = np.stack([0.5 * t / 1e6, np.zeros(len(t)), np.ones(len(t))], axis=1)
    frames = simulate(t, pos, np.zeros(len(t)), files.mocap, np.random.default_rng(4))
    queries = t[t % 50_000 == 0]
    a = estimate_series(frames, queries, cfg)
    b = estimate_series(frames, queries, cfg)
    assert [e.velocity_mps.tolist() for e in a] == [e.velocity_mps.tolist() for e in b]
    model = MocapModel(files.mocap, np.random.default_rng(4))
    est = VelocityEstimator(cfg)
    live = []
    for i, ti in enumerate(t):
        if model.due(ti):
            model.capture(int(ti), pos[i], 0.0)
        for frame in model.poll(int(ti)):
            est.update(frame)
        if ti % 50_000 == 0:
            live.append(est.estimate(int(ti)))
    assert [e.velocity_mps.tolist() for e in live] == [e.velocity_mps.tolist() for e in a]
    assert not a[0].initialised and a[0].stale and a[-1].initialised


def test_estimate_does_not_change_the_filter(cfg):
    est = _steady(cfg, np.array([0.5, 0.1, 0.0]), n=50)
    x, p = est.kf.x.copy(), est.kf.P.copy()
    e1 = est.estimate(60 * PERIOD_US)
    e2 = est.estimate(60 * PERIOD_US)
    assert np.array_equal(est.kf.x, x) and np.array_equal(est.kf.P, p)
    assert np.array_equal(e1.position_m, e2.position_m)
    yaw = 0.3
    h = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    assert e1.forward_velocity_std(yaw) == pytest.approx(math.sqrt(h @ e1.cov[3:6, 3:6] @ h))


@pytest.mark.parametrize(
    ("key", "value", "reason"),
    [
        ("model", "unscented", "constant_velocity"),
        ("accel_noise_psd", 0.0, "greater than 0"),
        ("gate_probability", 1.0, "less than 1"),
        ("max_prediction_s", -1.0, "greater than 0"),
    ],
)
def test_bad_estimator_config_names_file_and_key(tmp_path, files, key, value, reason):
    data = files.model_dump(mode="json")
    data["estimator"][key] = value
    path = tmp_path / "estimation.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError) as exc:
        load_estimation(path)
    msg = str(exc.value)
    assert "\n" not in msg and f"{path}: estimator.{key}" in msg and reason in msg
    with pytest.raises(InputError, match="not found"):
        load_estimation(tmp_path / "nope.yaml")
    with pytest.raises(InputError, match="estimator.gate_probabilty: unknown key"):
        bad = files.model_dump(mode="json")
        bad["estimator"]["gate_probabilty"] = bad["estimator"].pop("gate_probability")
        validate(bad, EstimationFile, "estimation.yaml")


# -- the project's bar -------------------------------------------------------------------------


def _walking_flight():
    """0 -> 0.5 -> 0.75 -> 1.0 m/s along x at 0.5 m/s^2, with a 3 mm/s oscillation sweeping
    2 -> 5 Hz (the legs shaking the body), sampled at the twin's 1 kHz."""
    dt = 1e-3
    segments = [(1.0, 0.0), (1.0, 0.5), (3.0, 0.0), (0.5, 0.5), (3.0, 0.0), (0.5, 0.5), (3.0, 0.0)]
    accel = np.concatenate([np.full(round(d / dt), a) for d, a in segments])
    t = np.arange(accel.size + 1) * dt
    freq_hz = 2.0 + 3.0 * t / t[-1]
    vx = np.r_[0.0, np.cumsum(accel) * dt] + 0.003 * np.sin(2 * np.pi * np.cumsum(freq_hz) * dt)
    x = np.r_[0.0, np.cumsum(0.5 * (vx[1:] + vx[:-1])) * dt]
    pos = np.stack([x, np.zeros_like(x), np.ones_like(x)], axis=1)
    return np.arange(t.size) * 1000, pos, vx


@pytest.mark.parametrize("model", ["constant_velocity", "constant_acceleration"])
def test_forward_velocity_rmse_meets_the_bar_on_a_walking_flight(files, cfg, model):
    times_us, pos, vx = _walking_flight()
    rmse = []
    for seed in range(3):
        # the default mocap model: noise, dropouts, bursts and outliers all on
        rng = np.random.default_rng(seed)
        frames = simulate(times_us, pos, np.zeros(len(times_us)), files.mocap, rng)
        queries = times_us[(times_us % 50_000 == 0) & (times_us >= 1_000_000)]  # 20 Hz policy
        estimates = estimate_series(frames, queries, cfg.model_copy(update={"model": model}))
        err = np.array([e.forward_velocity() for e in estimates]) - vx[queries // 1000]
        rmse.append(math.sqrt(np.mean(err**2)))
    assert max(rmse) <= 0.03  # the project's bar
