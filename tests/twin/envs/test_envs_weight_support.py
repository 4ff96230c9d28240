"""The autopilot's walking mode (body weight support) on the coupled plant: the vehicle carries
its configured share of the weight and the legs the rest, measured; off, the controller is
the one it was."""

from __future__ import annotations

import numpy as np
import pytest
from flights import PAPER_TWIN

from aero.controller import Setpoint
from aero.quadrotor import G0_MPS2 as G
from twin.envs.config import load_coupled
from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.settings import load_setup


def _standing(share: float) -> PseudoLocomotionCoupledEnv:
    import dataclasses

    setup = load_setup(PAPER_TWIN)
    tw = setup.twin
    ws = tw.autopilot.weight_support.model_copy(update={"vehicle_share": share})
    ap = tw.autopilot.model_copy(update={"weight_support": ws})
    setup = dataclasses.replace(setup, twin=tw.model_copy(update={"autopilot": ap}))
    coupled = load_coupled()[0]
    # always standing: every Algorithm-2 jump starts a standing phase, the setpoint stays at 0
    coupled = coupled.model_copy(update={"env": coupled.env.model_copy(update={"stand_prob": 1.0})})
    env = PseudoLocomotionCoupledEnv(config=coupled, setup=setup, velocity_source="truth")
    return env


@pytest.mark.parametrize("share", [0.85, 0.75, 0.7])
def test_the_vehicle_carries_its_share_and_the_legs_the_rest(share) -> None:
    env = _standing(share)
    env.reset(seed=0)
    hold = env.obs.targets_to_action(np.zeros(4))  # the zero posture
    ground, thrust, margin, hip = [], [], [], []
    for i in range(40):  # 2 s
        _, _, terminated, _, info = env.step(hold)
        assert not terminated
        assert info["v_setpoint_mps"] == 0.0
        if i >= 20:
            ground.append(info["ground_force_n"])
            thrust.append(info["thrust_n"])
            margin.append(info["thrust_margin"])
            hip.append(info["hip_height_error_m"])
    w = env.plant.weight_n()
    # the legs carry the rest of the weight, within 10 % of their share; both feet down
    assert np.mean(ground) == pytest.approx((1 - share) * w, rel=0.10)
    assert info["contact"].all()
    # thrust and ground together carry the robot, the thrust its share and the height spring's
    # pull at the hip's offset (the legs give a little under their load)
    assert np.mean(thrust) + np.mean(ground) == pytest.approx(w, rel=0.02)
    ws = load_setup(PAPER_TWIN).twin.autopilot.weight_support
    spring_n = w / G * ws.pos_p_z * ws.vel_p_z * np.mean(hip)
    assert np.mean(thrust) == pytest.approx(share * w - spring_n, rel=0.02)
    # the margin left: the rotors' ceiling (T/W 2.67 at the airframe's 1.28 kg, aero check)
    # is about 33.5 N against the share's 15.6 N
    assert 0.4 < np.mean(margin) < 0.7
    # the height loop's spring holds the hip near the ride height, not the legs' reach
    assert abs(info["hip_height_error_m"]) < 0.01


def test_walking_mode_is_off_by_default_and_off_changes_nothing() -> None:
    assert Setpoint().weight_support is False
    env = _standing(0.85)
    fc = env.fc
    r = env.plant.readings().copy()
    sp = Setpoint(position_ned_m=(0.0, 0.0, r[2] - 0.01), yaw_rad=0.0)
    fc.arm(r)
    plain = fc.update(r, sp)
    t_plain = fc.last_thrust_n
    fc.set_weight_support(0.5, 1.0, 1.0)  # configured but not asked for: the same duties
    fc.arm(r)
    assert fc.update(r, sp) == plain
    sp.weight_support = True
    fc.arm(r)
    fc.update(r, sp)
    assert fc.last_thrust_n < t_plain
    with pytest.raises(ValueError):
        fc.set_weight_support(1.2, 1.0, 1.0)


@pytest.mark.parametrize("mode", ["weight_support", "hold"])
def test_the_twins_flights_walk_in_the_configured_walk_mode(mode) -> None:
    """``autopilot.walk_mode``: while the legs walk (here held in the zero posture, feet on the
    ground at the ride height), the twin's autopilot carries the walking mode's share of the
    weight and the legs the rest; in ``hold`` it holds the hip at the ride height and the legs
    carry almost nothing.  Standing at the ground each keeps its mode; in the air, the hold."""
    import dataclasses

    from twin.robot import Robot

    setup = load_setup(PAPER_TWIN)
    ap = setup.twin.autopilot.model_copy(update={"walk_mode": mode})
    setup = dataclasses.replace(setup, twin=setup.twin.model_copy(update={"autopilot": ap}))
    twin = Robot(setup, seed=0)
    sp = twin.sp
    sp.position_ned_m = twin.setpoint_ned(np.array([0.0, 0.0, setup.twin.coupling.ride_height_m]))
    sp.velocity_ned_mps, sp.yaw_rad = (0.0, 0.0, 0.0), 0.0
    zero = np.zeros(4)
    ground = []
    ticks_per_s = round(1.0 / twin.dt_s)
    for k in range(3 * ticks_per_s):  # 3 s "walking" in place
        twin.step_setpoint(sp, stand=False, servos=zero)
        assert sp.weight_support is (mode == "weight_support")
        if k >= 2 * ticks_per_s:
            ground.append(twin.ground_force_n())
    w = twin.weight_n()
    share = ap.weight_support.vehicle_share
    if mode == "weight_support":
        assert np.mean(ground) == pytest.approx((1 - share) * w, rel=0.10)
    else:
        # measured 0.014 N: the feet touch at the ride height, the vehicle holds the hip there
        assert np.mean(ground) < 0.1 * (1 - share) * w
    # standing at the ground in the zero posture the walking mode carries its stand share,
    # moved to at its rate, not stepped (a step rocks the robot off its feet); in the air never
    ws = ap.weight_support
    ramp_steps = round(abs(share - ws.stand_share) / ws.share_rate_per_s / twin.plant.dt_s)
    stand, shares = [], []
    for _ in range(ramp_steps + round(1.5 * ticks_per_s)):
        twin.step_setpoint(sp, stand=True)
        assert sp.weight_support is (mode == "weight_support")
        stand.append(twin.ground_force_n())
        shares.append(twin.fc.weight_support[0])
    if mode == "weight_support":
        assert ws.stand_share < share
        steps = np.abs(np.diff([share, *shares]))
        assert steps.max() == pytest.approx(ws.share_rate_per_s * twin.plant.dt_s)
        assert shares[ramp_steps // 2] == pytest.approx((share + ws.stand_share) / 2, abs=1e-3)
        assert shares[-1] == ws.stand_share
        assert np.mean(stand[-ticks_per_s // 2 :]) == pytest.approx(
            (1 - ws.stand_share) * w, rel=0.10
        )
        # walking again, back to the walking share at the same rate
        twin.step_setpoint(sp, stand=False, servos=zero)
        assert twin.fc.weight_support[0] == pytest.approx(ws.stand_share + steps.max())
    twin.step_setpoint(sp, stand=True, ground=False)
    assert sp.weight_support is False


def test_a_policy_that_stands_the_legs_stands_on_the_walking_share() -> None:
    """``policy.stand: policy``: the coupled env trained the policy to stand on the walking
    mode's share, so the twin's stand keeps it (the stand share is the zero posture's)."""
    import dataclasses

    from twin.robot import Robot

    setup = load_setup(PAPER_TWIN)
    tw = setup.twin
    ap = tw.autopilot.model_copy(update={"walk_mode": "weight_support"})
    policy = tw.policy.model_copy(update={"stand": "policy", "joint_angles": "measured"})
    setup = dataclasses.replace(
        setup, twin=tw.model_copy(update={"autopilot": ap, "policy": policy})
    )
    twin = Robot(setup, seed=0)
    sp = twin.sp
    sp.position_ned_m = twin.setpoint_ned(np.array([0.0, 0.0, tw.coupling.ride_height_m]))
    sp.velocity_ned_mps, sp.yaw_rad = (0.0, 0.0, 0.0), 0.0
    for _ in range(200):
        twin.step_setpoint(sp, stand=True)
        assert twin.fc.weight_support[0] == ap.weight_support.vehicle_share
    assert ap.weight_support.stand_share != ap.weight_support.vehicle_share


def _scheduled(setup):
    """The setup with the walking share scheduled on speed (weight_support.by_speed)."""
    import dataclasses

    from twin.settings import ShareSchedule

    tw = setup.twin
    ws = tw.autopilot.weight_support.model_copy(
        update={"by_speed": ShareSchedule(speeds_mps=[0.3, 0.8], shares=[0.7, 0.55])}
    )
    ap = tw.autopilot.model_copy(update={"weight_support": ws, "walk_mode": "weight_support"})
    return dataclasses.replace(setup, twin=tw.model_copy(update={"autopilot": ap})), ws


def test_the_coupled_env_carries_the_share_of_its_speed_setpoint() -> None:
    """With ``by_speed`` the vehicle's share follows Algorithm 2's setpoint as it ramps, and
    the ground-force term's allowance is the legs' share at that speed."""
    setup, ws = _scheduled(load_setup(PAPER_TWIN))
    env = PseudoLocomotionCoupledEnv(config=load_coupled()[0], setup=setup, velocity_source="truth")
    env.reset(seed=3)
    # as in the twin's flights (the next test), the share moves at share_rate_per_s; the
    # first policy step's first tick has begun at reset
    most = ws.share_rate_per_s * env.dt + 1e-12
    assert env.fc.weight_support[0] == pytest.approx(ws.share_at(0.0), abs=most)
    hold = env.obs.targets_to_action(np.zeros(4))
    shares, before, caught_up = set(), env.fc.weight_support[0], 0
    for _ in range(60):
        _, _, terminated, _, info = env.step(hold)
        if terminated:
            break
        share = env.fc.weight_support[0]
        goal = ws.share_at(info["v_setpoint_mps"])
        assert abs(share - before) <= most
        assert min(before, goal) - 1e-12 <= share or abs(share - before) == pytest.approx(most)
        caught_up += share == pytest.approx(goal, abs=1e-12)
        assert env.legs_share_n == pytest.approx((1.0 - share) * env.plant.weight_n())
        shares.add(round(share, 3))
        before = share
    assert len(shares) > 5  # the setpoint moved through the schedule
    assert caught_up > 10  # and the share followed it
    env.reset(seed=4)  # a new episode starts at rest
    assert env.fc.weight_support[0] == pytest.approx(ws.share_at(0.0), abs=most)


def test_the_twins_walk_carries_the_share_of_its_speed_setpoint() -> None:
    """In the twin's flights the scheduled share is moved to at ``share_rate_per_s`` as the
    speed setpoint changes, as between walking and standing."""
    from aero.frames import world_to_ned
    from twin.robot import Robot

    setup, ws = _scheduled(load_setup(PAPER_TWIN))
    twin = Robot(setup, seed=0)
    sp = twin.sp
    dt = twin.plant.dt_s
    x = np.array([0.0, 0.0, setup.twin.coupling.ride_height_m])
    sp.yaw_rad = 0.0
    zero = np.zeros(4)
    step = ws.share_rate_per_s * dt
    for speed in (0.0, 0.8, 0.55):
        sp.velocity_ned_mps = tuple(world_to_ned(np.array([speed, 0.0, 0.0])).tolist())
        before = twin.fc.weight_support[0]
        goal = ws.share_at(speed)
        n = round(abs(goal - before) / step) + 5
        for _ in range(n):
            x[0] += speed * dt
            sp.position_ned_m = twin.setpoint_ned(x)
            twin.step_setpoint(sp, stand=False, servos=zero)
            assert abs(twin.fc.weight_support[0] - before) <= step + 1e-12
            before = twin.fc.weight_support[0]
        assert twin.fc.weight_support[0] == pytest.approx(goal)


def _rig_lowered(setup, offset_m):
    """The setup in the walking mode with its rig height ``offset_m`` off the ride height."""
    import dataclasses

    tw = setup.twin
    ws = tw.autopilot.weight_support.model_copy(update={"height_offset_m": offset_m})
    ap = tw.autopilot.model_copy(update={"weight_support": ws, "walk_mode": "weight_support"})
    return dataclasses.replace(setup, twin=tw.model_copy(update={"autopilot": ap}))


def test_the_walking_segments_fly_at_the_rig_height_and_the_stands_at_the_ride_height() -> None:
    from twin.scenario import reference

    setup = _rig_lowered(load_setup(PAPER_TWIN), -0.003)
    ride = setup.twin.coupling.ride_height_m
    assert setup.twin.autopilot.walk_height_offset_m() == -0.003
    hold = setup.twin.model_copy(
        update={"autopilot": setup.twin.autopilot.model_copy(update={"walk_mode": "hold"})}
    )
    assert hold.autopilot.walk_height_offset_m() == 0.0  # the position hold has no rig
    ref = reference(setup.scenario, ride, 0.001, setup.twin.autopilot.walk_height_offset_m())
    plain = reference(setup.scenario, ride, 0.001)
    for i, s in enumerate(setup.scenario.segments):
        at = ref.steady & (ref.segment == i)
        want = ride + s.height_offset_m + (-0.003 if s.legs == "policy" else 0.0)
        assert at.any() and np.allclose(ref.position_m[at, 2], want)
    # the same path otherwise, the height moved at the scenario's climb rate
    np.testing.assert_allclose(ref.position_m[:, :2], plain.position_m[:, :2])
    assert np.abs(np.diff(ref.position_m[:, 2])).max() <= setup.scenario.climb_mps * 0.001 + 1e-12


def test_the_coupled_env_holds_its_rig_height_and_measures_the_body_from_it() -> None:
    """A rig set 3 mm lower presses the standing legs onto the floor (the height spring's
    pull), and the body state's height error is measured from the rig's height."""
    ground, err = {}, {}
    for offset in (0.0, -0.003):
        setup = _rig_lowered(load_setup(PAPER_TWIN), offset)
        coupled = load_coupled()[0]
        coupled = coupled.model_copy(
            update={"env": coupled.env.model_copy(update={"stand_prob": 1.0})}
        )
        env = PseudoLocomotionCoupledEnv(config=coupled, setup=setup, velocity_source="truth")
        assert env.ride_height_m == pytest.approx(setup.twin.coupling.ride_height_m + offset)
        env.reset(seed=0)
        hold = env.obs.targets_to_action(np.zeros(4))
        g, e = [], []
        for i in range(40):
            _, _, terminated, _, info = env.step(hold)
            assert not terminated
            if i >= 20:
                g.append(info["ground_force_n"])
                e.append(info["hip_height_error_m"])
        ground[offset], err[offset] = np.mean(g), np.mean(e)
    ws = load_setup(PAPER_TWIN).twin.autopilot.weight_support
    spring_n_per_m = env.plant.weight_n() / G * ws.pos_p_z * ws.vel_p_z
    # the legs give a little under the extra load: most of the 3 mm goes into the spring, and
    # the hip stands that much above the rig's height, as the body state measures it
    extra = ground[-0.003] - ground[0.0]
    assert 0.5 * spring_n_per_m * 0.003 < extra < 1.1 * spring_n_per_m * 0.003
    held = err[-0.003] - err[0.0]
    assert held == pytest.approx(extra / spring_n_per_m, abs=5e-4)
