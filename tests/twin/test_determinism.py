"""Same seed, same flight: the twin runs as fast as it can and is deterministic for a seed
(DESIGN.md, Time); another seed draws other mocap noise."""

from __future__ import annotations

import dataclasses

import numpy as np

from twin.flights.fly import fly
from twin.flights.scenario import Segment
from twin.settings import load_setup


def test_a_flight_is_deterministic_for_a_seed() -> None:
    s = load_setup()
    segs = [
        Segment(name="takeoff", duration_s=1.0, speed_mps=0.0, legs="stand"),
        Segment(name="walk", duration_s=1.5, speed_mps=0.5),
    ]
    s = dataclasses.replace(s, scenario=s.scenario.model_copy(update={"segments": segs}))
    a, b, c = (fly(s, seed=seed)[1] for seed in (3, 3, 4))
    assert np.array_equal(a.hip_pos_m, b.hip_pos_m)
    assert np.array_equal(a.v_est_mps, b.v_est_mps)
    assert np.array_equal(a.contact, b.contact)
    assert not np.array_equal(a.v_est_mps, c.v_est_mps)
