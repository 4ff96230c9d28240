"""``twin estimator tune``: the sources it reads (Motive CSV, plain CSV, tlog, twin runs), the
figures and baselines it reports, the search (seeded, resumable storage), the files it writes,
and ``twin fly``'s estimator figures per segment; on short fixtures (no long search here)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from flights import fly_short, run_twin

from aero.frames import euler_to_quat
from twin.errors import InputError
from twin.estimation import sources, tuning
from twin.motive import write_motive_csv
from twin.onboard.estimator import (
    EstimatorConfig,
    estimate_series,
    load_estimation,
    transition,
)
from twin.onboard.mocap import MocapFrame, simulate

REPO = Path(__file__).resolve().parents[3]
SAMPLE = REPO / "tests" / "data" / "motive_sample_take.csv"


@pytest.fixture(scope="module")
def files():
    return load_estimation()


def _cv_recording(files, seconds=20.0, q=0.05, seed=0, latency_us=10_000):
    """A body whose acceleration is white noise of PSD ``q`` (the CV model's own), at 1 kHz,
    through the default mocap model's noise (no faults), with the truth."""
    rng = np.random.default_rng(seed)
    n = round(seconds * 1000)
    h = 1e-3
    acc = rng.standard_normal((n, 3)) * math.sqrt(q / h)
    vel = np.cumsum(acc, axis=0) * h
    pos = np.cumsum(vel, axis=0) * h
    times = np.arange(n, dtype=np.int64) * 1000
    mocap = files.mocap.model_copy(
        update={"dropout_prob": 0.0, "burst_prob": 0.0, "outlier_prob": 0.0,
                "latency_s": latency_us / 1e6}
    )  # fmt: skip
    frames = simulate(times, pos, np.zeros(n), mocap, rng)
    return sources.Recording("test", Path("x"), frames, times, pos, vel, mocap=mocap)


# -- sources ---------------------------------------------------------------------------------


def test_the_sample_motive_take_parses(files):
    rec = sources.load(SAMPLE)
    assert rec.kind == "Motive CSV" and not rec.has_truth and not rec.imu
    assert len(rec.frames) == 1200 and sum(not f.valid for f in rec.frames) == 35
    t = np.array([f.capture_time_us for f in rec.frames])
    assert np.all(np.diff(t) == 10_000)  # 100 Hz, in the master clock's microseconds
    p = np.array([f.position_m for f in rec.frames if f.valid])
    # 12 s of the default flight from 7 s: forward (+x) at 0.5-1.0 m/s, at the CG's height
    assert 6.0 < p[-1, 0] - p[0, 0] < 12.0 and np.all((p[:, 2] > 0.4) & (p[:, 2] < 0.8))


def test_motive_round_trip_units_and_errors(tmp_path):
    rng = np.random.default_rng(0)
    n = 50
    t = np.arange(n) * 0.01
    pos = rng.normal(size=(n, 3))
    yaw = rng.uniform(-3, 3, n)
    quat = [euler_to_quat(0.0, 0.0, y) for y in yaw]
    valid = rng.random(n) > 0.2
    path = tmp_path / "take.csv"
    write_motive_csv(path, t, pos, quat, valid)
    rec = sources.load(path)
    got = np.array([f.position_m for f in rec.frames])
    np.testing.assert_allclose(got[valid], pos[valid], atol=1e-6)
    np.testing.assert_allclose([f.yaw_rad for f in rec.frames if f.valid], yaw[valid], atol=1e-5)
    assert [f.valid for f in rec.frames] == valid.tolist()
    # millimetres scale to metres
    text = path.read_text().replace("Length Units,Meters", "Length Units,Millimeters")
    (tmp_path / "mm.csv").write_text(text)
    mm = sources.load(tmp_path / "mm.csv")
    np.testing.assert_allclose(mm.frames[0].position_m, rec.frames[0].position_m / 1000)
    for old, new, msg in [
        ("Rotation Type,Quaternion", "Rotation Type,XYZ", "Rotation Type: XYZ"),
        ("Coordinate Space,Global", "Coordinate Space,Local", "Coordinate Space: Local"),
        ("Length Units,Meters", "Length Units,Furlongs", "Length Units"),
    ]:
        (tmp_path / "bad.csv").write_text(path.read_text().replace(old, new))
        with pytest.raises(InputError, match=msg) as exc:
            sources.load(tmp_path / "bad.csv")
        assert str(tmp_path / "bad.csv") in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(InputError, match="rigid body 'nobody' not found"):
        sources.load_motive_csv(path, body="nobody")


def test_plain_csv(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("time,x,y,z\n0,0,0,1\n0.01,0.005,0,1\n0.02,,,\n0.03,0.015,0,1\n")
    rec = sources.load(path)
    assert [f.valid for f in rec.frames] == [True, True, False, True]
    assert rec.frames[3].capture_time_us == 30_000
    path.write_text("0,0,0,1\n0.01,0.005,0,1\n0.01,0.01,0,1\n")
    with pytest.raises(InputError, match=r"p.csv: line 3: time does not increase"):
        sources.load(path)
    path.write_text("0,0,0\n")
    with pytest.raises(InputError, match="need time,x,y,z"):
        sources.load(path)


def test_tlog_round_trip(tmp_path, files):
    rec = _cv_recording(files, seconds=1.0)
    frames = [MocapFrame(f.capture_time_us, f.arrival_time_us, f.position_m, 0.3, True, False)
              for f in rec.frames]  # fmt: skip
    path = tmp_path / "flight.tlog"
    sources.write_tlog(path, frames)
    got = sources.load(path)
    assert got.kind == "MAVLink tlog" and len(got.frames) == len(frames)
    np.testing.assert_allclose([f.position_m for f in got.frames],
                               [f.position_m for f in frames], atol=1e-6)  # fmt: skip
    assert [f.capture_time_us for f in got.frames] == [f.capture_time_us for f in frames]
    assert [f.arrival_time_us for f in got.frames] == [f.arrival_time_us for f in frames]
    np.testing.assert_allclose([f.yaw_rad for f in got.frames], 0.3, atol=1e-6)


def test_tlog_accelerometer_and_attitude(tmp_path):
    from twin.onboard.imu import ImuSample

    rng = np.random.default_rng(2)
    imu = []
    for k in range(20):
        q = rng.normal(size=4)
        imu.append(ImuSample(k * 1000, rng.normal(size=3) + [0, 0, 9.8], q / np.linalg.norm(q)))
    frames = [MocapFrame(k * 10_000, k * 10_000 + 5000, np.array([k * 0.01, 0.0, 1.0]), 0.0,
                         True, False) for k in range(3)]  # fmt: skip
    path = tmp_path / "imu.tlog"
    sources.write_tlog(path, frames, imu)
    got = sources.load(path).imu
    assert [s.time_us for s in got] == [s.time_us for s in imu]
    np.testing.assert_allclose([s.specific_force_flu_mps2 for s in got],
                               [s.specific_force_flu_mps2 for s in imu], atol=1e-5)  # fmt: skip
    # the same rotation (a quaternion and its negative are one attitude)
    for a, b in zip(got, imu, strict=True):
        assert abs(abs(np.dot(a.quat, b.quat)) - 1.0) < 1e-6


def test_unknown_sources_are_bad_input(tmp_path):
    with pytest.raises(InputError, match="not found"):
        sources.load(tmp_path / "nope.csv")
    (tmp_path / "x.bag").write_text("")
    with pytest.raises(InputError, match="not a source I know"):
        sources.load(tmp_path / "x.bag")
    (tmp_path / "run").mkdir()
    with pytest.raises(InputError, match="not a twin run folder"):
        sources.load(tmp_path / "run")


# -- figures, baselines, the search -----------------------------------------------------------


def test_kalata_gains_and_the_bound_on_a_flight_of_the_filters_own_model(files):
    assert tuning.kalata_gains(1.0) == pytest.approx((0.75, 0.5))
    # mocap only, R at the true noise, motion of the model's q: RMSE of the estimate the policy
    # reads now (latency compensated) within 1.1x the Kalata bound (issue 11's bar)
    q = 0.05
    cfg = files.estimator.model_copy(update={"aiding": "none", "accel_noise_psd": q,
                                             "model": "constant_velocity"})  # fmt: skip
    rec = _cv_recording(files, seconds=60.0, q=q)
    s = tuning.run_kalman(rec, cfg)
    v_true = np.stack([np.interp(s.t_s, rec.truth_times_us / 1e6, rec.truth_velocity_mps[:, i])
                       for i in range(3)], 1)  # fmt: skip
    rmse = math.sqrt(np.mean((s.velocity_mps - v_true)[:, 0] ** 2))
    bound = tuning.kalata_bound_mps(cfg, 0.01, 0.01)
    assert rmse <= 1.1 * bound
    assert rmse >= 0.9 * bound  # and the bound is a bound: no better than optimal


def test_figures_and_baselines_on_a_known_flight(files):
    cfg = files.estimator.model_copy(update={"aiding": "none", "accel_noise_psd": 0.05})
    rec = _cv_recording(files, seconds=10.0)
    rows, series, ref = tuning.compare(rec, cfg, None)
    assert ref.kind == "truth"
    names = [r["estimator"] for r in rows]
    assert names[0] == "Kalman (given config)" and names[1] == "central difference"
    kal, cd, fcd, ab = rows
    # the consistent filter: NEES and NIS inside their intervals, white innovations
    assert kal["nees_interval_95"][0] <= kal["nees_mean"] <= kal["nees_interval_95"][1]
    assert kal["nis_interval_95"][0] <= kal["nis_mean"] <= kal["nis_interval_95"][1]
    assert abs(kal["innovation_autocorr_lag1"]) < 0.1 and kal["innovation_white_frac"] >= 0.8
    # the Kalman filter beats the differences; Kalata's alpha-beta is its steady state on this
    # model (no faults here), so it ties; the central difference is late by the latency and
    # half of its two-frame span
    assert kal["rmse_mps"] < 0.85 * min(cd["rmse_mps"], fcd["rmse_mps"])
    assert ab["rmse_mps"] == pytest.approx(kal["rmse_mps"], rel=0.05)
    assert cd["lag_ms"] == pytest.approx(20.0, abs=4.0)


def test_objectives_are_least_near_the_true_noise(files):
    base = files.estimator.model_copy(update={"aiding": "none", "model": "constant_velocity"})
    truth = _cv_recording(files, seconds=10.0, q=0.05, seed=1)
    blind = sources.Recording("blind", Path("x"), truth.frames)  # the same frames, no truth
    for rec in (truth, blind):
        at = {q: tuning.objective(rec, base.model_copy(update={"accel_noise_psd": q}))
              for q in (0.05 / 30, 0.05, 0.05 * 30)}  # fmt: skip
        assert at[0.05] < at[0.05 / 30] and at[0.05] < at[0.05 * 30]


def test_the_search_is_seeded_and_its_storage_resumes(tmp_path, files):
    import optuna

    rec = _cv_recording(files, seconds=4.0)
    base = files.estimator.model_copy(update={"aiding": "none"})
    url_a, url_b = f"sqlite:///{tmp_path / 'a.db'}", f"sqlite:///{tmp_path / 'b.db'}"
    best_a, _ = tuning.tune(rec, base, trials=4, seed=3, storage=url_a)
    best_b, _ = tuning.tune(rec, base, trials=4, seed=3, storage=url_b)
    assert best_a == best_b and isinstance(best_a, EstimatorConfig)
    _, study = tuning.tune(rec, base, trials=2, seed=3, storage=url_a)
    assert len(study.trials) == 6  # continued, as workers sharing one storage would
    assert len(optuna.load_study(study_name="twin-estimator-tune", storage=url_a).trials) == 6
    # R stays at the run's true mocap noise where the truth is known
    assert best_a.measurement_noise_std_m == rec.mocap.position_noise_std_m


# -- the command line, on a short twin flight ---------------------------------------------------


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tune")
    out = tmp / "fly"
    res = fly_short(tmp, out)
    assert res.returncode == 0, res.stderr
    return tmp, out, json.loads(res.stdout)


def test_fly_reports_lag_nees_nis_per_segment(short_run):
    _, _, summary = short_run
    for seg in summary["segments"] + [summary["flight"]]:
        for key in ("velocity_lag_ms", "nees_mean", "nis_mean", "nees_interval_95",
                    "nis_interval_95"):  # fmt: skip
            assert key in seg
    walk = summary["segments"][1]
    lo, hi = walk["nis_interval_95"]
    assert 0 < lo < 3 < hi and walk["nis_mean"] > 0 and walk["nees_mean"] > 0
    assert abs(walk["velocity_lag_ms"]) <= 10.0  # IMU-aided: within one mocap frame


def test_twin_run_source_is_the_stream_the_flight_saw(short_run, files):
    _, out, _ = short_run
    rec = sources.load(out)
    assert rec.kind == "twin run" and rec.has_truth and rec.imu
    s = tuning.run_kalman(rec, files.estimator)
    # the same frames as flew: the same counts as the flight's estimator
    summary = json.loads((out / "summary.json").read_text())
    assert s.est.dropped == summary["estimator"]["frames_dropped"]
    assert s.est.rejected_outliers == summary["estimator"]["outliers_rejected"]


def test_tune_cli_writes_a_usable_config(short_run):
    tmp, run, _ = short_run
    out = tmp / "tuned"
    res = run_twin("estimator", "tune", str(run), "--trials", "3", "--json", "--out", str(out),
                cwd=tmp)  # fmt: skip
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["reference"] == "truth" and summary["aiding"] == "imu"
    assert summary["trials"] == 3 and summary["storage"].startswith("sqlite:///")
    names = [r["estimator"] for r in summary["table"]]
    assert names[:2] == ["Kalman (given config)", "Kalman (tuned)"] and len(names) == 5
    for p in summary["plots"]:
        assert Path(p).is_file()
    tuned = load_estimation(out / "estimation.yaml")
    assert tuned.estimator.aiding == "imu"
    from twin.settings import load_setup

    setup = load_setup(out / "twin.yaml")
    assert setup.estimation == tuned


def test_tune_cli_bad_input_is_one_line_and_exit_2(tmp_path):
    res = run_twin("estimator", "tune", str(tmp_path / "nope.csv"), cwd=tmp_path)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "not found" in res.stderr
    res = run_twin("estimator", "tune", str(SAMPLE), "--trials", "1", "--storage", "nosuch://x",
                "--out", str(tmp_path / "o"), cwd=tmp_path)  # fmt: skip
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "--storage" in res.stderr
    for args, msg in [
        (["--objective", "mae"], "--objective: 'mae'"),
        (["--objective", "rmse"], "--objective rmse: the data has no truth"),
        (["--imu"], "--imu: the data has no accelerometer"),
    ]:
        res = run_twin("estimator", "tune", str(SAMPLE), *args, cwd=tmp_path)
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and msg in res.stderr


def test_estimate_series_feeds_imu_before_frames(files):
    # a frame and a reading at the same instant: the reading (taken before) goes in first
    cfg = files.estimator
    f, q = transition("constant_velocity", 0.01, 1.0)
    assert f.shape == (6, 6) and q.shape == (6, 6)
    frames = [MocapFrame(k * 10_000, k * 10_000, np.array([0.0, 0.0, 1.0]), 0.0, True, False)
              for k in range(20)]  # fmt: skip
    out = estimate_series(frames, [190_000], cfg)
    assert out[0].initialised and np.allclose(out[0].velocity_mps, 0.0, atol=1e-9)
