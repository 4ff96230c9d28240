"""Scenario files and the reference they make: speed ramps at the scenario's acceleration, the
heading turns at the segment's yaw rate, the steady part starts settle_s after a change."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from twin.config import load, validate
from twin.errors import InputError
from twin.scenario import Scenario, Segment, reference

REPO = Path(__file__).resolve().parents[2]
DT = 0.001


def _scenario(**kw) -> Scenario:
    base = dict(
        name="t",
        description="test",
        accel_mps2=0.5,
        climb_mps=0.1,
        settle_s=1.0,
        segments=[
            Segment(name="stand", duration_s=1.0, speed_mps=0.0, legs="stand"),
            Segment(name="walk", duration_s=4.0, speed_mps=1.0),
            Segment(name="turn", duration_s=2.0, speed_mps=1.0, yaw_rate_dps=45.0),
        ],
    )
    return Scenario(**(base | kw))


def test_speed_ramps_at_the_scenario_acceleration_and_integrates_to_position() -> None:
    ref = reference(_scenario(), 0.47, DT)
    assert ref.n == 7000
    walk = ref.segment == 1
    dv = np.diff(ref.speed_mps[walk])
    assert dv.max() == pytest.approx(0.5 * DT)  # the 0.5 m/s^2 ramp
    assert ref.speed_mps[walk][-1] == pytest.approx(1.0)
    # x is the integral of the speed along x while the heading is 0
    x_end = ref.position_m[np.flatnonzero(walk)[-1], 0]
    assert x_end == pytest.approx(np.sum(ref.speed_mps[walk]) * DT, rel=1e-9)
    assert (ref.position_m[:, 2] == 0.47).all()


def test_the_heading_turns_at_the_yaw_rate_and_the_path_follows_it() -> None:
    ref = reference(_scenario(), 0.47, DT)
    turn = ref.segment == 2
    assert ref.yaw_rad[turn][-1] == pytest.approx(math.radians(90.0), rel=1e-3)
    v = ref.velocity_mps[turn][-1]
    assert math.atan2(v[1], v[0]) == pytest.approx(ref.yaw_rad[turn][-1])  # velocity along it


def test_steady_starts_settle_s_after_the_last_change() -> None:
    ref = reference(_scenario(), 0.47, DT)
    walk = np.flatnonzero(ref.segment == 1)
    ramp_end = walk[0] + round(1.0 / 0.5 / DT)  # 2 s to reach 1 m/s
    first_steady = walk[np.flatnonzero(ref.steady[walk])[0]]
    assert first_steady == pytest.approx(ramp_end + round(1.0 / DT), abs=2)
    assert ref.stand[: walk[0]].all() and not ref.stand[walk].any()


def test_height_offsets_ramp_at_the_climb_rate() -> None:
    scen = _scenario(
        segments=[
            Segment(name="up", duration_s=2.0, speed_mps=0.0, legs="stand"),
            Segment(name="hi", duration_s=2.0, speed_mps=0.0, height_offset_m=0.1, legs="stand"),
        ]
    )
    ref = reference(scen, 0.47, DT)
    z = ref.position_m[:, 2]
    assert np.diff(z).max() == pytest.approx(0.1 * DT)
    assert z[-1] == pytest.approx(0.57)
    assert ref.head(100).n == 100


def test_the_shipped_scenario_loads_and_bad_ones_name_the_key() -> None:
    scen = load(REPO / "configs" / "scenarios" / "walk.yaml", Scenario)
    speeds = [s.speed_mps for s in scen.segments]
    assert {0.5, 0.75, 1.0} <= set(speeds) and speeds[-1] == 0.0
    assert any(s.yaw_rate_dps for s in scen.segments)
    data = scen.model_dump()
    data["segments"][1]["sped_mps"] = 1.0
    with pytest.raises(InputError, match=r"segments\.1\.sped_mps: unknown key"):
        validate(data, Scenario, "walk.yaml")
    data = scen.model_dump()
    data["segments"][1]["speed_mps"] = 2.5
    with pytest.raises(InputError, match=r"segments\.1\.speed_mps"):
        validate(data, Scenario, "walk.yaml")


def test_a_turn_at_the_same_speed_settles_as_a_change_of_speed() -> None:
    # the turn keeps the walk's 1.0 m/s: its first settle_s is left out, as after a ramp
    ref = reference(_scenario(), 0.47, DT)
    turn = np.flatnonzero(ref.segment == 2)
    assert not ref.steady[turn[: round(1.0 / DT)]].any()
    assert ref.steady[turn[round(1.0 / DT) + 1 :]].all()
    # a reversal of the turn at the same speed too
    scen = _scenario()
    back = Segment(name="back", duration_s=2.0, speed_mps=1.0, yaw_rate_dps=-45.0)
    ref = reference(_scenario(segments=[*scen.segments, back]), 0.47, DT)
    back_k = np.flatnonzero(ref.segment == 3)
    assert not ref.steady[back_k[: round(1.0 / DT)]].any() and ref.steady[back_k[-1]]


def test_the_range_scenario_spans_the_speeds_and_turns_both_ways() -> None:
    scen = load(REPO / "configs" / "scenarios" / "range.yaml", Scenario)
    straight = {s.speed_mps for s in scen.segments if s.legs == "policy" and not s.yaw_rate_dps}
    assert {0.25, 0.5, 0.75, 1.0, 1.25, 1.5} <= straight
    turns = {(s.speed_mps, s.yaw_rate_dps) for s in scen.segments if s.yaw_rate_dps}
    assert turns == {(v, r) for v in (0.5, 1.0) for r in (20.0, -20.0)}
    assert scen.segments[-1].speed_mps == 0.0 and scen.segments[-1].legs == "stand"
    # every segment has a steady part to measure (the estimator's RMSE is held in each)
    ref = reference(scen, 0.47, DT)
    assert all((ref.steady & (ref.segment == i)).any() for i in range(len(scen.segments)))
    # every segment is reported by its name: a name used twice is bad input
    data = scen.model_dump()
    data["segments"][2]["name"] = data["segments"][1]["name"]
    with pytest.raises(InputError, match=r"segments: .*'walk_0.25' is used more than once"):
        validate(data, Scenario, "range.yaml")
