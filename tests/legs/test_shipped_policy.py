"""The policy committed in legs/policies/ still meets its bars, so no change to the model or the
env can silently break it. Deterministic: the NumPy policy and seeded episodes."""

from pathlib import Path

import pytest

from legs.evaluate import check_bars, evaluate
from legs.export import NumpyPolicy

SHIPPED = Path(__file__).resolve().parents[2] / "legs" / "policies" / "walker.npz"


@pytest.fixture(scope="module")
def result(legs_cfg):
    policy = NumpyPolicy.load(SHIPPED)
    return evaluate(policy, legs_cfg, speeds_mps=[0.5, 0.75, 1.0], episodes=5, seed=0)[0]


def test_return_beats_the_paper(result, legs_cfg):
    assert result["return_pct"] >= legs_cfg.eval.bars.return_pct_min


@pytest.mark.parametrize("speed", [0.5, 0.75, 1.0])
def test_stance_foot_is_still(result, legs_cfg, speed):
    row = next(r for r in result["speeds"] if r["speed_mps"] == speed)
    bars = legs_cfg.eval.bars
    assert row["stance_foot_speed_median_mps"] <= bars.stance_foot_speed_median_max_mps
    assert row["midstance_foot_speed_mean_mps"] <= bars.midstance_foot_speed_mean_max_mps
    assert row["steps"] >= 5  # it walks: the metrics come from real steps
    assert row["airborne_frac"] < 0.2


def test_stride_rises_with_speed(result, legs_cfg):
    strides = [r["stride_m"] for r in result["speeds"]]
    assert strides == sorted(strides) and strides[0] < strides[-1]
    assert all(check_bars(result, legs_cfg).values())


def test_evaluation_is_deterministic(legs_cfg, result):
    again = evaluate(NumpyPolicy.load(SHIPPED), legs_cfg, speeds_mps=[0.5], episodes=1, seed=0)[0]
    first = next(r for r in result["speeds"] if r["speed_mps"] == 0.5)
    assert again["speeds"][0] == first


def test_the_return_s_shortfall_is_split_by_the_body_s_speed(result, legs_cfg):
    """``return_lost_by_speed``: where the paper walker's return goes, the stops first; the
    bands' points add up to what the return falls short of its maximum."""
    rows = result["return_lost_by_speed"]
    assert rows[0]["speeds_mps"] == "stopped"  # Algorithm 2's clip at 0 stops the body
    assert [r["speeds_mps"][0] for r in rows[1:]] == sorted(r["speeds_mps"][0] for r in rows[1:])
    assert sum(r["steps_frac"] for r in rows) == pytest.approx(1.0)
    assert sum(r["lost_pct"] for r in rows) == pytest.approx(100 - result["return_pct"])
    assert all(r["steps_frac"] > 0 for r in rows)


def test_the_paper_walker_stands_on_both_feet_at_the_stops(result, legs_cfg):
    """``stops``: the feet at Algorithm 2's stopped steps, a stop's first step apart (the policy
    meets it before it has read it).  The paper walker crawls in double support, so a stop finds
    it standing (measured over 10 episodes: both feet down at 99 % of the first stopped steps
    and all the later ones); the parts' steps are the stopped band's."""
    stops = result["stops"]
    rows = result["return_lost_by_speed"]
    steps = sum(f["steps"] for f in stops.values())
    # the shares are of the 5 episodes' steps: the stopped band's, as a count
    total = steps / rows[0]["steps_frac"]
    assert total == pytest.approx(5 * legs_cfg.env.episode_steps, abs=1e-6)
    assert stops["first"]["steps"] > 0 and stops["later"]["steps"] > 0
    for part in stops.values():
        assert part["both_feet_down_frac"] >= 0.95
        assert part["both_feet_down_frac"] + part["one_foot_down_frac"] <= 1.0
