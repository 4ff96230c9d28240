"""Gait metrics on synthetic recordings with known answers."""

import numpy as np
import pytest

from legs.metrics import (
    contact_runs,
    gait_metrics,
    similarity_stride_m,
    stride_vs_similarity,
    swing_heights_m,
)

DT = 0.001


def test_contact_runs():
    c = np.array([0, 1, 1, 0, 0, 1, 1, 1], dtype=bool)
    assert contact_runs(c) == [(1, 3), (5, 8)]
    assert contact_runs(np.zeros(4, dtype=bool)) == []


def _walk(n_cycles=4, stance=400, swing=200, stride=0.3, slip_mps=0.01, spike=1.0):
    """Two feet alternating: each stance slides forward at slip_mps, with a speed spike of
    ``spike`` m/s in its first and last 5 ms (touchdown and lift-off)."""
    period = stance + swing
    n = n_cycles * period
    contact = np.zeros((n, 2), dtype=bool)
    vel = np.zeros((n, 2, 3))
    pos = np.zeros((n, 2, 3))
    for f, offset in enumerate((0, period // 2)):
        x = 0.0
        for i in range(n):
            ph = (i + offset) % period
            if ph < stance:
                contact[i, f] = True
                vel[i, f, 0] = spike if (ph < 5 or ph >= stance - 5) else slip_mps
            else:
                vel[i, f, 0] = stride / (swing * DT)
            x += vel[i, f, 0] * DT
            pos[i, f, 0] = x
    return contact, pos, vel


def test_known_walk():
    contact, pos, vel = _walk()
    m = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    assert m["stance_foot_speed_median_mps"] == pytest.approx(0.01)
    assert m["midstance_foot_speed_mean_mps"] == pytest.approx(0.01)
    # plain mean carries the touchdown and lift-off spikes: 10 of 400 samples at 1 m/s
    assert m["stance_foot_speed_mean_mps"] == pytest.approx((390 * 0.01 + 10 * 1.0) / 400)
    assert m["duty_factor"] == pytest.approx(400 / 600)
    assert m["duty_left"] == m["duty_right"] == pytest.approx(400 / 600)
    assert m["airborne_frac"] == pytest.approx(0.0)
    # a one-legged gait: the left foot held up
    hop = gait_metrics(contact & [False, True], pos, vel, DT, midstance_trim_s=0.025)
    assert (hop["duty_left"], hop["duty_right"]) == (0.0, pytest.approx(400 / 600))
    # the stride covers the swing advance plus the stance slip
    assert m["stride_m"] == pytest.approx(0.3 + (390 * 0.01 + 10 * 1.0) * DT, rel=0.01)
    assert m["stride_left_m"] == pytest.approx(m["stride_m"], rel=0.01)
    assert m["stride_right_m"] == pytest.approx(m["stride_m"], rel=0.01)
    assert m["stride_std_m"] < 0.01  # a regular walk
    assert m["slip_per_step_m"] == pytest.approx((390 * 0.01 + 10 * 1.0) * DT, rel=0.01)
    assert m["cadence_hz"] == pytest.approx(2 / 0.6, rel=0.15)


def test_a_limp_shows_in_the_per_foot_strides():
    contact, pos, vel = _walk()
    pos[:, 1, 0] *= 0.5  # the right foot covers half the ground
    m = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    assert m["stride_right_m"] == pytest.approx(0.5 * m["stride_left_m"], rel=0.01)
    assert m["stride_std_m"] > 0.05


def test_bounces_are_not_steps():
    contact, pos, vel = _walk()
    contact[:, 1] = False
    contact[100:110, 1] = True  # a 10 ms touch-and-go
    m = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    right_only = gait_metrics(contact[:, [1, 1]], pos, vel, DT, midstance_trim_s=0.025)
    assert right_only["steps"] == 0
    assert m["airborne_frac"] > 0


def test_empty_recording_gives_nan_not_an_error():
    z = np.zeros((10, 2), dtype=bool)
    m = gait_metrics(z, np.zeros((10, 2, 3)), np.zeros((10, 2, 3)), DT, midstance_trim_s=0.025)
    assert np.isnan(m["stance_foot_speed_mean_mps"]) and m["airborne_frac"] == 1.0


def _planted_step(heading_rad: float):
    """The hip walks at 0.5 m/s along ``heading_rad`` over a left foot planted 0.1 m ahead of
    where the hip was at touchdown; the stance lasts 0.4 s (the hip travels 0.2 m)."""
    n = 600
    t = np.arange(n) * DT
    u = np.array([np.cos(heading_rad), np.sin(heading_rad), 0.0])
    hip = (0.5 * (t - 0.1))[:, None] * u + [0.0, 0.0, 0.47]
    contact = np.zeros((n, 2), dtype=bool)
    contact[100:500, 0] = True
    pos = np.zeros((n, 2, 3))
    pos[:, 0] = hip + 0.1 * u  # a swinging foot keeps 0.1 m ahead of the hip
    pos[100:500, 0] = 0.1 * u  # until it is planted
    pos[:, :, 2] = 0.0
    return contact, pos, np.zeros((n, 2, 3)), hip


@pytest.mark.parametrize("heading_rad", [0.0, np.pi / 2, -2.5])
def test_foot_placement_is_along_the_hips_travel(heading_rad):
    contact, pos, vel, hip = _planted_step(heading_rad)
    m = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025, hip_pos_m=hip)
    assert m["touchdown_ahead_m"] == pytest.approx(0.1, abs=1e-9)
    # the hip passed over the foot: it lifts 0.1 m behind
    assert m["liftoff_ahead_m"] == pytest.approx(0.1 - 0.5 * 399 * DT, abs=1e-9)
    # without the hip there is nothing to place the foot against
    bare = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    assert np.isnan(bare["touchdown_ahead_m"]) and np.isnan(bare["liftoff_ahead_m"])


def _sine_swings(height_m=0.03, ground_m=0.00075):
    """The walk of :func:`_walk` with each swing a half sine ``height_m`` high over a foot that
    stands ``ground_m`` up (the foot arc's centre on a floor at 0)."""
    contact, pos, vel = _walk()
    period = 600
    for f, offset in enumerate((0, period // 2)):
        ph = (np.arange(len(contact)) + offset) % period
        swing = ph >= 400
        pos[:, f, 2] = ground_m + np.where(swing, height_m * np.sin(np.pi * (ph - 400) / 200), 0)
    return contact, pos, vel


def test_a_sine_swing_has_its_amplitude_as_its_height():
    contact, pos, vel = _sine_swings(height_m=0.03)
    h = swing_heights_m(contact, pos, DT, midstance_trim_s=0.025)
    # the swings between two steps of a foot inside the recording: 3 of the left foot (its
    # 4 steps start with the recording), 4 of the right (5 steps, the first cut by the start)
    assert len(h) == 7
    assert h == pytest.approx(0.03, abs=1e-5)  # the sine's peak, above the standing foot
    m = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    assert m["swing_height_m"]["median"] == pytest.approx(0.03, abs=1e-5)
    assert m["swing_height_m"]["p10"] == pytest.approx(0.03, abs=1e-5)
    assert m["swings"] == 7


def test_swing_heights_spread_and_bounces():
    contact, pos, vel = _sine_swings(height_m=0.03)
    pos[:, 0, 2] = 0.00075 + (pos[:, 0, 2] - 0.00075) / 3  # the left foot swings 10 mm up
    m = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    # its 3 swings against the right foot's 4 at 30 mm: the 10th percentile is the low foot's
    assert m["swing_height_m"]["p10"] == pytest.approx(0.01, abs=1e-5)
    assert m["swing_height_m"]["median"] == pytest.approx(0.03, abs=1e-5)
    # a touch-and-go in a swing is part of it, not a step that splits it
    i = 450 + np.flatnonzero(~contact[450:, 0])[0]
    contact[i + 10 : i + 15, 0] = True
    bounced = swing_heights_m(contact, pos, DT, midstance_trim_s=0.025)
    assert len(bounced) == 7
    # no steps, no swings: NaN, not an error
    still = gait_metrics(contact & False, pos, vel, DT, midstance_trim_s=0.025)
    assert np.isnan(still["swing_height_m"]["median"]) and still["swings"] == 0


def test_the_dynamic_similarity_stride():
    # Alexander (1976): 2.3 Fr^0.3 hip heights; at Fr = 1 (v^2 = g h) 2.3 of them
    g, h = 9.80665, 0.47
    assert similarity_stride_m(np.sqrt(g * h), h) == pytest.approx(2.3 * h)
    # the figures for the 0.47 m hip: 0.45 / 0.57 / 0.68 m at 0.5 / 0.75 / 1.0 m/s
    strides = [similarity_stride_m(v, h) for v in (0.5, 0.75, 1.0)]
    assert strides == pytest.approx([0.45, 0.57, 0.68], abs=0.006)
    assert stride_vs_similarity(0.5 * similarity_stride_m(1.0, h), 1.0, h) == pytest.approx(0.5)
    assert np.isnan(stride_vs_similarity(0.3, 0.0, h))  # at rest there is no such stride
    assert np.isnan(stride_vs_similarity(float("nan"), 1.0, h))


def test_a_known_stride_gives_a_known_ratio():
    contact, pos, vel = _walk()
    m = gait_metrics(
        contact, pos, vel, DT, midstance_trim_s=0.025, speed_mps=0.5, hip_height_m=0.47
    )
    assert m["similarity_stride_m"] == pytest.approx(similarity_stride_m(0.5, 0.47))
    assert m["stride_vs_similarity"] == pytest.approx(m["stride_m"] / m["similarity_stride_m"])
    # without the speed (a recording of many speeds) there is no ratio
    mixed = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    assert np.isnan(mixed["similarity_stride_m"]) and np.isnan(mixed["stride_vs_similarity"])


def test_the_stride_in_a_turn_is_the_chord_between_touchdowns():
    contact, pos, vel = _walk()
    # the same walk turned onto a heading of 60 degrees: the stride is the same length
    c, s = np.cos(np.pi / 3), np.sin(np.pi / 3)
    turned = pos.copy()
    turned[..., 0], turned[..., 1] = c * pos[..., 0], s * pos[..., 0]
    straight = gait_metrics(contact, pos, vel, DT, midstance_trim_s=0.025)
    m = gait_metrics(contact, turned, vel, DT, midstance_trim_s=0.025)
    assert m["stride_m"] == pytest.approx(straight["stride_m"])
