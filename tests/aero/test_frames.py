"""Frame helpers: NED/FRD <-> the twin's z-up world/FLU, Euler <-> quaternion, round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aero import frames as F

RNG = np.random.default_rng(3)
VECTORS = RNG.normal(size=(20, 3))
ANGLES = [(0.1, -0.2, 0.3), (-1.0, 0.5, 3.0), (0.0, 0.0, -2.5), (1.2, -1.3, 0.7)]


@pytest.mark.parametrize("v", VECTORS)
def test_vector_round_trips(v: np.ndarray) -> None:
    np.testing.assert_allclose(F.world_to_ned(F.ned_to_world(v)), v)
    np.testing.assert_allclose(F.flu_to_frd(F.frd_to_flu(v)), v)


def test_world_axes() -> None:
    # north is the twin's x (forward), east is -y (y points left = west), down is -z
    np.testing.assert_allclose(F.ned_to_world([1, 0, 0]), [1, 0, 0])
    np.testing.assert_allclose(F.ned_to_world([0, 1, 0]), [0, -1, 0])
    np.testing.assert_allclose(F.ned_to_world([0, 0, 1]), [0, 0, -1])


@pytest.mark.parametrize("rpy", ANGLES)
def test_euler_quat_round_trip(rpy: tuple[float, float, float]) -> None:
    q = F.euler_to_quat(*rpy)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12)
    np.testing.assert_allclose(F.quat_to_euler(q), rpy, atol=1e-12)


@pytest.mark.parametrize("rpy", ANGLES)
def test_attitude_conversion_agrees_with_vector_conversion(rpy: tuple[float, float, float]) -> None:
    """Rotating a body vector then converting it equals converting both, then rotating."""
    q_ned = F.euler_to_quat(*rpy)
    q_world = F.quat_ned_to_world(q_ned)
    np.testing.assert_allclose(F.quat_world_to_ned(q_world), q_ned)
    for v_frd in VECTORS[:5]:
        via_ned = F.ned_to_world(F.rotate(q_ned, v_frd))
        via_world = F.rotate(q_world, F.frd_to_flu(v_frd))
        np.testing.assert_allclose(via_ned, via_world, atol=1e-12)


def test_rotation_matches_quaternion_product() -> None:
    q = F.euler_to_quat(0.3, -0.4, 1.1)
    v = np.array([0.2, -1.0, 0.5])
    qv = F.quat_mul(F.quat_mul(q, (0.0, *v)), F.quat_conj(q))
    np.testing.assert_allclose(qv[1:], F.rotate(q, v), atol=1e-12)


def test_yaw_is_about_down() -> None:
    # a 90 degree yaw turns the nose (body x) from north to east
    q = F.euler_to_quat(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(F.rotate(q, [1, 0, 0]), [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize("v", VECTORS[:5])
def test_structural_round_trip(v: np.ndarray) -> None:
    np.testing.assert_allclose(F.structural_to_frd(F.frd_to_structural(v)), v)
    # JSBSim's structural frame: x aft, y right, z up
    np.testing.assert_allclose(F.frd_to_structural([1, 2, 3]), [-1, 2, -3])


def test_motive_round_trips() -> None:
    np.testing.assert_allclose(F.world_to_motive(F.motive_to_world(VECTORS)), VECTORS)
    np.testing.assert_allclose(F.motive_to_world(F.world_to_motive(VECTORS[0])), VECTORS[0])
    for rpy in ANGLES:
        q = F.euler_to_quat(*rpy)
        np.testing.assert_allclose(F.quat_world_to_motive(F.quat_motive_to_world(q)), q)
    # Motive is y up, its x forward: the twin's (x, y, z) = (x, -z, y)
    np.testing.assert_allclose(F.motive_to_world([1, 2, 3]), [1, -3, 2])


@pytest.mark.parametrize("rpy", ANGLES)
def test_motive_attitude_agrees_with_vector_conversion(rpy: tuple[float, float, float]) -> None:
    q_motive = F.euler_to_quat(*rpy)  # any attitude of a rigid body in Motive's frame
    q_world = F.quat_motive_to_world(q_motive)
    for v in VECTORS[:5]:
        np.testing.assert_allclose(
            F.rotate(q_world, F.motive_to_world(v)), F.motive_to_world(F.rotate(q_motive, v))
        )
    # a turn about Motive's up (y) is a yaw of the same angle in the world
    a = 0.7
    q = F.quat_motive_to_world((math.cos(a / 2), 0.0, math.sin(a / 2), 0.0))
    assert F.quat_yaw(*q) == pytest.approx(a)


def test_local_ned_round_trip_and_scale() -> None:
    o = F.LocalNed(math.radians(47.0), math.radians(8.0), 400.0)
    ned = (12.5, -7.0, 3.0)
    np.testing.assert_allclose(o.to_ned(*o.to_geodetic(*ned)), ned, atol=1e-9)
    # one arc-minute of latitude is about one nautical mile (1852 m) at mid-latitudes
    n, _, _ = o.to_ned(math.radians(47.0 + 1 / 60), math.radians(8.0), 400.0)
    assert n == pytest.approx(1852.0, rel=0.005)


# attitudes that reach every branch of Shepperd's method (trace > 0, and the largest diagonal
# entry in x, y or z)
SHEPPERD = [(0.1, -0.2, 0.3), (3.0, 0.1, 0.0), (3.0, 0.1, math.pi), (0.2, 0.3, math.pi)]


@pytest.mark.parametrize("rpy", SHEPPERD + ANGLES)
def test_quat_from_axes_round_trip(rpy: tuple[float, float, float]) -> None:
    q = F.euler_to_quat(*rpy)
    m = F.quat_to_rotmat(q)
    q2 = F.quat_from_axes(m[:, 0], m[:, 1], m[:, 2])
    sign = 1.0 if q2[0] * q[0] + np.dot(q2[1:], q[1:]) > 0 else -1.0
    np.testing.assert_allclose(np.multiply(sign, q2), q, atol=1e-12)


def test_shepperd_branches_are_all_reached() -> None:
    diag = [np.diag(F.quat_to_rotmat(F.euler_to_quat(*rpy))) for rpy in SHEPPERD]
    branches = {"trace" if d.sum() > 0 else "xyz"[int(np.argmax(d))] for d in diag}
    assert branches == {"trace", "x", "y", "z"}


@pytest.mark.parametrize("rpy", ANGLES)
def test_body_z_and_roll(rpy: tuple[float, float, float]) -> None:
    q = F.euler_to_quat(*rpy)
    np.testing.assert_allclose(F.quat_body_z(q), F.quat_to_rotmat(q)[:, 2], atol=1e-12)
    assert F.quat_roll(q) == pytest.approx(F.quat_to_euler(q)[0], abs=1e-12)


def test_the_plant_edge_helpers_agree_with_the_array_conversions() -> None:
    """The float helpers the plant's loop uses give what the array functions give."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        v = rng.normal(size=3)
        np.testing.assert_allclose(F.velocity_flu_to_frd(v), F.flu_to_frd(v), atol=0)
        w = rng.normal(size=6)
        got = F.wrench_frd_to_flu(w)
        np.testing.assert_allclose(got[:3], F.frd_to_flu(w[:3]), atol=0)
        np.testing.assert_allclose(got[3:], F.frd_to_flu(w[3:]), atol=0)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        assert F.quat_yaw(*q) == pytest.approx(F.quat_to_euler(q)[2], abs=1e-12)


@pytest.mark.parametrize("compiled", [False, True])
def test_readings_from_sensors_is_the_world_state_in_ned(compiled: bool) -> None:
    """A flight controller's readings from a z-up world state: the same as converting each part
    with the module's own functions (position and velocity world -> NED, attitude FLU->world ->
    FRD->NED -> Euler, rates FLU -> FRD), compiled or not."""
    fill = F.compiled_readings_from_sensors() if compiled else F.readings_from_sensors
    rng = np.random.default_rng(4)
    for _ in range(20):
        pos, vel, rates = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        # laid out with a gap, as in MuJoCo's sensordata
        s = np.concatenate([[9.0], pos, q, vel, [9.0, 9.0], rates])
        out = np.full(14, np.nan)
        fill(out, s, 1, 8, 4, 13)
        np.testing.assert_allclose(out[0:3], F.world_to_ned(pos), atol=1e-15)
        np.testing.assert_allclose(out[3:6], F.world_to_ned(vel), atol=1e-15)
        np.testing.assert_allclose(out[6:9], F.quat_to_euler(F.quat_world_to_ned(q)), atol=1e-12)
        np.testing.assert_allclose(out[9:12], F.flu_to_frd(rates), atol=1e-15)
        assert np.isnan(out[12:]).all()  # the battery's slots are the caller's


def test_the_vectorised_rotation_and_yaw_are_the_scalar_ones() -> None:
    rng = np.random.default_rng(5)
    q = rng.normal(size=(30, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(30, 3))
    got = F.rotate_many(q, v)
    for k in range(30):
        np.testing.assert_allclose(got[k], F.rotate(q[k], v[k]), atol=1e-14)
    np.testing.assert_allclose(F.yaw_many(q), [F.quat_yaw(*qk) for qk in q], atol=1e-14)


@pytest.mark.parametrize("ned", [(0.0, 0.0, 0.0), (12.5, -3.25, -1.5), (-250.0, 400.0, 20.0)])
def test_geodetic_round_trip_about_home(ned) -> None:
    home = (47.0, 8.0, 430.0)
    lat, lon, alt = F.ned_to_geodetic(*ned, home)
    assert F.geodetic_to_ned(lat, lon, alt, home) == pytest.approx(ned, abs=1e-9)


def test_geodetic_metres_per_degree() -> None:
    # WGS 84 at 47 deg N: 111.18 km per degree of latitude, 76.07 km per degree of longitude
    # (the meridian and prime-vertical radii of curvature)
    n, e, d = F.geodetic_to_ned(48.0, 9.0, 0.0, (47.0, 8.0, 10.0))
    assert n == pytest.approx(111_180, rel=1e-3) and d == 10.0
    n, e, _ = F.geodetic_to_ned(47.0, 8.001, 0.0, (47.0, 8.0, 0.0))
    assert e == pytest.approx(76.07, rel=1e-3)
