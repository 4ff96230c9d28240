"""The plant (``twin.cosim.Plant``) flown by the built-in autopilot: it agrees with an
independently built monolithic MuJoCo model of the same robot under the same rotor wrench, the
thrust carries the whole robot in hover, its state is one instant, and halving the step changes
the trajectory little."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable

import mujoco
import numpy as np
import pytest
from flights import PAPER_TWIN

from aero.controller import FlightController, Mode, Setpoint
from aero.frames import flu_to_frd, ned_to_world, quat_to_euler, quat_world_to_ned
from aero.quadrotor import G0_MPS2
from legs.model import JOINTS, mjcf
from twin.cosim.plant import Plant
from twin.settings import Setup, load_setup, with_physics_rate

HipPath = Callable[[float], tuple[np.ndarray, np.ndarray]]  # t -> hip (world), its velocity
Servos = Callable[[float], np.ndarray]  # t -> four servo targets (rad, legs.model.JOINTS)

_CLEAR_M = 0.25  # hip above the ride height: the feet well clear of the ground


@pytest.fixture(scope="module")
def setup() -> Setup:
    return load_setup(PAPER_TWIN)


def _autopilot(plant: Plant, setup: Setup) -> FlightController:
    """The autopilot as ``twin.robot`` builds it, armed on the standing robot."""
    vehicle = dataclasses.replace(
        plant.quad.params, mass_kg=plant.mass_kg, inertia_kgm2=plant.bolted_inertia_kgm2()
    )
    fc = FlightController(setup.aero.controller, vehicle, plant.dt_s)
    fc.arm(plant.readings())
    return fc


def _setpoint(plant: Plant, hip_m: np.ndarray, hip_vel_mps: np.ndarray) -> Setpoint:
    """Hold the hip at ``hip_m`` (world), level: the CG stands the lever above it."""
    x, y, z = hip_m
    vx, vy, vz = hip_vel_mps
    return Setpoint(
        mode=Mode.POSITION,
        position_ned_m=(float(x), float(-y), float(-(z + plant.lever_m))),
        velocity_ned_mps=(float(vx), float(-vy), float(-vz)),
    )


def _fly(plant: Plant, fc: FlightController, steps: int, hip: HipPath, servos: Servos):
    """Closed loop; yields (step, servo targets, state) after each plant step."""
    for k in range(steps):
        t = k * plant.dt_s
        targets = servos(t)
        duties = fc.update(plant.readings(), _setpoint(plant, *hip(t)))
        yield k, targets, plant.step(duties, targets)


def _ramp(t: float, t0: float, duration_s: float) -> float:
    return min(max((t - t0) / duration_s, 0.0), 1.0)


# --- a. the monolithic reference --------------------------------------------------------------
def _reference_model(setup: Setup, plant: Plant) -> mujoco.MjModel:
    """The same robot as one MuJoCo model, built here from the legs' MJCF text: the paper's
    slide joint becomes a free joint and the airframe a jointless body on the base with the
    plant's airframe mass, inertia and CG (no scene code shared with the plant)."""
    xml = mjcf(setup.legs)
    xml, n = re.subn(r'<joint name="base_x"[^>]*/>', '<freejoint name="base_free"/>', xml)
    assert n == 1
    a = plant.airframe
    pos = " ".join(repr(float(v)) for v in a.cg_flu_m)
    inertia = " ".join(repr(float(v)) for v in a.inertia_kgm2)
    airframe = (
        f'<body name="airframe"><inertial pos="{pos}" mass="{a.mass_kg!r}"'
        f' diaginertia="{inertia}"/></body>'
    )
    xml, n = re.subn(r'(<body name="base"[^>]*>)', lambda m: m.group(1) + airframe, xml)
    assert n == 1
    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.gravity[:] = (0.0, 0.0, -G0_MPS2)  # the world the twin's robot is in
    return model


def _replay(model: mujoco.MjModel, setup: Setup, wrench_flu: np.ndarray, servos: np.ndarray):
    """Open loop in the reference: the recorded wrench (body FLU at the airframe CG) rotated
    with the reference's own attitude each step, the recorded servo targets.  Returns the
    airframe CG's positions and attitudes at the start of each step."""
    data = mujoco.MjData(model)
    free = model.joint("base_free")
    q0 = int(free.qposadr[0])
    data.qpos[q0 : q0 + 3] = (0.0, 0.0, setup.twin.coupling.ride_height_m)
    data.qpos[q0 + 3 : q0 + 7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_forward(model, data)
    body = model.body("airframe").id
    servo_ids = [model.actuator(j).id for j in JOINTS]
    n = len(wrench_flu)
    pos, quat = np.zeros((n, 3)), np.zeros((n, 4))
    for k in range(n):
        mujoco.mj_step1(model, data)  # positions and velocities at t
        pos[k] = data.xipos[body]
        quat[k] = data.xquat[body]
        rot = data.xmat[body].reshape(3, 3)
        data.xfrc_applied[body, :3] = rot @ wrench_flu[k, :3]
        data.xfrc_applied[body, 3:] = rot @ wrench_flu[k, 3:]
        data.ctrl[servo_ids] = servos[k]
        mujoco.mj_step2(model, data)
    return pos, quat


def _angle_between_rad(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Rotation angle of qa^-1 qb, per row, from its vector part (exact near zero, where the
    arccos of the scalar part loses half the digits)."""
    aw, av = qa[:, :1], qa[:, 1:]
    bw, bv = qb[:, :1], qb[:, 1:]
    vec = aw * bv - bw * av - np.cross(av, bv)
    return 2.0 * np.arcsin(np.minimum(np.linalg.norm(vec, axis=1), 1.0))


def _feet_clear_flight(ride: float) -> tuple[HipPath, Servos]:
    """Take off to the hip 0.25 m above the ride height (2 s), climb 0.2 m (1 s), accelerate
    forward at 1 m/s^2 (1.5 s), the knees and hips swinging a little all along."""

    def hip(t: float):
        z = ride + _CLEAR_M + 0.2 * _ramp(t, 2.0, 1.0)
        vz = 0.2 if 2.0 < t < 3.0 else 0.0
        tx = max(t - 3.5, 0.0)
        return np.array([0.5 * tx * tx, 0.0, z]), np.array([tx, 0.0, vz])

    def servos(t: float) -> np.ndarray:
        w = 2.0 * math.pi
        return np.array(
            [
                0.1 * math.sin(w * t),
                0.2 * math.sin(3 * t),
                -0.1 * math.sin(w * t),
                0.2 * math.sin(2.5 * t),
            ]
        )

    return hip, servos


def _one_foot_down_flight(ride: float) -> tuple[HipPath, Servos]:
    """The hip held 3 cm below the ride height, the left leg folded up (hip back, knee
    forward, over 0.5 s): the right foot on the ground, the left clear."""
    lift = np.array([-0.4, 0.8, 0.0, 0.0])

    def hip(t: float):
        return np.array([0.0, 0.0, ride - 0.03]), np.zeros(3)

    def servos(t: float) -> np.ndarray:
        return lift * _ramp(t, 0.0, 0.5)

    return hip, servos


@pytest.mark.parametrize(
    ("flight", "pos_tol_m", "att_tol_rad"),
    [
        # measured: 1.1e-12 m, 6e-14 rad over 5 s: rounding (the plant's site motors and the
        # reference's xfrc_applied sum the same forces in another order)
        (_feet_clear_flight, 1e-9, 1e-9),
        # measured: 1.2e-8 m, 2e-8 rad: the right foot chatters on the ground (46 % of the
        # steps in contact) and each impact amplifies the rounding, ~x8 per 0.5 s; 5 s stays
        # far below a micrometre
        (_one_foot_down_flight, 1e-6, 1e-6),
    ],
    ids=["feet-clear", "one-foot-down"],
)
def test_the_plant_agrees_with_a_monolithic_mujoco_model_under_the_same_wrench(
    setup, flight, pos_tol_m, att_tol_rad
) -> None:
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    fc = _autopilot(plant, setup)
    steps = round(5.0 / plant.dt_s)
    hip, servos = flight(setup.twin.coupling.ride_height_m)
    wrench, targets = np.zeros((steps, 6)), np.zeros((steps, 4))
    pos, quat, touch = np.zeros((steps, 3)), np.zeros((steps, 4)), np.zeros((steps, 2))
    for k, u, state in _fly(plant, fc, steps, hip, servos):
        wrench[k], targets[k] = state.airframe_wrench_flu, u
        pos[k], quat[k], touch[k] = state.position_m, state.quat, state.foot_forces_n
    ref_pos, ref_quat = _replay(_reference_model(setup, plant), setup, wrench, targets)
    # the flights do what they say
    thrust = wrench[:, 2]
    assert thrust.max() > 0.9 * plant.weight_n()
    late = slice(steps // 5, None)  # after the first second
    if flight is _feet_clear_flight:
        assert not touch[late].any()
        assert pos[-1, 2] > setup.twin.coupling.ride_height_m + 0.4
        assert pos[-1, 0] > 0.5
    else:
        assert not touch[late, 0].any()
        assert (touch[late, 1] > 0).mean() > 0.3
    assert np.linalg.norm(ref_pos - pos, axis=1).max() < pos_tol_m
    assert _angle_between_rad(ref_quat, quat).max() < att_tol_rad


# --- b. hover: the thrust carries the robot, the tether the legs ------------------------------
def test_hover_with_the_feet_clear_needs_the_thrust_of_the_whole_robot(setup) -> None:
    """Measured over the last second of 6 s: thrust and tether load equal the robot's weight
    and the legs' and connector's weight (1870 g - 1280 g)."""
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    fc = _autopilot(plant, setup)
    hip_m = np.array([0.0, 0.0, setup.twin.coupling.ride_height_m + _CLEAR_M])
    steps = round(6.0 / plant.dt_s)
    last = steps - round(1.0 / plant.dt_s)
    thrust, tether, touch = [], [], []
    path = (lambda t: (hip_m, np.zeros(3)), lambda t: np.zeros(4))
    for k, _, state in _fly(plant, fc, steps, *path):
        if k >= last:
            thrust.append(state.airframe_wrench_flu[2])
            tether.append(state.tether_force_flu_n[2])
            touch.append(state.foot_contacts.any())
    assert not any(touch)
    assert np.mean(thrust) == pytest.approx(plant.weight_n(), rel=0.01)
    legs_weight_n = (plant.mass_kg - plant.airframe_mass_kg) * G0_MPS2
    assert np.mean(tether) == pytest.approx(-legs_weight_n, rel=0.01)


# --- c. the state is one instant ---------------------------------------------------------------
def test_the_state_is_the_instant_the_readings_reported(setup) -> None:
    """Every step of a take-off: the state :meth:`Plant.step` returns is the one that
    :meth:`Plant.readings` reported before it (NED -> world, FRD -> FLU), and time counts from
    zero in whole steps."""
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    fc = _autopilot(plant, setup)
    ride = setup.twin.coupling.ride_height_m
    sp = _setpoint(plant, np.array([0.3, 0.1, ride + _CLEAR_M]), np.zeros(3))
    for k in range(1500):
        r = plant.readings().copy()
        state = plant.step(fc.update(r, sp), np.zeros(4))
        assert state.time_us == k * plant.dt_us
        np.testing.assert_allclose(state.position_m, ned_to_world(r[0:3]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(state.velocity_mps, ned_to_world(r[3:6]), rtol=0, atol=1e-12)
        euler = quat_to_euler(quat_world_to_ned(state.quat))
        np.testing.assert_allclose(euler, r[6:9], rtol=0, atol=1e-12)
        np.testing.assert_allclose(flu_to_frd(state.rates_flu_radps), r[9:12], rtol=0, atol=1e-12)
    assert np.linalg.norm(state.velocity_mps) > 0.1  # it was moving


def _settled_hover(setup: Setup):
    """The plant after 6 s of hover, the feet clear."""
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    fc = _autopilot(plant, setup)
    hip_m = np.array([0.0, 0.0, setup.twin.coupling.ride_height_m + _CLEAR_M])
    path = (lambda t: (hip_m, np.zeros(3)), lambda t: np.zeros(4))
    state = None
    for _, _, state in _fly(plant, fc, round(6.0 / plant.dt_s), *path):  # noqa: B007
        pass
    return plant, state


def test_the_imu_reads_plus_g_up_when_the_robot_is_at_rest(setup) -> None:
    """At rest the accelerometer reads the push that holds the body, +g along body z up.  On
    the ground the robot is never at rest: on its two point feet side by side it tips over
    within 2 s with the rotors off, so rest here is a settled hover, feet clear (the specific
    force is then g rotated into the slightly tilted body, plus what is left of the sway's
    acceleration).  Measured against the plant's g: 1e-4 m/s^2 along body z, 1.2e-3 m/s^2
    along x (the sway)."""
    plant, state = _settled_hover(setup)
    assert np.linalg.norm(state.velocity_mps) < 5e-3  # a slow sway of a few mm/s is left
    g_mps2 = float(np.linalg.norm(plant.model.opt.gravity))
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, state.quat)
    g_body_up = rot.reshape(3, 3).T @ np.array([0.0, 0.0, g_mps2])
    assert abs(state.specific_force_flu_mps2[2] - g_body_up[2]) < 1e-3
    assert np.abs(state.specific_force_flu_mps2 - g_body_up).max() < 3e-3
    assert state.specific_force_flu_mps2[2] == pytest.approx(G0_MPS2, rel=1e-3)


def test_the_plant_pulls_with_standard_gravity(setup) -> None:
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    np.testing.assert_allclose(plant.model.opt.gravity, (0.0, 0.0, -G0_MPS2), rtol=0, atol=1e-12)


def test_the_acceleration_is_the_cg_s_acceleration(setup) -> None:
    """The CG's acceleration, world: zero in a settled hover."""
    _, state = _settled_hover(setup)
    assert np.abs(state.acceleration_mps2).max() < 1e-2


# --- d. halving the step ----------------------------------------------------------------------
def _take_off_climb_speed_up(setup: Setup) -> np.ndarray:
    """From standing: climb 0.2 m at 0.1 m/s (hip from the ride height), hold, then from 3 s
    speed up at 0.5 m/s^2 to 0.5 m/s and fly on to 6 s, the legs standing; the hip's path at
    100 Hz."""
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    fc = _autopilot(plant, setup)
    ride = setup.twin.coupling.ride_height_m

    def hip(t: float):
        z, vz = ride + 0.1 * min(t, 2.0), (0.1 if t < 2.0 else 0.0)
        tx = max(t - 3.0, 0.0)
        ta = min(tx, 1.0)  # accelerating for 1 s
        x = 0.25 * ta * ta + 0.5 * (tx - ta)
        return np.array([x, 0.0, z]), np.array([0.5 * ta, 0.0, vz])

    every = round(0.01 / plant.dt_s)
    path = []
    for k, _, state in _fly(plant, fc, round(6.0 / plant.dt_s), hip, lambda t: np.zeros(4)):
        if k % every == 0:
            path.append(state.hip_position_m.copy())
    return np.array(path)


def test_halving_the_step_changes_the_trajectory_little(setup) -> None:
    """1 kHz against 2 kHz (both engines, autopilot included): the hip paths agree to within
    2 mm.  Measured: 0.47 mm at most, 0.77 s into the take-off."""
    ride = setup.twin.coupling.ride_height_m
    p1 = _take_off_climb_speed_up(setup)
    p2 = _take_off_climb_speed_up(with_physics_rate(setup, 2000))
    assert p1[-1, 2] > ride + 0.15  # it climbed
    assert p1[-1, 0] > 0.8  # and flew on: 2 s at 0.5 m/s after a 1 s ramp
    assert np.linalg.norm(p1 - p2, axis=1).max() < 0.002


def test_the_ground_rig_holds_the_disarmed_robot_where_it_stands(setup) -> None:
    """A biped on two point feet falls over with its rotors off; the rig (a lab's stand) holds
    the airframe until it is let go."""
    off, zero = np.zeros(4), np.zeros(4)
    plant = Plant(setup.aero, setup.legs, setup.twin.coupling)
    for _ in range(1000):
        state = plant.step(off, zero)
    fallen = abs(quat_to_euler(state.quat)[1])
    plant.reset()
    plant.hold(True)
    start = state_hip = None
    for _ in range(3000):
        state = plant.step(off, zero)
        if start is None:
            start = state.hip_position_m.copy()
        state_hip = state.hip_position_m
    assert fallen > math.radians(20)  # it falls unheld
    assert plant.held and np.all(state.foot_contacts)
    assert np.abs(state_hip - start).max() < 1e-3
    assert abs(quat_to_euler(state.quat)[1]) < math.radians(0.1)
    plant.hold(False)
    for _ in range(1000):
        state = plant.step(off, zero)
    assert not plant.held and abs(quat_to_euler(state.quat)[1]) > math.radians(20)
