"""The default walker flown through the whole real-hardware chain, for both personalities:
`twin sitl`'s vehicle (loopback UDP) <-> `twin bridge`'s measured loop and weight support <->
the robot's own servos on an ICS chain (pty) and a Motive NatNet server streaming the twin's mocap
model of the body (loopback UDP), on the twin's clock in lockstep (twin.flights.hil).  The
bridge carries the robot with attitude and thrust setpoints while the walker walks at 0.5 m/s
and stops; the figures come from the vehicle's truth."""

from __future__ import annotations

import pytest

from twin.flights.hil import ATTITUDE_MODE, Chain
from twin.hardware import load_hardware

BARS = load_hardware().chain_bars  # configs/hardware.yaml


@pytest.fixture(scope="module", params=["arducopter", "px4"])
def flown(request):
    chain = Chain(request.param)
    try:
        figures = chain.fly()
    finally:
        chain.close()
    return request.param, chain, figures


def test_the_walker_walks_and_stops_through_the_chain(flown):
    personality, chain, f = flown
    walk, stop = f["walk"], f["stop"]
    assert walk["window_s"] >= 2.5  # the steady part of the 5 s walk
    assert walk["both_feet_off_frac"] <= BARS.both_feet_off_frac, walk
    assert walk["stance_foot_speed_median_mps"] <= BARS.stance_foot_speed_median_mps, walk
    assert walk["speed_mps"] == pytest.approx(0.5, abs=0.1)  # it went, at about the command
    assert stop["both_feet_down_frac"] >= BARS.stop_both_feet_down_frac, stop


def test_the_bridge_carried_the_robot_as_a_stock_autopilot_takes_it(flown):
    personality, chain, f = flown
    v, b = f["vehicle"], f["bridge"]
    assert v["mode"] == ATTITUDE_MODE[personality][0]
    sim_rate = chain.hw.support.rate_hz
    # attitude setpoints at the support's rate from its start, each flown by the vehicle
    assert v["attitude_targets"] == pytest.approx(v["attitude_mode_s"] * sim_rate, rel=0.05)
    assert v["attitude_mode_s"] >= 0.9 * f["sim_s"] - 1.5
    name = {"px4": "MPC_THR_HOVER", "arducopter": "MOT_THST_HOVER"}[personality]
    # read from the autopilot's parameter (a float32 on the wire)
    assert v["hover_thrust"] == pytest.approx(chain.sitl.vehicle.params[name].value, rel=1e-6)
    assert v["clock"] == "TIMESYNC"
    # the accelerometer at the asked rate reached the estimator, the joints from the replies
    asked = chain.hw.vehicle.request_hz["HIGHRES_IMU"]
    assert b["imu_samples"] >= 0.8 * asked * (f["sim_s"] - 3.0)
    assert b["servo_faults"] == 0 and b["servo_commands"] > 0
    walked = [e for e in b["events"] if e["mode"] == "walk"]
    assert walked and all(e["why"] == "" for e in walked)


def test_the_loops_latency_is_within_a_policy_period(flown):
    _, chain, f = flown
    lat = f["latency_ms"]
    assert lat["n"] >= 50
    # on the chain's clock (the lockstep's: the same on any machine): a frame's arrival to the
    # servo command its policy step caused
    assert lat["p50"] <= lat["p95"] <= lat["max"] <= lat["budget"]
