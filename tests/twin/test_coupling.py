"""The coupling of the JSBSim quadrotor and the MuJoCo legs: the legs feel the body accelerate,
the thrust carries the whole robot, the ground its share, nothing drifts, both engines integrate
the same airframe, and the coupling step converges."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aero.frames import ned_to_world, world_to_ned
from aero.quadrotor import G0_MPS2
from twin.flights.robot import Twin
from twin.flights.scenario import Scenario, Segment, reference
from twin.settings import load_setup, with_physics_rate


@pytest.fixture(scope="module")
def setup():
    return load_setup()


def _hold(twin: Twin, hip_m, steps: int, *, vel=(0.0, 0.0, 0.0)):
    """Hold the hip at ``hip_m`` (world) with the legs standing; yield after each step."""
    hip_m, vel = np.asarray(hip_m, dtype=float), np.asarray(vel, dtype=float)
    for _ in range(steps):
        yield twin.step(hip_m, vel, 0.0, stand=True)


def _rotor_thrust_n(twin: Twin) -> float:
    return float(twin.quad.rotor_thrust_n().sum())


def test_ride_height_is_where_the_nominal_legs_reach_the_ground(setup) -> None:
    assert setup.twin.coupling.ride_height_m == pytest.approx(
        setup.legs.model.hip_height_m, abs=1e-4
    )


def test_hover_with_feet_clear_needs_the_thrust_of_the_whole_robot(setup) -> None:
    twin = Twin(setup, seed=0)
    assert twin.mass_kg == pytest.approx(setup.legs.model.robot_mass_kg, abs=1e-6)
    hip = [0.0, 0.0, setup.twin.coupling.ride_height_m + 0.25]
    thrust, load_z = [], []
    for i, rec in enumerate(_hold(twin, hip, 6000)):
        if i >= 5000:  # settled: the last second
            thrust.append(_rotor_thrust_n(twin))
            load_z.append(-rec.load_world_n[2])
    assert twin.ground_force_n() == 0.0
    weight = setup.legs.model.robot_mass_kg * G0_MPS2
    assert np.mean(thrust) == pytest.approx(weight, rel=0.01)
    # the tether carries the legs' and connector's weight: 1870 g - 1280 g
    legs_weight = (setup.legs.model.robot_mass_kg - setup.legs.model.quadrotor_mass_kg) * G0_MPS2
    assert np.mean(load_z) == pytest.approx(legs_weight, rel=0.01)


def test_with_feet_down_the_ground_carries_a_share_and_height_holds(setup) -> None:
    """The controller asks for the hip 1 cm below the ride height: the legs, stiff servos on
    the ground, hold it at the ride height and take a share of the weight, which the thrust
    gives up; thrust and ground together carry the robot."""
    twin = Twin(setup, seed=0)
    ride = setup.twin.coupling.ride_height_m
    thrust, ground, z, contacts = [], [], [], []
    for i, rec in enumerate(_hold(twin, [0.0, 0.0, ride - 0.01], 6000)):
        if i >= 5000:
            thrust.append(_rotor_thrust_n(twin))
            ground.append(twin.ground_force_n())
            z.append(rec.hip_pos_m[2])
            contacts.append(twin.legs.legs.foot_contacts().any())
    weight = twin.weight_n()
    # down most of the time: the point feet on stiff servos chatter, taking a few N each touch
    assert np.mean(contacts) > 0.5
    assert np.mean(ground) / weight > 0.01
    assert np.mean(thrust) + np.mean(ground) == pytest.approx(weight, rel=0.01)
    assert abs(np.mean(z) - ride) < 0.001
    assert np.ptp(z) < 0.001


def test_a_held_pose_neither_drifts_nor_gains_energy_over_a_minute(setup) -> None:
    twin = Twin(setup, seed=0)
    hip = np.array([0.0, 0.0, setup.twin.coupling.ride_height_m + 0.25])
    legs = twin.legs.legs
    positions, joint_speed = [], []
    for i, rec in enumerate(_hold(twin, hip, 60_000)):
        if i >= 20_000 and i % 100 == 0:  # the last 40 s: the legs' weight trimmed out
            positions.append(rec.hip_pos_m.copy())
            joint_speed.append(np.abs(legs.joint_velocities()).max())
    positions = np.array(positions)
    assert np.abs(positions - hip).max() < 0.003  # held to 3 mm
    assert np.ptp(positions, axis=0).max() < 0.002  # and no drift beyond 2 mm
    assert max(joint_speed) < 1e-3  # rad/s: the legs are at rest and stay there
    kinetic_j = 0.5 * twin.mass_kg * np.linalg.norm(twin.legs.base_velocity()) ** 2
    assert kinetic_j < 1e-6


def test_both_engines_integrate_the_same_airframe_motion_each_step(setup) -> None:
    """The load MuJoCo computes for a step is the one JSBSim integrates over it: the airframe
    accelerates alike in both, walking included (feet striking the ground)."""
    twin = Twin(setup, seed=0)
    ref = reference(setup.scenario, setup.twin.coupling.ride_height_m, twin.dt_s)
    m, d = twin.legs.model, twin.legs.data
    af = twin.legs._airframe
    worst = 0.0
    for k in range(6000):  # take-off and the first three seconds of walking
        v0 = ned_to_world(twin.quad.fast_readings()[3:6])
        twin.step(ref.position_m[k], ref.velocity_mps[k], ref.yaw_rad[k], stand=ref.stand[k])
        a_jsbsim = (ned_to_world(twin.quad.fast_readings()[3:6]) - v0) / twin.dt_s
        a_mujoco = (twin.legs._cfrc[3:] + d.xfrc_applied[af, :3]) / m.body_mass[af]
        a_mujoco = a_mujoco + m.opt.gravity
        worst = max(worst, float(np.linalg.norm(a_jsbsim - a_mujoco)))
    # against ~50 m/s^2 at a foot strike when JSBSim took the load a step late
    assert worst < 0.5


def test_a_limp_leg_swings_back_when_the_body_accelerates_forward(setup) -> None:
    """The trap of a mocap base: legs hung from it never feel the body accelerate.  Here the base
    is a real body: with its hip servo limp, the left leg hangs back while the body speeds up
    (by about atan(a/g) in the world), while the right leg, held, goes with the body."""
    twin = Twin(setup, seed=0)
    m = twin.legs.model
    hip_l = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "hip_L")
    m.actuator_gainprm[hip_l, 0] = 0.0  # position servo: force = kp (ctrl - q) - kv qdot
    m.actuator_biasprm[hip_l, 1:3] = 0.0
    d = twin.legs.data
    foot_l = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "foot_L")
    base = twin.legs._base

    def leg_angle_world_rad() -> float:
        """The left leg's hip-to-foot line from the vertical, positive forward (world x)."""
        dx, _, dz = d.site_xpos[foot_l] - d.xpos[base]
        return math.atan2(dx, -dz)

    z = setup.twin.coupling.ride_height_m + 0.3
    for _ in _hold(twin, [0.0, 0.0, z], 3000):  # the limp leg settles, hanging
        pass
    hanging = leg_angle_world_rad()
    accel = 1.5  # m/s^2 forward: a ramp of the reference speed, the controller tilts to follow
    angles, x, v = [], 0.0, 0.0
    for _ in range(1000):
        v += accel * twin.dt_s
        x += v * twin.dt_s
        twin.step(np.array([x, 0.0, z]), np.array([v, 0.0, 0.0]), 0.0, stand=True)
        angles.append(leg_angle_world_rad())
    body_accel = np.mean(
        [twin.legs.base_velocity()[0] / (1000 * twin.dt_s)]
    )  # the body's mean acceleration over the ramp
    assert body_accel > 0.5
    swing = min(angles) - hanging
    expected = -math.atan(body_accel / G0_MPS2)
    assert swing < 0.5 * expected  # back by at least half the pendulum's quasi-static angle


def test_halving_the_coupling_step_changes_the_trajectory_little(setup) -> None:
    """A take-off from standing, a climb of 0.2 m and a speed-up to 0.5 m/s with the legs clear
    of the ground, at the default 1 kHz and at 2 kHz: the hip paths agree to within 2 mm."""
    scen = Scenario(
        name="step-test",
        description="take off, climb, speed up",
        accel_mps2=0.5,
        climb_mps=0.1,
        settle_s=0.0,
        segments=[
            Segment(name="climb", duration_s=3.0, speed_mps=0.0, height_offset_m=0.2, legs="stand"),
            Segment(name="go", duration_s=3.0, speed_mps=0.5, height_offset_m=0.2, legs="stand"),
        ],
    )
    paths = {}
    for rate in (1000, 2000):
        s = with_physics_rate(setup, rate)
        twin = Twin(s, seed=0)
        ref = reference(scen, s.twin.coupling.ride_height_m, twin.dt_s)
        every = rate // 100
        path = []
        for k in range(ref.n):
            rec = twin.step(ref.position_m[k], ref.velocity_mps[k], ref.yaw_rad[k], stand=True)
            if k % every == 0:
                path.append(rec.hip_pos_m.copy())
        paths[rate] = np.array(path)
    diff = np.linalg.norm(paths[1000] - paths[2000], axis=1)
    assert paths[1000][-1, 2] > setup.twin.coupling.ride_height_m + 0.15  # it did climb
    assert paths[1000][-1, 0] > 0.8  # and fly on: 2 s at 0.5 m/s after a 1 s ramp
    assert diff.max() < 0.002


def test_world_and_ned_agree_on_the_setpoint(setup) -> None:
    twin = Twin(setup, seed=0)
    hip = np.array([1.0, -2.0, 0.6])
    n, e, dn = twin.world_to_setpoint_ned(hip)
    back = ned_to_world((n, e, dn))
    assert back[0] == pytest.approx(1.0) and back[1] == pytest.approx(-2.0)
    # the CG stands the lever above the hip
    assert -dn + twin.h0_m == pytest.approx(0.6 + twin.lever_m)
    assert world_to_ned(back)[2] == pytest.approx(dn)
