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
    ]  # noqa: E501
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
    )  # noqa: E501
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
    )  # noqa: E501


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
