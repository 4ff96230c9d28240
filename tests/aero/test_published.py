"""The model against the Phantom 3's published figures (issue 12): top speed at the tilt limit,
climb and descent at their limits, and the table that sets them side by side."""

from __future__ import annotations

import pytest

from aero import checks as C


def test_top_speed_at_the_tilt_limit_is_the_published_one(vehicle, aero_file) -> None:
    pub = aero_file.check.published
    top, series = C.top_speed(vehicle)
    assert top["top_speed_mps"] == pytest.approx(pub.top_speed_mps, rel=C.BAR_TOP_SPEED_TOL)
    # steady at the limit: the tilt limit binds, not the rotors (duty well below 1)
    assert abs(top["accel_at_end_mps2"]) < 0.01
    assert top["tilt_deg"] == pytest.approx(vehicle.controller.limits.max_tilt_deg, abs=0.5)
    assert top["max_duty"] < 0.9
    # physical split: the linear rotor drag is a part, not the whole, of the drag at 16 m/s
    assert 0.3 < top["rotor_drag_share"] < 0.7
    assert top["mass_kg"] == pytest.approx(pub.mass_kg, rel=1e-6)  # the airframe alone
    assert max(series["vn"]) == pytest.approx(top["top_speed_mps"], rel=0.01)


def test_climb_and_descent_at_the_published_limits(vehicle, aero_file) -> None:
    pub = aero_file.check.published
    v = C.vertical_speed(vehicle, pub.climb_mps, pub.descent_mps)
    assert v["climb"]["speed_mps"] == pytest.approx(pub.climb_mps, rel=C.BAR_VERTICAL_SPEED_TOL)
    assert v["descent"]["speed_mps"] == pytest.approx(pub.descent_mps, rel=C.BAR_VERTICAL_SPEED_TOL)
    # climbing, the rotors see the air along the shaft (J > 0) and need more thrust per rpm;
    # descending, J < 0: the descent branch of the tables (aero/descent.py)
    assert v["climb"]["advance_ratio"] > 0.1 and v["descent"]["advance_ratio"] < -0.1
    assert v["climb"]["max_duty"] < 1.0


def test_descent_thrust_check_agrees_between_propagations(vehicle) -> None:
    d = C.descent_thrust(vehicle, 3.0, 5.0)
    for mode in ("jsbsim", "host"):
        assert d[mode]["descent_thrust_ratio"] > 1.02
        assert d[mode]["climb_thrust_ratio"] < 0.9
        # at a fixed duty the rotor slows in descent (its torque rises with C_P), so the thrust
        # gains less than the coefficient does
        assert d[mode]["descent_ct_ratio"] > d[mode]["descent_thrust_ratio"]
    assert d["jsbsim"]["descent_thrust_ratio"] == pytest.approx(
        d["host"]["descent_thrust_ratio"], rel=1e-6
    )


def test_published_table_gives_each_ratio(aero_file) -> None:
    pub = aero_file.check.published
    rows = C.published_table(
        pub,
        1.28,
        {"top_speed_mps": 8.0, "tilt_deg": 35.0},
        {"climb": {"speed_mps": 5.0}, "descent": {"speed_mps": 1.5}},
        {"flight_time_min": 46.0},
        0.85 * 9.80665,
        {"differential_s": 0.085},
    )
    r = {row["figure"]: row["ratio"] for row in rows}
    assert r["top_speed_mps"] == pytest.approx(0.5)
    assert r["descent_mps"] == pytest.approx(0.5)
    assert r["hover_time_min"] == pytest.approx(2.0)
    assert r["max_thrust_per_rotor_kg"] == pytest.approx(1.0)
    assert r["motor_time_constant_s"] == pytest.approx(0.085 / pub.motor_time_constant_s)
    assert r["mass_kg"] == pytest.approx(1.0)


def test_motor_time_constant_collective_is_slower(vehicle) -> None:
    m = C.motor_time_constant(vehicle)
    # aero/models/README.md: ~0.07 s differential (the pack current holds), longer collective
    assert m["differential_s"] == pytest.approx(0.074, abs=0.01)
    assert m["differential_s"] < m["collective_s"]
