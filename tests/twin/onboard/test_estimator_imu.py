"""The IMU-aided estimator, the Singer model and the consistency figures: exact on exact data,
consistent (NEES inside its chi-square interval) on noisy data of its own model, foot strikes
accepted, latency compensated in velocity, every prediction past the dropout length stale."""

import math

import numpy as np
import pytest
from walking_body import walking_body

from twin.config import validate
from twin.errors import InputError
from twin.onboard.consistency import chi2_mean_interval, lag_s, nees
from twin.onboard.estimator import (
    EstimationFile,
    VelocityEstimator,
    load_estimation,
    run_series,
    transition,
)
from twin.onboard.imu import ImuBlock, ImuModel, ImuSample
from twin.onboard.mocap import MocapFrame, simulate

DT_US = 1000  # the twin's 1 kHz physics and IMU
G = 9.80665


@pytest.fixture(scope="module")
def files() -> EstimationFile:
    return load_estimation()


def _imu_cfg(files, density=None):
    # the walking body's velocity changes in its integrator's 1 ms steps (walking_body)
    imu = files.estimator.imu.model_copy(update={"motion_step_s": DT_US / 1e6})
    est = files.estimator.model_copy(update={"aiding": "imu", "imu": imu})
    if density is not None:  # the filter assumes exactly the simulated part's noise
        imu = est.imu.model_copy(
            update={
                "accel_noise_density_mps2_rthz": density,
                "vertical_noise_density_mps2_rthz": None,
            }
        )
        est = est.model_copy(update={"imu": imu})
    return est


def _jolty_flight(seconds=5.0, seed=0):
    """A body at 0.5 m/s forward with a 1.5 Hz sway and a half-sine jolt of 20 m/s^2 (20 ms)
    every 0.3 s, as foot strikes give (tests/support/walking_body.py)."""
    return walking_body(seconds, seed, strike_mps2=20.0, strike_period_s=0.3)


def _exact_imu(times, quat, f_body):
    return [ImuSample(int(times[k]), f_body[k], quat[k]) for k in range(len(times))]


def test_imu_aided_is_exact_on_exact_data_and_compensates_latency_in_velocity(files):
    times, pos, vel, yaw, quat, f = _jolty_flight()
    mocap = files.mocap.model_copy(
        update={"position_noise_std_m": 0.0, "dropout_prob": 0.0, "burst_prob": 0.0,
                "outlier_prob": 0.0, "yaw_noise_std_rad": 0.0}
    )  # fmt: skip
    frames = simulate(times, pos, yaw, mocap, np.random.default_rng(0))
    est = VelocityEstimator(_imu_cfg(files))
    queries = times[(times % 10_000 == 3000) & (times > 1_000_000)]  # between frames
    out = run_series(est, frames, queries, _exact_imu(times, quat, f))
    v = np.array([e.velocity_mps for e in out])
    # the velocity now, not one latency (10 ms) ago: jolts change it by up to 0.25 m/s in 20 ms
    err_now = np.abs(v - vel[queries // DT_US]).max()
    err_capture = np.abs(v - vel[(queries - mocap.latency_us) // DT_US]).max()
    assert err_now < 1e-3 < 0.05 < err_capture
    assert est.rejected_outliers == 0 and est.reinitialised == 0


def test_imu_aided_is_consistent_and_accepts_foot_strikes(files):
    """Noise and bias from the IMU model, the filter told the same figures: NEES of position
    and velocity inside the chi-square 95 % interval over runs, NIS too, no frame rejected."""
    cfg = _imu_cfg(files, density=files.imu.accel_noise_density_mps2_rthz)
    mocap = files.mocap.model_copy(update={"dropout_prob": 0.0, "burst_prob": 0.0,
                                           "outlier_prob": 0.0})  # fmt: skip
    values, nis, rmse = [], [], []
    rejected = frames_seen = 0
    for seed in range(12):
        times, pos, vel, yaw, quat, f = _jolty_flight(seconds=4.0, seed=seed)
        rng = np.random.default_rng(100 + seed)
        frames = simulate(times, pos, yaw, mocap, rng)
        imu_model = ImuModel(files.imu, rng)
        imu = [imu_model.read(int(times[k]), f[k], quat[k]) for k in range(len(times))]
        est = VelocityEstimator(cfg)
        queries = times[(times % 400_000 == 0) & (times >= 1_200_000)]  # 0.4 s apart
        out = run_series(est, frames, queries, imu)
        k = queries // DT_US
        err = np.hstack(
            [[e.position_m for e in out] - pos[k], [e.velocity_mps for e in out] - vel[k]]
        )
        values += list(nees(err, np.array([e.cov[:6, :6] for e in out])))
        nis += [v for t, v, ok in est.nis_log if t >= 1_000_000]
        rmse.append(math.sqrt(np.mean(err[:, 3] ** 2)))
        rejected += est.rejected_outliers
        frames_seen += est.accepted + est.rejected_outliers
    lo, hi = chi2_mean_interval(6, len(values))
    assert lo <= np.mean(values) <= hi
    lo, hi = chi2_mean_interval(3, len(nis))
    # the NIS of consecutive frames are all but independent: the interval holds as it is
    assert lo <= np.mean(nis) <= hi
    assert max(rmse) < 0.005  # m/s, against 0.25 m/s jolts
    # the 0.999 gate: about 0.1 % of good frames rejected; the jolts are measured, not outliers
    assert rejected <= 0.003 * frames_seen


def test_imu_aided_goes_stale_past_the_dropout_length_and_still_rejects_outliers(files):
    cfg = _imu_cfg(files)
    times, pos, vel, yaw, quat, f = _jolty_flight(seconds=3.0)
    imu = _exact_imu(times, quat, f)
    est = VelocityEstimator(cfg)
    frame_idx = range(0, len(times), 10)
    burst = set(range(150, 180))  # frames 150-179 lost: 0.3 s
    j = 0
    stale = []
    for i in frame_idx:
        while j <= i:
            est.add_imu(imu[j])
            j += 1
        fi = i // 10
        p = pos[i] + (np.array([0.0, 0.1, 0.0]) if fi == 220 else 0.0)  # a 10 cm marker swap
        accepted = est.update(
            MocapFrame(int(times[i]), int(times[i]), p, yaw[i], fi not in burst, False)
        )
        if fi == 220:
            assert not accepted
        e = est.estimate(int(times[i]))
        if fi in burst:
            stale.append(e.stale)
            # open loop, the IMU still carries the velocity
            assert np.abs(e.velocity_mps - vel[i]).max() < 0.01
    last_ok = 149 * 10_000
    assert stale == [
        (10_000 * fi - last_ok) / 1e6 > cfg.max_prediction_s + 1e-9 for fi in sorted(burst)
    ]
    assert est.rejected_outliers == 1 and est.dropped == 30


def test_singer_is_exact_composes_and_tends_to_its_limits():
    fa, qa = transition("singer", 0.01, 2.0, tau_s=0.5)
    fb, qb = transition("singer", 0.03, 2.0, tau_s=0.5)
    fab, qab = transition("singer", 0.04, 2.0, tau_s=0.5)
    np.testing.assert_allclose(fb @ fa, fab, rtol=1e-12)
    np.testing.assert_allclose(fb @ qa @ fb.T + qb, qab, rtol=1e-9, atol=1e-18)
    # a long time constant: the constant-acceleration model with q_j = 2 sigma^2 / tau
    tau = 1e4
    f, q = transition("singer", 0.02, 1.0, tau_s=tau)
    f_ca, q_ca = transition("constant_acceleration", 0.02, 2.0 / tau)
    np.testing.assert_allclose(f, f_ca, atol=1e-5)
    np.testing.assert_allclose(q, q_ca, rtol=1e-3, atol=1e-20)
    # the acceleration's variance tends to sigma^2 (stationary Gauss-Markov)
    _, q_long = transition("singer", 5.0, 1.5**2, tau_s=0.25)
    assert q_long[6, 6] == pytest.approx(1.5**2, rel=1e-6)


def test_singer_tracks_a_velocity_ramp_and_carries_it_to_the_present(files):
    cfg = files.estimator.model_copy(
        update={"aiding": "none", "model": "singer", "singer_tau_s": 1.0}
    )
    est = VelocityEstimator(cfg)
    a = 0.5
    for k in range(400):
        t = k * 0.01
        est.update(MocapFrame(k * 10_000, k * 10_000 + 10_000, np.array([a * t * t / 2, 0, 0]),
                              0.0, True, False))  # fmt: skip
    e = est.estimate(399 * 10_000 + 10_000)  # one latency after the last capture
    # the velocity carried by the estimated acceleration: within 2 mm/s of now's, 5 of then's
    assert abs(e.velocity_mps[0] - a * 4.0) < 2e-3
    assert abs(e.velocity_mps[0] - a * 3.99) > 3e-3


def test_log_likelihood_is_filterpys(files):
    cfg = files.estimator.model_copy(update={"aiding": "none"})
    est = VelocityEstimator(cfg)
    rng = np.random.default_rng(0)
    total = 0.0
    for k in range(50):
        z = np.array([0.3 * k * 0.01, 0.0, 1.0]) + 5e-4 * rng.standard_normal(3)
        assert est.update(MocapFrame(k * 10_000, k * 10_000, z, 0.0, True, False))
        if k:  # the first frame initialises: no innovation
            total += est.kf.log_likelihood  # filterpy's, of the update just made
    assert est.log_likelihood == pytest.approx(total, rel=1e-9)


def test_consistency_figures():
    assert chi2_mean_interval(3, 1) == pytest.approx((0.2158, 9.3484), abs=1e-3)
    lo, hi = chi2_mean_interval(1, 1000)
    assert lo < 1.0 < hi and hi - lo < 0.2
    assert all(math.isnan(v) for v in chi2_mean_interval(3, 0))
    np.testing.assert_allclose(nees(np.array([[1.0, 2.0]]), np.array([np.diag([1.0, 4.0])])), [2.0])
    t = np.arange(0, 5, 0.001)
    v = np.sin(2 * np.pi * 1.3 * t) + 0.3 * np.sin(2 * np.pi * 3.1 * t)
    t_est = t[::50]
    v_est = np.interp(t_est - 0.0234, t, v)  # 23.4 ms late
    assert lag_s(t_est, v_est, t, v) == pytest.approx(0.0234, abs=2e-4)
    assert math.isnan(lag_s(t_est, np.zeros_like(t_est), t, np.zeros_like(t)))


def test_imu_aiding_needs_its_section(files):
    data = files.model_dump(mode="json")
    data["estimator"]["aiding"] = "imu"
    data["estimator"]["imu"] = None
    with pytest.raises(InputError, match=r"estimation.yaml: estimator.*imu"):
        validate(data, EstimationFile, "estimation.yaml")
    # an estimation.yaml from before the IMU-aided filter (no imu: section) still loads
    old = files.model_dump(mode="json")
    old.pop("imu")
    old["estimator"]["aiding"] = "none"
    assert validate(old, EstimationFile, "estimation.yaml").imu is None
    old["estimator"]["aiding"] = "imu"
    with pytest.raises(InputError, match="imu: the section is needed"):
        validate(old, EstimationFile, "estimation.yaml")
    data["estimator"]["aiding"] = "gps"
    data["estimator"]["imu"] = files.estimator.imu.model_dump()
    with pytest.raises(InputError, match="estimator.aiding"):
        validate(data, EstimationFile, "estimation.yaml")


def test_the_compiled_prediction_rotates_as_the_frames_module():
    from aero.frames import quat_to_rotmat
    from twin.onboard.estimator import _imu_prediction

    rng = np.random.default_rng(7)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    f_body = rng.normal(size=3)
    f_out, u_out, q_out = np.zeros((9, 9)), np.zeros(9), np.zeros((9, 9))
    h = 0.002
    rot = quat_to_rotmat(q)
    acc = rot @ f_body + np.array([0.0, 0.0, -G])
    # a body that moves continuously (step 0), and one whose velocity changes in 1 ms steps
    for step, share in ((0.0, h * h / 2), (0.001, h * (h + 0.001) / 2)):
        _imu_prediction(np.array([0], dtype=np.int64), q[None, :], f_body[None, :],
                        np.zeros(1, dtype=np.int64), 0, 1, 0, round(h * 1e6), G, np.zeros(3),
                        0.0, 0.0, step, f_out, u_out, q_out)  # fmt: skip
        np.testing.assert_allclose(f_out[3:6, 6:9], -h * rot, atol=1e-15)
        np.testing.assert_allclose(u_out[3:6], h * acc)
        np.testing.assert_allclose(f_out[0:3, 3:6], h * np.eye(3))
        np.testing.assert_allclose(f_out[0:3, 6:9], -share * rot, atol=1e-15)
        np.testing.assert_allclose(u_out[0:3], share * acc)


def test_a_dropout_longer_than_the_imu_buffer_is_predicted_through(files):
    """1 s of frames, then 10 s without one at 1 kHz (2.5 buffers of readings): the filter
    predicts through the readings as they come (exact: nothing is lost) and the velocity stays
    with the truth, open loop on an exact accelerometer."""
    cfg = _imu_cfg(files)
    times, pos, vel, yaw, quat, f = _jolty_flight(seconds=11.0)
    imu = _exact_imu(times, quat, f)
    est = VelocityEstimator(cfg)
    for k in range(len(times)):
        est.add_imu(imu[k])
        if k % 10 == 0:
            seen = k < 1000
            est.update(MocapFrame(int(times[k]), int(times[k]), pos[k], yaw[k], seen, False))
    e = est.estimate(int(times[-1]))
    assert est._imu_n < 4096  # folded into the filter, not overflowed
    assert np.abs(e.velocity_mps - vel[-1]).max() < 0.02
    assert e.stale and est.dropped == 1000


def test_the_imu_model_adds_its_noise_and_a_walking_bias(files):
    """Reading by reading: white noise of std density * sqrt(rate), a bias drawn once and
    walking by walk * sqrt(dt) a reading, in that order of draws from the seed (the block
    draws and the change of interval included)."""
    cfg = files.imu
    model = ImuModel(cfg, np.random.default_rng(3))
    rng = np.random.default_rng(3)
    bias = cfg.accel_bias_std_mps2 * rng.standard_normal(3)
    f = np.array([0.1, 0.2, G])
    times = list(range(0, 3_000_000, 1000)) + list(range(3_000_000, 3_200_000, 2000))
    last, got, want = None, [], []
    for t in times:
        got.append(model.read(t, f, (1.0, 0.0, 0.0, 0.0)).specific_force_flu_mps2)
        d = rng.standard_normal(6)
        dt = (t - last) / 1e6 if last is not None else 0.0
        last = t
        std = 0.0
        if dt > 0:
            bias = bias + cfg.accel_bias_walk_mps2_rts * math.sqrt(dt) * d[3:]
            std = cfg.accel_noise_density_mps2_rthz / math.sqrt(dt)
        want.append(f + bias + std * d[:3])
    np.testing.assert_allclose(got, want, atol=1e-12)
    noise = np.diff(np.array(got)[1:3000], axis=0)  # the bias's step is 60x smaller
    expected = cfg.accel_noise_density_mps2_rthz * math.sqrt(1000.0) * math.sqrt(2.0)
    assert noise.std() == pytest.approx(expected, rel=0.05)


def test_blocks_of_readings_are_the_same_stream_as_one_reading_at_a_time(files):
    """The twin collects the accelerometer a physics step at a time and gives it to the
    estimator in blocks (at a frame or a policy step): the noise, the bias walk and the filter
    come out as reading by reading, across the model's blocks of draws (1024), a gap in the
    readings (a new interval) and an estimator buffer that folds (4096 readings)."""
    cfg = _imu_cfg(files)
    times, pos, vel, yaw, quat, f = _jolty_flight(seconds=6.0)
    keep = np.ones(len(times), bool)
    keep[2500:2503] = False  # a gap: the interval after it is 4 ms, then 1 ms again
    one, blocks = (
        ImuModel(files.imu, np.random.default_rng(5)),
        ImuModel(files.imu, np.random.default_rng(5)),
    )
    est_one, est_blocks = VelocityEstimator(cfg), VelocityEstimator(cfg)
    rows = np.concatenate([quat, np.zeros((len(times), 2)), f], axis=1)  # force at column 6
    block = ImuBlock(7, rows.shape[1], 6, DT_US)
    frames_at = set(range(0, 1500, 10)) | set(range(5000, len(times), 10))  # a long dropout

    def flush():
        blocks.read_block(block)
        est_blocks.add_imu_block(block)
        block.clear()

    got, want = [], []
    for k in np.flatnonzero(keep):
        est_one.add_imu(one.read(int(times[k]), f[k], quat[k]))
        if len(block) and int(times[k]) != block.time0_us + len(block) * DT_US:
            flush()  # off the block's grid: the gap
        block.add(int(times[k]), rows[k])
        if block.full or k in frames_at:
            flush()
        if k in frames_at:
            frame = MocapFrame(int(times[k]), int(times[k]), pos[k], yaw[k], True, False)
            est_one.update(frame)
            est_blocks.update(frame)
            got.append(est_blocks.estimate(int(times[k])).velocity_mps.copy())
            want.append(est_one.estimate(int(times[k])).velocity_mps.copy())
    assert len(got) > 200
    np.testing.assert_array_equal(got, want)
    flush()
    assert blocks.bias_mps2.tolist() == one.bias_mps2.tolist()
    with pytest.raises(ValueError, match="grid"):
        block.add(0, rows[0])
        block.add(5 * DT_US, rows[0])


def test_the_vertical_noise_density_is_the_world_z_axis():
    from twin.onboard.estimator import _imu_prediction

    f_out, u_out, q_out = np.zeros((9, 9)), np.zeros(9), np.zeros((9, 9))
    h = 0.01
    tilted = np.array([math.cos(0.2), math.sin(0.2), 0.0, 0.0])  # rolled: the body z is not up
    q_acc = np.array([1.0, 1.0, 4.0])
    _imu_prediction(np.array([0], dtype=np.int64), tilted[None, :], np.zeros((1, 3)),
                    np.zeros(1, dtype=np.int64), 0, 1, 0,
                    round(h * 1e6), G, q_acc, 0.0, 0.0, 0.0, f_out, u_out, q_out)  # fmt: skip
    np.testing.assert_allclose(np.diag(q_out)[3:6], [h, h, 4.0 * h], rtol=1e-12)


def test_the_forward_nees_at_the_policy_rate_is_consistent_within_its_interval(files):
    """The check's figure (``twin legs check``: the mean NEES of the forward velocity read at
    the policy's 20 Hz, 600 estimates) on the filter's own model, the part's noise and bias,
    the filter told the same: consistent by construction.  Its flights' means scatter by more
    than 600 independent samples' would (the estimates 50 ms apart are correlated), and the
    interval for the samples they are worth leaves out about one flight in twenty."""
    from twin.onboard.consistency import effective_samples, inside

    cfg = _imu_cfg(files, density=files.imu.accel_noise_density_mps2_rthz)
    mocap = files.mocap.model_copy(update={"dropout_prob": 0.0, "burst_prob": 0.0,
                                           "outlier_prob": 0.0})  # fmt: skip
    means, out_iid, out_eff = [], 0, 0
    flights = 24
    for seed in range(flights):
        times, pos, vel, yaw, quat, f = walking_body(32.0, seed, strike_mps2=10.0,
                                                     strike_period_s=0.3)  # fmt: skip
        rng = np.random.default_rng(1000 + seed)
        frames = simulate(times, pos, yaw, mocap, rng)
        part = ImuModel(files.imu, rng)
        readings = [part.read(int(times[k]), f[k], quat[k]) for k in range(len(times))]
        q = times[(times % 50_000 == 0) & (times >= 2_000_000)]  # the policy's ticks
        out = run_series(VelocityEstimator(cfg), frames, q, readings)
        z = np.array([o.velocity_mps[0] for o in out]) - vel[q // DT_US, 0]
        z /= np.sqrt([o.cov[3, 3] for o in out])
        means.append(float(np.mean(z**2)))
        out_iid += not inside(means[-1], chi2_mean_interval(1, len(z)))
        out_eff += not inside(means[-1], chi2_mean_interval(1, effective_samples(z)))
    assert np.mean(means) == pytest.approx(1.0, abs=0.06)
    assert np.std(means) > 1.4 * math.sqrt(2 / 600)
    assert out_eff <= 3 < out_iid
