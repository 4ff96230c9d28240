"""Same seed, same flight: the twin runs as fast as it can and is deterministic for a seed
(DESIGN.md, Time); another seed draws other mocap noise."""

from __future__ import annotations

import dataclasses

import numpy as np
from flights import PAPER_TWIN

from twin.flights.fly import fly
from twin.scenario import Segment
from twin.settings import load_setup


def test_a_flight_is_deterministic_for_a_seed() -> None:
    s = load_setup(PAPER_TWIN)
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


def test_a_reset_twin_flies_as_a_new_one() -> None:
    """``Robot.reset`` puts everything back, the mocap's noise stream included (the bench and
    an env reuse one twin).  To rounding, not to the bit: the first steps after a reset differ
    from a new twin's at 1e-25 (MuJoCo's and JSBSim's arithmetic), which the walking's contacts
    grow to 5e-15..1.4e-12 m over 1.5 s; something a reset forgot would show in millimetres."""
    from twin.robot import Robot

    s = load_setup(PAPER_TWIN)
    segs = [
        Segment(name="takeoff", duration_s=0.5, speed_mps=0.0, legs="stand"),
        Segment(name="walk", duration_s=1.0, speed_mps=0.5),
    ]
    s = dataclasses.replace(s, scenario=s.scenario.model_copy(update={"segments": segs}))
    twin = Robot(s, seed=5)
    first = fly(s, seed=5, twin=twin)[1]
    twin.reset()
    new = Robot(s, seed=5)
    # the state right after the reset, exactly: JSBSim's (rotors, battery), MuJoCo's, the
    # autopilot's readings and integrators
    assert twin.plant.quad.host_readings() == new.plant.quad.host_readings()
    np.testing.assert_array_equal(twin.plant.readings(), new.plant.readings())
    for name in ("qpos", "qvel", "act", "ctrl"):
        np.testing.assert_array_equal(getattr(twin.plant.data, name), getattr(new.plant.data, name))
    assert twin.fc.integrators == new.fc.integrators
    again = fly(s, seed=5, twin=twin)[1]
    np.testing.assert_allclose(first.hip_pos_m, again.hip_pos_m, rtol=0, atol=1e-6)
    np.testing.assert_allclose(first.v_est_mps, again.v_est_mps, rtol=0, atol=1e-6)
    assert np.array_equal(first.contact, again.contact)
