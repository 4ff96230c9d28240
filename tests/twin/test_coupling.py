"""The robot in the twin (plant, autopilot, legs): it stands still on its feet, the thrust and the
ground carry it together, a held pose does not drift, the legs feel the body accelerate.  The
plant's own checks (JSBSim's forces, a monolithic MuJoCo reference, the step) are in
test_plant.py."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from flights import PAPER_TWIN

from aero.frames import world_to_ned
from aero.quadrotor import G0_MPS2
from twin.robot import Robot
from twin.settings import load_setup


@pytest.fixture(scope="module")
def setup():
    return load_setup(PAPER_TWIN)


def _hold(twin: Robot, hip_m, steps: int, *, vel=(0.0, 0.0, 0.0), stand: bool = False):
    """Hold the hip at ``hip_m`` (world), the legs in the zero posture; yield each state.
    ``stand``: the legs stand on the ground (the autopilot is told, as in a scenario's stand
    segment); otherwise they are held in the air (a walking segment's autopilot)."""
    hip_m, vel = np.asarray(hip_m, dtype=float), np.asarray(vel, dtype=float)
    sp = twin.sp
    sp.position_ned_m = twin.setpoint_ned(hip_m)
    sp.velocity_ned_mps = tuple(float(v) for v in world_to_ned(vel))
    sp.yaw_rad = 0.0
    zero = twin.onboard.zero_pose
    for _ in range(steps):
        yield twin.step_setpoint(sp, stand=stand, servos=zero)


def test_ride_height_is_where_the_nominal_legs_reach_the_ground(setup) -> None:
    assert setup.twin.coupling.ride_height_m == pytest.approx(
        setup.legs.model.hip_height_m, abs=1e-4
    )


def test_a_standing_robot_keeps_both_feet_down_with_a_steady_ground_force(setup) -> None:
    """Issue 8: zero posture, the hip commanded 3 mm below the ride height: after 2 s both
    feet stay down all of the next 10 s and the ground force is steady.  Measured at 1 and
    2 kHz: down 100 %, ground force 0.12 N, std 0.034 N."""
    twin = Robot(setup, seed=0)
    hip = [0.0, 0.0, setup.twin.coupling.ride_height_m - 0.003]
    steps_s = round(1.0 / twin.dt_s)
    down, ground = [], []
    for i, state in enumerate(_hold(twin, hip, 12 * steps_s, stand=True)):
        if i >= 2 * steps_s:
            down.append(bool(state.foot_contacts.all()))
            ground.append(float(state.foot_forces_n.sum()))
    assert all(down)
    assert np.std(ground) < 0.2
    assert np.mean(ground) > 0.0


def test_standing_the_thrust_and_the_ground_carry_the_robot(setup) -> None:
    """Standing 1 cm below the ride height: the legs, stiff servos on the ground, hold the hip
    at the ride height and take a share of the weight, which the thrust gives up."""
    twin = Robot(setup, seed=0)
    ride = setup.twin.coupling.ride_height_m
    thrust, ground, z = [], [], []
    for i, state in enumerate(_hold(twin, [0.0, 0.0, ride - 0.01], 8000, stand=True)):
        if i >= 7000:
            thrust.append(float(state.airframe_wrench_flu[2]))
            ground.append(float(state.foot_forces_n.sum()))
            z.append(float(state.hip_position_m[2]))
    weight = twin.weight_n()
    assert np.mean(ground) > 0.0
    assert np.mean(thrust) + np.mean(ground) == pytest.approx(weight, rel=0.01)
    assert abs(np.mean(z) - ride) < 0.001
    assert np.ptp(z) < 0.001


def test_a_held_pose_neither_drifts_nor_gains_energy_over_a_minute(setup) -> None:
    twin = Robot(setup, seed=0)
    hip = np.array([0.0, 0.0, setup.twin.coupling.ride_height_m + 0.25])
    positions, joint_speed = [], []
    for i, state in enumerate(_hold(twin, hip, 60_000)):
        if i >= 20_000 and i % 100 == 0:  # the last 40 s: the legs' weight trimmed out
            positions.append(state.hip_position_m.copy())
            joint_speed.append(np.abs(state.joint_velocities_radps).max())
    positions = np.array(positions)
    assert np.abs(positions - hip).max() < 0.003  # held to 3 mm
    assert np.ptp(positions, axis=0).max() < 0.002  # and no drift beyond 2 mm
    assert max(joint_speed) < 1e-3  # rad/s: the legs are at rest and stay there
    kinetic_j = 0.5 * twin.mass_kg * np.linalg.norm(state.velocity_mps) ** 2
    assert kinetic_j < 1e-6


def test_a_limp_leg_swings_back_when_the_body_accelerates_forward(setup) -> None:
    """Legs hung from a body that cannot be pushed never feel it accelerate.  Here the body is
    the plant's: with its hip servo limp, the left leg hangs back while the body speeds up (by
    about atan(a/g) in the world), while the right leg, held, goes with the body."""
    twin = Robot(setup, seed=0)
    m, d = twin.plant.model, twin.plant.data
    hip_l = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "hip_L")
    m.actuator_gainprm[hip_l, 0] = 0.0  # position servo: force = kp (ctrl - q) - kv qdot
    m.actuator_biasprm[hip_l, 1:3] = 0.0
    foot_l = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "foot_L")
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "base")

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
    sp = twin.sp
    for _ in range(1000):
        v += accel * twin.dt_s
        x += v * twin.dt_s
        sp.position_ned_m = twin.setpoint_ned(np.array([x, 0.0, z]))
        sp.velocity_ned_mps = (v, 0.0, 0.0)
        state = twin.step_setpoint(sp, stand=False, servos=twin.onboard.zero_pose)
        angles.append(leg_angle_world_rad())
    body_accel = state.velocity_mps[0] / (1000 * twin.dt_s)  # the mean over the ramp
    assert body_accel > 0.5
    swing = min(angles) - hanging
    expected = -math.atan(body_accel / G0_MPS2)
    assert swing < 0.5 * expected  # back by at least half the pendulum's quasi-static angle


def test_world_and_ned_agree_on_the_setpoint(setup) -> None:
    twin = Robot(setup, seed=0)
    hip = np.array([1.0, -2.0, 0.6])
    sp = twin.setpoint_ned(hip)
    np.testing.assert_allclose(twin.hip_from_setpoint_ned(sp), hip, atol=1e-12)
    # NED's origin is the world's, on the ground; the CG stands the lever above the hip
    assert -sp[2] == pytest.approx(0.6 + twin.lever_m)
    assert sp[1] == pytest.approx(2.0)
