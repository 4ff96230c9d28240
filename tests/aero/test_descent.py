"""The propeller in axial descent: the tables below J = 0 (aero/descent.py) and what they do."""

from __future__ import annotations

import math

import pytest

from aero import Quadrotor
from aero import descent as D
from tests.aero.conftest import with_payload


def test_descent_rows_are_the_generators() -> None:
    """The rows below J = 0 in DJI_9450.xml are what ``python -m aero.descent`` writes."""
    rows = D.descent_rows()
    for name, col in (("C_THRUST", 1), ("C_POWER", 2)):
        t = D.table(name)
        below = t[t[:, 0] < 0.0]
        assert len(below) == len(rows)
        for (j, c), r in zip(below, rows, strict=True):
            assert j == pytest.approx(r[0], abs=5e-5) and c == pytest.approx(r[col], abs=5e-5)


def test_inflow_model_meets_momentum_theory_at_its_ends() -> None:
    assert D.induced_ratio(0.0) == pytest.approx(1.0)  # hover: v_i = v_h
    # Young's fit meets the windmill-brake branch at x = -2 to within its own 3 %
    assert D.induced_ratio(-2.0 + 1e-9) == pytest.approx(D.induced_ratio(-2.0 - 1e-9), rel=0.03)
    # climb: momentum theory, e.g. V = 1.5 v_h gives v_i = 0.5 v_h
    assert D.induced_ratio(1.5) == pytest.approx(0.5)


def test_the_branch_ends_where_no_air_flows_through_the_disc() -> None:
    j, ct, _ = D.descent_rows()[0]
    assert D.inflow(j, ct) == pytest.approx(0.0, abs=0.01)
    # thrust rises through the descent (past the slight dip of the fit near hover)
    cts = [r[1] for r in D.descent_rows()]
    assert cts[0] > 1.3 * D.table("C_THRUST")[-1, 1] and max(cts) == cts[0]


def _thrust_at(vehicle, v_down_mps: float, host: bool) -> float:
    """Total rotor thrust (N) at hover duty after 1.5 s of steady axial flow, the airframe
    alone: moving down at ``v_down_mps`` (host propagation) or held in a wind blowing up."""
    q = Quadrotor(with_payload(vehicle, 0.0), host_propagation=host)
    q.set_esc([q.hover_duty()] * 4)
    if not host:
        q.hold_down(True)
        q.fdm["atmosphere/wind-down-fps"] = -v_down_mps / 0.3048  # JSBSim: the boundary
    for _ in range(1500):
        if host:
            q.step_at((0.0, 0.0, v_down_mps), (1.0, 0.0, 0.0, 0.0), 2.0)
        else:
            q.step()
    return float(sum(q.rotor_thrust_n()))


@pytest.mark.parametrize("host", [False, True])
def test_a_descending_rotor_gains_thrust(vehicle, host: bool) -> None:
    """At a fixed duty, 3 m/s of descent (the Phantom 3's limit) gives more thrust than hover
    and 3 m/s of climb less, in JSBSim's own propagation and with the host's (the plant's)."""
    hover = _thrust_at(vehicle, 0.0, host)
    down = _thrust_at(vehicle, 3.0, host)
    up = _thrust_at(vehicle, -3.0, host)
    assert down > 1.02 * hover and up < 0.95 * hover
    assert not math.isclose(down, hover, rel_tol=1e-3)
