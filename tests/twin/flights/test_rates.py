"""The robot's default rates (``rates.autopilot_hz``: the autopilot and the force model every
k-th MuJoCo step) change no figure of ``twin legs check`` beyond its noise against the 1 kHz
lockstep reference (twin/flights/rates.py), and the judgement catches a rate that does."""

from __future__ import annotations

import pytest

from twin.flights.rates import judge, resolution
from twin.settings import load_setup


def _runs(**figures):
    """Four seeds' figures: name -> the four values."""
    return [{k: v[i] for k, v in figures.items()} for i in range(4)]


def test_a_figure_may_move_by_its_scatter_its_discretisation_or_its_resolution() -> None:
    bars = load_setup().twin.bars
    ref = _runs(**{"walk_1.00 airborne_frac": [0.030, 0.031, 0.029, 0.030]})
    half = _runs(**{"walk_1.00 airborne_frac": [0.040, 0.041, 0.039, 0.040]})
    # moved by 0.008: inside the half step's 0.010
    ok = judge(ref, half, _runs(**{"walk_1.00 airborne_frac": [0.038] * 4}), bars)
    assert ok["walk_1.00 airborne_frac"]["within_noise"]
    # moved by 0.02: beyond the half step's 0.010, the seeds' 0.0014, 5 % of the 0.05 bar
    bad = judge(ref, half, _runs(**{"walk_1.00 airborne_frac": [0.050] * 4}), bars)
    assert not bad["walk_1.00 airborne_frac"]["within_noise"]
    assert resolution("walk_1.00 airborne_frac", bars, 0.03) == pytest.approx(0.0025)
    # without a bar, 1 % of the value: the stride
    assert resolution("walk_0.50 stride_m", bars, 0.2) == pytest.approx(0.002)


def test_the_default_autopilot_rate_changes_no_flight_figure_beyond_its_noise() -> None:
    from twin.flights.rates import compare_rates

    setup = load_setup()
    rate = setup.twin.rates.autopilot_hz
    assert rate is not None and rate < 1e6 / setup.aero.dt_us  # the default is multi-rate
    # both seed sets `twin legs check` flies (its seeds and the held-out ones): the rate moves
    # walk_0.75's both feet off by about its resolution (5 % of the bar, 0.0025), 0.0023-0.0031
    # on four seeds or eight, and four seeds alone cannot tell that from the noise
    walking = setup.twin.bars.walking
    out = compare_rates(setup, rate, [*walking.seeds, *walking.held_out_seeds])
    moved = {k: f for k, f in out["figures"].items() if not f["within_noise"]}
    assert not moved
    assert len(out["figures"]) > 25  # every walking segment's figures were flown


def test_a_tenth_of_the_physics_rate_is_caught() -> None:
    """At 100 Hz the rate loop is too slow for the legs' loads: the flights at 1.0 m/s pitch
    twice as much and fly more (measured: pitch 2.6 -> 5.7 deg, both feet off 0.036 -> 0.09)."""
    from twin.flights.rates import compare_rates

    setup = load_setup()
    out = compare_rates(setup, 100.0, [0, 1])
    assert not out["all_within_noise"]
    assert not out["figures"]["walk_1.00 airframe_pitch_max_abs_deg"]["within_noise"]
