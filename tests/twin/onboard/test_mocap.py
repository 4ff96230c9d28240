"""The mocap model: exact rate and latency, configured noise and fault rates, determinism."""

import numpy as np
import pytest

from twin.config import validate
from twin.errors import InputError
from twin.onboard.estimator import EstimationFile, load_estimation
from twin.onboard.mocap import MocapConfig, MocapModel, simulate

PHYSICS_DT_US = 1000  # DESIGN.md, Time: physics 1 kHz


@pytest.fixture(scope="module")
def cfg() -> MocapConfig:
    return load_estimation().mocap


def _clean(cfg: MocapConfig, **update) -> MocapConfig:
    faults = {"dropout_prob": 0.0, "burst_prob": 0.0, "outlier_prob": 0.0}
    return cfg.model_copy(update={**faults, **update})


def _still_frames(cfg: MocapConfig, n: int, seed: int = 0):
    """n frames of a body at rest at (1, 2, 3), yaw 0.5."""
    model = MocapModel(cfg, np.random.default_rng(seed))
    return [model.capture(k * cfg.period_us, np.array([1.0, 2.0, 3.0]), 0.5) for k in range(n)]


def test_rate_and_latency_are_exact_on_the_1khz_clock(cfg):
    model = MocapModel(cfg, np.random.default_rng(0))
    captured, arrived = [], []
    for t in range(0, 1_000_000, PHYSICS_DT_US):  # 1 s of physics ticks
        if model.due(t):
            captured.append(model.capture(t, np.zeros(3), 0.0))
        arrived += [(t, f) for f in model.poll(t)]
    assert len(captured) == 100
    assert [f.capture_time_us for f in captured] == list(range(0, 1_000_000, 10_000))
    # a frame arrives at the first tick at or after capture + latency, which is exactly it
    assert all(t == f.arrival_time_us == f.capture_time_us + 10_000 for t, f in arrived)
    assert [f for _, f in arrived] == captured[:-1]  # the last one is still in flight at 0.99 s
    assert model.poll(990_000) == []
    assert model.poll(1_000_000) == [captured[-1]]


def test_position_and_yaw_noise_match_the_config(cfg):
    frames = _still_frames(_clean(cfg), 5000)
    pos = np.array([f.position_m for f in frames])
    std = (pos - [1.0, 2.0, 3.0]).std(axis=0)
    # 5000 samples: the sample std is within ~1 % (1/sqrt(2n)); 5 % leaves room
    np.testing.assert_allclose(std, cfg.position_noise_std_m, rtol=0.05)
    np.testing.assert_allclose(pos.mean(axis=0), [1.0, 2.0, 3.0], atol=5 * 0.0005 / np.sqrt(5000))
    yaw = np.array([f.yaw_rad for f in frames])
    assert yaw.std() == pytest.approx(cfg.yaw_noise_std_rad, rel=0.05)
    assert all(f.valid and not f.outlier for f in frames)


def test_single_frame_dropouts_at_the_configured_rate(cfg):
    frames = _still_frames(_clean(cfg, dropout_prob=0.05), 20000)
    valid = np.array([f.valid for f in frames])
    # binomial: std of the fraction is sqrt(p(1-p)/n) = 0.0015
    assert (~valid).mean() == pytest.approx(0.05, abs=0.006)
    # a dropped frame holds the last valid pose, so logs stay finite
    i = int(np.flatnonzero(~valid)[0])
    assert i > 0 and np.array_equal(frames[i].position_m, frames[i - 1].position_m)


def test_bursts_start_at_the_configured_rate_with_lengths_in_range(cfg):
    burst_cfg = _clean(cfg, burst_prob=0.01, burst_frames=(5, 30))
    frames = _still_frames(burst_cfg, 50000)
    valid = np.array([f.valid for f in frames], dtype=int)
    starts = np.flatnonzero(np.diff(np.r_[1, valid]) == -1)
    ends = np.flatnonzero(np.diff(np.r_[valid, 1]) == 1)
    lengths = ends - starts + 1
    # back-to-back bursts merge into one run, so allow lengths up to twice the maximum
    assert lengths.min() >= 5 and np.mean(lengths <= 30) > 0.95
    mean_len = 17.5  # uniform over 5..30
    # a burst can start only on a frame that is not already in one
    expected_starts = 50000 * 0.01 / (1 + 0.01 * (mean_len - 1))
    assert len(starts) == pytest.approx(expected_starts, rel=0.12)
    assert (1 - valid).mean() == pytest.approx(expected_starts * mean_len / 50000, rel=0.12)


def test_outliers_jump_by_the_configured_magnitude(cfg):
    out_cfg = _clean(cfg, outlier_prob=0.02, position_noise_std_m=0.0)
    frames = _still_frames(out_cfg, 10000)
    flagged = [f for f in frames if f.outlier]
    assert len(flagged) / len(frames) == pytest.approx(0.02, abs=0.005)
    jumps = np.array([np.linalg.norm(f.position_m - [1.0, 2.0, 3.0]) for f in flagged])
    np.testing.assert_allclose(jumps, cfg.outlier_magnitude_m, rtol=1e-12)
    clean = [f for f in frames if not f.outlier]
    assert all(np.array_equal(f.position_m, [1.0, 2.0, 3.0]) for f in clean)
    # the directions are spread over the sphere, not along one axis
    dirs = np.array([f.position_m - [1.0, 2.0, 3.0] for f in flagged]) / cfg.outlier_magnitude_m
    assert np.all(np.abs(dirs.mean(axis=0)) < 0.15)


def test_same_seed_same_stream_and_simulate_matches_the_live_model(cfg):
    t = np.arange(0, 2_000_000, PHYSICS_DT_US)
    pos = np.stack([0.7 * t / 1e6, 0.2 * t / 1e6, np.ones_like(t, dtype=float)], axis=1)
    yaw = np.zeros(len(t))
    a = simulate(t, pos, yaw, cfg, np.random.default_rng(7))
    b = simulate(t, pos, yaw, cfg, np.random.default_rng(7))
    c = simulate(t, pos, yaw, cfg, np.random.default_rng(8))
    key = [(f.capture_time_us, f.valid, f.outlier, *f.position_m, f.yaw_rad) for f in a]
    assert key == [(f.capture_time_us, f.valid, f.outlier, *f.position_m, f.yaw_rad) for f in b]
    assert key != [(f.capture_time_us, f.valid, f.outlier, *f.position_m, f.yaw_rad) for f in c]
    live = MocapModel(cfg, np.random.default_rng(7))
    live_frames = [live.capture(int(ti), pos[i], 0.0) for i, ti in enumerate(t) if live.due(ti)]
    assert [f.position_m.tolist() for f in live_frames] == [f.position_m.tolist() for f in a]


def _raw():
    return load_estimation().model_dump(mode="json")


@pytest.mark.parametrize(
    ("key", "value", "reason"),
    [
        ("rate_hz", 0, "greater than 0"),
        ("rate_hz", 300, "whole number of microseconds"),
        ("latency_s", 0.0100005, "whole number of microseconds"),
        ("position_noise_std_m", -0.001, "greater than or equal"),
        ("dropout_prob", 1.5, "less than 1"),
        ("burst_frames", [30, 5], "min <= max"),
        ("outlier_magnitude_m", "big", "number"),
    ],
)
def test_bad_mocap_config_names_the_key(key, value, reason):
    data = _raw()
    data["mocap"][key] = value
    with pytest.raises(InputError) as exc:
        validate(data, EstimationFile, "estimation.yaml")
    msg = str(exc.value)
    assert "\n" not in msg
    assert f"estimation.yaml: mocap.{key}" in msg and reason in msg


def test_unknown_mocap_key_suggests_the_right_one():
    data = _raw()
    data["mocap"]["rate_hertz"] = data["mocap"].pop("rate_hz")
    with pytest.raises(
        InputError, match=r"mocap\.rate_hertz: unknown key \(did you mean 'rate_hz'"
    ):
        validate(data, EstimationFile, "estimation.yaml")
