"""The IMU-aided estimator on an autopilot's accelerometer stream over a real link: readings
integrated over their own intervals and stamped on the autopilot's clock (HIGHRES_IMU), that
arrive up to 2 ms late and out of order, or come at 200-250 Hz instead of 1 kHz.  Walking with
10 m/s^2 foot strikes at the gait's cadence; the part's noise; the filter told the same."""

from __future__ import annotations

import math

import numpy as np
import pytest
from walking_body import DT_US, G, walking_body

from twin.onboard.consistency import chi2_mean_interval, nees
from twin.onboard.estimator import VelocityEstimator, load_estimation, run_series
from twin.onboard.imu import ImuModel, ImuSample
from twin.onboard.mocap import simulate

CADENCE_HZ = 11.4  # a foot strike every half gait period (legs.yaml gait_clock 5.7 Hz)
SEEDS = range(8)


@pytest.fixture(scope="module")
def files():
    return load_estimation()


def _walk(seconds: float, seed: int):
    """Walking with a 10 m/s^2 foot strike at every step (tests/support/walking_body.py)."""
    return walking_body(seconds, seed, strike_mps2=10.0, strike_period_s=1.0 / CADENCE_HZ)


def _stream(files, times, quat, f, rate_hz, rng, *, late_us=0, swap=0.0):
    """The autopilot's integrated readings at ``rate_hz``: the mean specific force over each
    interval, stamped at its end, with the part's noise; each arrives up to ``late_us`` after
    its stamp, and a ``swap`` fraction of neighbours arrive the other way round."""
    m = round(1e6 / rate_hz / DT_US)
    part = ImuModel(files.imu, rng)
    out = []
    for k0 in range(0, len(times) - m + 1, m):
        end = int(times[k0] + m * DT_US)
        r = part.read(end, f[k0 : k0 + m].mean(axis=0), quat[k0 + m - 1])
        arrival = end + (int(rng.uniform(0, late_us)) if late_us else 0)
        out.append(ImuSample(end, r.specific_force_flu_mps2, r.quat, m * DT_US, arrival))
    for i in range(len(out) - 1):
        if rng.random() < swap:
            out[i].arrival_us, out[i + 1].arrival_us = out[i + 1].arrival_us, out[i].arrival_us
    return out


def _fly(files, rate_hz, **kw):
    """Seeds 0-7: the forward velocity's RMSE, the NEES of position and velocity, its 95 %
    interval, and the readings put in their place / dropped."""
    # the walking body's velocity changes in its integrator's 1 ms steps (walking_body)
    imu = files.estimator.imu.model_copy(update={"motion_step_s": DT_US / 1e6})
    cfg = files.estimator.model_copy(update={"imu": imu})
    mocap = files.mocap.model_copy(update={"dropout_prob": 0.0, "burst_prob": 0.0,
                                           "outlier_prob": 0.0})  # fmt: skip
    values, errs, reordered, late = [], [], 0, 0
    for seed in SEEDS:
        times, pos, vel, yaw, quat, f = _walk(4.0, seed)
        frames = simulate(times, pos, yaw, mocap, np.random.default_rng(100 + seed))
        imu = _stream(files, times, quat, f, rate_hz, np.random.default_rng(200 + seed), **kw)
        est = VelocityEstimator(cfg)
        q = times[(times % 7_000 == 0) & (times >= 1_000_000)]  # every phase of the readings
        out = run_series(est, frames, q, imu)
        k = q // DT_US
        e = np.hstack(
            [[o.position_m for o in out] - pos[k], [o.velocity_mps for o in out] - vel[k]]
        )
        values += list(nees(e, np.array([o.cov[:6, :6] for o in out])))
        errs.append(e[:, 3])
        reordered += est.imu_reordered
        late += est.imu_late
    rmse = math.sqrt(np.mean(np.concatenate(errs) ** 2))
    return rmse, float(np.mean(values)), chi2_mean_interval(6, len(values)), reordered, late


@pytest.fixture(scope="module")
def clean(files):
    return _fly(files, 1000)


def test_late_and_reordered_readings_are_put_in_their_place(files, clean):
    rmse, nees_mean, (lo, hi), reordered, late = _fly(files, 1000, late_us=2000, swap=0.1)
    assert reordered > 1000 and late == 0  # all came before the filter passed them
    assert rmse <= 2.0 * clean[0]
    # not overconfident: the readings still on their way are the held acceleration's
    assert nees_mean <= hi


@pytest.mark.parametrize("rate_hz", [200, 250])
def test_a_slower_stream_of_integrated_readings(files, clean, rate_hz):
    rmse, nees_mean, (lo, hi), _, _ = _fly(files, rate_hz)
    assert rmse <= 2.0 * clean[0]
    assert nees_mean <= hi
    if rate_hz == 200:  # the rate the bridge asks for (configs/hardware.yaml)
        assert lo <= nees_mean <= hi


def test_the_live_filter_and_its_replay_agree_on_a_reordered_stream(files):
    """add_imu and update as the readings and frames arrive, against run_series on the same
    log: the same estimates, to the bit; and the reordered stream's final state is the in-order
    stream's (every late reading came before the filter passed it)."""
    cfg = files.estimator
    times, pos, vel, yaw, quat, f = _walk(2.0, 0)
    frames = simulate(times, pos, yaw, files.mocap, np.random.default_rng(1))
    imu = _stream(files, times, quat, f, 1000, np.random.default_rng(2), late_us=2000, swap=0.2)
    queries = times[(times % 50_000 == 0) & (times > 0)]
    replay = run_series(VelocityEstimator(cfg), frames, queries, imu)
    live = VelocityEstimator(cfg)
    events = sorted(
        [(s.arrival_us, 0, s) for s in imu] + [(fr.arrival_time_us, 1, fr) for fr in frames],
        key=lambda e: (e[0], e[1]),
    )
    got, i = [], 0
    for t in queries:
        while i < len(events) and (events[i][0] < t or (events[i][1] == 1 and events[i][0] == t)):
            _, kind, item = events[i]
            live.add_imu(item) if kind == 0 else live.update(item)
            i += 1
        got.append(live.estimate(int(t)))
    for a, b in zip(got, replay, strict=True):
        np.testing.assert_array_equal(a.velocity_mps, b.velocity_mps)
    assert live.imu_reordered > 0
    in_order = VelocityEstimator(cfg)
    ordered = [ImuSample(s.time_us, s.specific_force_flu_mps2, s.quat, s.interval_us) for s in imu]
    end = int(times[-1]) + 5_000  # every late reading has come
    a = run_series(in_order, frames, [end], sorted(ordered, key=lambda s: s.time_us))[-1]
    b = run_series(VelocityEstimator(cfg), frames, [end], imu)[-1]
    np.testing.assert_allclose(a.velocity_mps, b.velocity_mps, rtol=0, atol=1e-12)


def test_a_reading_older_than_the_filter_is_dropped_and_counted(files):
    cfg = files.estimator
    est = VelocityEstimator(cfg)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    g = np.array([0.0, 0.0, G])
    from twin.onboard.mocap import MocapFrame

    for k in range(1, 30):
        est.add_imu(ImuSample(k * 5000, g, q, 5000))
        if k % 2 == 0:
            est.update(MocapFrame(k * 5000, k * 5000, np.zeros(3), 0.0, True, False))
    est.add_imu(ImuSample(20_000, g, q, 5000))  # long past: the filter is at 140 ms
    est.add_imu(ImuSample(145_000, g, q, 5000))  # a repeat of the newest
    assert est.imu_late == 2 and est.imu_reordered == 0
