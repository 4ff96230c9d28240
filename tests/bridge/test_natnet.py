"""NatNet frames as the protocol lays them out (tests/support/sim_hardware.py builds them byte by
byte), parsed by bridge.natnet; bad packets refused, not misread; Motive's axes to the twin's."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from sim_hardware import natnet_frame, natnet_server_info

from bridge import natnet
from twin.hardware.mocap_in import motive_pose_to_world


def _frame(**kw):
    bodies = [
        (3, (0.0, 0.0, 0.0), (0, 0, 0, 1), True),
        (1, (1.5, 0.4, -0.25), (0.0, 0.1, 0.0, 0.995), True),
    ]
    return natnet_frame(42, bodies, timestamp_s=12.5, stamps=(1000, 1500, 46000), **kw)


def test_frame_of_data_parses_every_field_of_the_rigid_bodies_and_the_suffix():
    msg_id, payload = natnet.split(_frame())
    assert msg_id == natnet.NAT_FRAMEOFDATA
    f = natnet.parse_frame(payload, (3, 1))
    assert f.frame_number == 42
    assert [rb.id for rb in f.rigid_bodies] == [3, 1]
    rb = f.body(1)
    assert rb.position == pytest.approx((1.5, 0.4, -0.25))
    assert rb.quat_xyzw == pytest.approx((0.0, 0.1, 0.0, 0.995))
    assert rb.tracking_valid and rb.error_m == pytest.approx(0.0002)
    assert f.timestamp_s == 12.5
    assert (f.stamp_camera_mid_exposure, f.stamp_data_received, f.stamp_transmit) == (
        1000,
        1500,
        46000,
    )
    assert f.body(7) is None
    # the marker sets before the bodies are skipped whatever they hold
    g = natnet.parse_frame(natnet.split(_frame(marker_set=None))[1], (4, 0))
    assert g.body(1) == rb


def test_untracked_body_and_server_info():
    pkt = natnet_frame(1, [(1, (0, 0, 0), (0, 0, 0, 1), False)], timestamp_s=0.0, stamps=(0, 0, 0))
    assert not natnet.parse_frame(natnet.split(pkt)[1], (3, 0)).body(1).tracking_valid
    msg_id, payload = natnet.split(natnet_server_info((3, 1, 0, 0), 10_000_000))
    info = natnet.parse_server_info(payload)
    assert msg_id == natnet.NAT_SERVERINFO
    assert (info.application, info.natnet_version, info.clock_frequency_hz) == (
        "Motive",
        (3, 1, 0, 0),
        10_000_000,
    )


def test_truncated_lying_and_unsupported_packets_are_refused():
    pkt = _frame()
    with pytest.raises(natnet.NatNetError, match="payload"):
        natnet.split(pkt[:-10])  # the header's size says more than came
    payload = natnet.split(pkt)[1]
    for cut in (3, 20, 60, len(payload) - 5):
        with pytest.raises(natnet.NatNetError):
            natnet.parse_frame(payload[:cut], (3, 1))
    lying = bytearray(payload)
    off = 4 + 4 + 4 + 4 + 12 + 4 + 12  # frame, sets, "all", markers (1), unlabelled (1)
    struct.pack_into("<i", lying, off, 10**6)  # a rigid-body count far beyond the packet
    with pytest.raises(natnet.NatNetError, match="rigid bodies"):
        natnet.parse_frame(bytes(lying), (3, 1))
    with pytest.raises(natnet.NatNetError, match="4.1 is not supported"):
        natnet.parse_frame(payload, (4, 1))


def test_motive_y_up_to_the_twin_world():
    # Motive Y-up: x forward on the floor, y up, z to the right -> twin (x, -z, y)
    pos, q = motive_pose_to_world((1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0), "y")
    assert pos == pytest.approx([1.0, -3.0, 2.0])
    # a turn of +30 deg about Motive's up (y) is a turn of +30 deg about the twin's z
    a = math.radians(30)
    _, q = motive_pose_to_world((0, 0, 0), (0.0, math.sin(a / 2), 0.0, math.cos(a / 2)), "y")
    from aero.frames import quat_yaw

    assert quat_yaw(*q) == pytest.approx(a)
    pos, q = motive_pose_to_world((1.0, 2.0, 3.0), (0.1, 0.2, 0.3, 0.9), "z")
    assert np.allclose(pos, [1, 2, 3]) and q == (0.9, 0.1, 0.2, 0.3)


def test_a_frame_written_out_by_hand_from_the_protocol():
    # NatNet 3.x, one rigid body (id 1 at (1, 2, 3) m, identity, tracked), nothing else
    payload = bytes.fromhex(
        "01000000"  # frame number 1
        "00000000"  # marker sets: 0
        "00000000"  # unlabelled markers: 0
        "01000000"  # rigid bodies: 1
        "01000000 0000803f 00000040 00004040"  # id 1, x y z = 1.0 2.0 3.0
        "00000000 00000000 00000000 0000803f"  # qx qy qz qw = 0 0 0 1
        "00000000 0100"  # mean marker error 0, params: tracking valid
        "00000000"  # skeletons: 0
        "00000000"  # labelled markers: 0
        "00000000"  # force plates: 0
        "00000000"  # devices: 0
        "00000000 00000000"  # timecode, subframe
        "000000000000e03f"  # timestamp 0.5 s (double)
        "0a00000000000000 1400000000000000 1e00000000000000"  # stamps 10, 20, 30
        "0000"  # params
    )
    msg_id, got = natnet.split(bytes.fromhex("0700") + len(payload).to_bytes(2, "little") + payload)
    f = natnet.parse_frame(got, (3, 1))
    assert msg_id == 7 and f.frame_number == 1 and f.timestamp_s == 0.5
    assert f.rigid_bodies == (
        natnet.RigidBody(1, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0), 0.0, True),
    )
    assert (f.stamp_camera_mid_exposure, f.stamp_data_received, f.stamp_transmit) == (10, 20, 30)
