"""Algorithm 2: statistics of its two branches, clipping, seeding; the constant-speed source."""

import numpy as np
import pytest

from legs.motion import ConstantMotion, PaperMotion


def _run(cfg, seed, n):
    m = PaperMotion(cfg)
    rng = np.random.default_rng(seed)
    return np.array([m.reset(rng)] + [m.step(rng) for _ in range(n - 1)])


def _unclipped(cfg):
    # Mid-range start and no clipping in reach, so the increments show their distributions.
    return cfg.model_copy(update={"v_max_mps": 1e9})


def test_uniform_jumps_every_k_steps(legs_cfg):
    cfg = _unclipped(legs_cfg.env.body_motion)
    m = PaperMotion(cfg)
    rng = np.random.default_rng(0)
    m.reset(rng)
    m._v = 1e6  # far from the lower clip
    v = np.array([m._v] + [m.step(rng) for _ in range(40000)])
    dv = np.diff(v)
    i = np.arange(1, len(v))  # step index that produced each increment
    jumps, jitter = dv[i % cfg.k == 0], dv[i % cfg.k != 0]
    assert jumps.min() >= cfg.a and jumps.max() <= cfg.b
    assert jumps.mean() == pytest.approx((cfg.a + cfg.b) / 2, abs=0.02)
    assert jumps.var() == pytest.approx((cfg.b - cfg.a) ** 2 / 12, rel=0.1)
    assert jitter.mean() == pytest.approx(cfg.c * cfg.mu, abs=0.002)
    assert jitter.std() == pytest.approx(cfg.c * np.sqrt(cfg.sigma2), rel=0.03)


def test_velocity_is_clipped_to_0_and_v_max(legs_cfg):
    cfg = legs_cfg.env.body_motion
    v = np.concatenate([_run(cfg, s, 500) for s in range(20)])
    assert v.min() >= 0.0 and v.max() <= cfg.v_max_mps
    assert (v == 0.0).any()  # the lower bound is reached, so that clip is exercised
    # A low ceiling makes the upper clip bite too.
    low = cfg.model_copy(update={"v_max_mps": 0.2})
    v = np.concatenate([_run(low, s, 500) for s in range(5)])
    assert v.max() == 0.2 and (v == 0.2).mean() > 0.1


def test_same_seed_same_velocity_sequence(legs_cfg):
    cfg = legs_cfg.env.body_motion
    np.testing.assert_array_equal(_run(cfg, 7, 300), _run(cfg, 7, 300))
    assert not np.array_equal(_run(cfg, 7, 300), _run(cfg, 8, 300))


def test_constant_motion_ramps_then_holds():
    m = ConstantMotion(1.0, 0.5, 0.05)
    rng = np.random.default_rng(0)
    v = [m.reset(rng)] + [m.step(rng) for _ in range(99)]
    assert v[0] == pytest.approx(0.025)
    assert v[39] == pytest.approx(1.0) and v[-1] == 1.0
    assert np.all(np.diff(v) >= 0)


def test_a_start_speed_spreads_the_first_speeds_and_zero_keeps_the_paper_s(legs_cfg):
    cfg = legs_cfg.env.body_motion
    assert cfg.start_max_mps == 0.0  # the paper's: from rest
    wide = cfg.model_copy(update={"start_max_mps": 1.5})
    first = np.array([_run(wide, s, 1)[0] for s in range(400)])
    # the start uniform in [0, 1.5], then the first jump of U(a, b), clipped at 0
    assert first.max() > 1.5 + cfg.a and first.max() <= 1.5 + cfg.b
    assert (first > 1.0).mean() == pytest.approx(0.33, abs=0.08)
    # at 0 the episode starts at rest and draws nothing more: its first speed is the first
    # jump alone, the paper's stream draw for draw
    for s in range(50):
        jump = np.random.default_rng(s).uniform(cfg.a, cfg.b)
        assert _run(cfg, s, 1)[0] == np.clip(jump, 0.0, cfg.v_max_mps)


def test_a_start_speed_above_the_top_is_refused(legs_cfg):
    from legs.config import PaperMotionConfig

    raw = legs_cfg.env.body_motion.model_dump() | {"start_max_mps": 2.0}
    with pytest.raises(ValueError, match="start_max_mps"):
        PaperMotionConfig.model_validate(raw)
