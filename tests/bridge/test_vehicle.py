"""The twin's MAVLink vehicle against a pymavlink ground station on loopback, on the simulated
clock: what a ground station relies on (heartbeat, acknowledgements, arming, modes, take-off,
walking, landing, parameters, missions, failsafes, signing, bad input, the tlog)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from pymavlink import mavutil

from twin.flights.groundstation import (
    GCS_COMPID,
    GCS_SYSID,
    acks,
    free_udp_port,
    loopback_sitl,
    make_rig,
    of,
)

mav = mavutil.mavlink
ACCEPTED, DENIED = mav.MAV_RESULT_ACCEPTED, mav.MAV_RESULT_DENIED
GUIDED = 4  # ArduCopter's custom mode numbers (ArduCopter/mode.h)


def arm(rig) -> list:
    rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    return rig.run(0.05)


def take_off(rig, alt: float = 1.0) -> list:
    rig.run(0.3)
    rig.gcs.set_mode(GUIDED)
    rig.run(0.05)
    assert acks(arm(rig), mav.MAV_CMD_COMPONENT_ARM_DISARM) == [ACCEPTED]
    rig.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt)
    return rig.run(4.0)


def test_heartbeat_and_streams_at_their_rates(rig):
    msgs = rig.run(2.0)
    hb = of(msgs, "HEARTBEAT")
    assert len(hb) == 2
    assert hb[0].autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb[0].type == mav.MAV_TYPE_QUADROTOR
    assert hb[0].custom_mode == 0  # STABILIZE
    assert not hb[0].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb[0].get_srcSystem() == 1 and hb[0].get_srcComponent() == 1
    # 50 Hz telemetry over 2 simulated seconds
    for kind in ("ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT"):
        assert len(of(msgs, kind)) == 100, kind
    pos = of(msgs, "GLOBAL_POSITION_INT")[-1]
    assert pos.lat == pytest.approx(47.0e7, abs=2) and pos.lon == pytest.approx(8.0e7, abs=2)
    assert abs(pos.relative_alt) < 5  # mm: standing at home
    bat = of(msgs, "BATTERY_STATUS")[-1]
    assert 0 < bat.battery_remaining <= 100 and bat.voltages[0] > 3000
    assert of(msgs, "EXTENDED_SYS_STATE")[-1].landed_state == mav.MAV_LANDED_STATE_ON_GROUND
    # the legs' state: joint angles by name, servo targets as PWM
    names = {m.name for m in of(msgs, "NAMED_VALUE_FLOAT")}
    assert {"hip_L", "knee_L", "hip_R", "knee_R", "v_fwd_est"} <= names


def test_message_interval_changes_a_stream(rig):
    rig.run(0.3)
    rig.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 100_000)  # 10 Hz
    msgs = rig.run(0.05)
    assert acks(msgs, mav.MAV_CMD_SET_MESSAGE_INTERVAL) == [ACCEPTED]
    assert len(of(rig.run(1.0), "ATTITUDE")) == 10


def test_arm_acknowledged_to_the_sender_and_refused_without_mocap(rig):
    rig.run(0.3)
    rig.twin.mocap_on = False  # the robot's computer gets no frames
    msgs = rig.run(1.0)
    msgs = arm(rig)
    ack = [m for m in msgs if m.get_type() == "COMMAND_ACK"]
    assert [a.result for a in ack] == [DENIED]
    assert ack[0].target_system == GCS_SYSID and ack[0].target_component == GCS_COMPID
    assert any("PreArm" in m.text for m in of(msgs, "STATUSTEXT"))
    assert not rig.vehicle.armed and not rig.twin.armed
    rig.twin.mocap_on = True
    rig.run(0.3)
    assert acks(arm(rig), mav.MAV_CMD_COMPONENT_ARM_DISARM) == [ACCEPTED]
    hb = of(rig.run(1.0), "HEARTBEAT")[-1]
    assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED and rig.twin.armed


def test_autopilot_version_says_which_firmware_it_answers_as(rig):
    rig.run(0.3)
    rig.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    msgs = rig.run(0.05)
    assert acks(msgs, mav.MAV_CMD_REQUEST_MESSAGE) == [ACCEPTED]
    ver = of(msgs, "AUTOPILOT_VERSION")[0]
    assert ver.flight_sw_version >> 24 == 4  # ArduCopter 4.x
    assert ver.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert ver.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT


def test_unknown_command_unsupported(rig):
    rig.run(0.3)
    rig.command(mav.MAV_CMD_DO_DIGICAM_CONTROL)
    assert acks(rig.run(0.05), mav.MAV_CMD_DO_DIGICAM_CONTROL) == [mav.MAV_RESULT_UNSUPPORTED]


def test_take_off_walk_and_land_standing(rig):
    msgs = take_off(rig, 1.0)
    assert acks(msgs, mav.MAV_CMD_NAV_TAKEOFF) == [ACCEPTED]
    alt = of(msgs, "GLOBAL_POSITION_INT")[-1].relative_alt / 1000
    assert alt == pytest.approx(1.0, abs=0.1)
    assert of(msgs, "EXTENDED_SYS_STATE")[-1].landed_state == mav.MAV_LANDED_STATE_IN_AIR
    assert not rig.twin.state.foot_contacts.any()  # feet clear
    # a body-frame velocity forward and down (MAVProxy's `velocity`): down to the floor, walking
    walking, x0 = 0, rig.twin.state.hip_position_m[0]
    for _ in range(20):
        rig.gcs.mav.set_position_target_local_ned_send(
            0, 1, 1, mav.MAV_FRAME_BODY_NED, 0b110111000111, 0, 0, 0, 0.5, 0, 0.5, 0, 0, 0, 0, 0
        )
        rig.run(0.5)
        walking += not rig.vehicle.guidance.target.stand
    assert walking >= 10  # the legs walked at the floor
    assert rig.twin.state.hip_position_m[0] - x0 > 2.0
    assert abs(rig.twin.state.hip_position_m[2] - rig.twin.setup.twin.coupling.ride_height_m) < 0.1
    rig.command(mav.MAV_CMD_NAV_LAND)
    msgs = rig.run(8.0)
    assert acks(msgs, mav.MAV_CMD_NAV_LAND) == [ACCEPTED]
    assert not rig.vehicle.armed  # landed, then disarmed (PX4 COM_DISARM_LAND)
    contacts = []
    for _ in range(500):
        rig.sitl.step()
        contacts.append(rig.twin.state.foot_contacts.all())
    assert np.mean(contacts) == 1.0  # standing, held by the rig, both feet down


def test_disarm_refused_in_the_air_unless_forced(rig):
    take_off(rig, 1.0)
    rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert acks(rig.run(0.05), mav.MAV_CMD_COMPONENT_ARM_DISARM) == [DENIED]
    rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
    assert acks(rig.run(0.05), mav.MAV_CMD_COMPONENT_ARM_DISARM) == [ACCEPTED]
    assert not rig.twin.armed


def test_parameters_are_the_autopilots_gains_settable_in_flight(rig):
    rig.run(0.3)
    rig.gcs.mav.param_request_list_send(1, 1)
    values = of(rig.run(0.05), "PARAM_VALUE")
    names = {v.param_id: v.param_value for v in values}
    assert len(values) == values[0].param_count == len(names)
    assert names["PSC_VELXY_P"] == pytest.approx(rig.twin.fc.cfg.velocity.p_xy)
    take_off(rig, 1.0)
    rig.gcs.mav.param_set_send(1, 1, b"PSC_VELXY_P", 2.0, mav.MAV_PARAM_TYPE_REAL32)
    echo = of(rig.run(0.05), "PARAM_VALUE")
    assert [(e.param_id, round(e.param_value, 3)) for e in echo] == [("PSC_VELXY_P", 2.0)]
    assert rig.twin.fc.cfg.velocity.p_xy == pytest.approx(2.0)
    # a value the controller's config refuses: refused, the old one echoed
    rig.gcs.mav.param_set_send(1, 1, b"PSC_VELXY_P", -1.0, mav.MAV_PARAM_TYPE_REAL32)
    echo = of(rig.run(0.05), "PARAM_VALUE")
    assert echo[0].param_value == pytest.approx(2.0) and rig.twin.fc.cfg.velocity.p_xy == 2.0
    assert rig.twin.state.hip_position_m[2] > 1.2  # still flying


def _upload(rig, items):
    g = rig.gcs
    g.mav.mission_count_send(1, 1, len(items), mav.MAV_MISSION_TYPE_MISSION)
    for _ in range(len(items) + 1):
        msgs = rig.run(0.02)
        for m in msgs:
            if m.get_type() == "MISSION_REQUEST_INT":
                g.mav.send(items[m.seq])
            if m.get_type() == "MISSION_ACK":
                return m.type
    return None


def test_mission_of_three_waypoints_flown_in_auto(rig):
    take_off(rig, 1.0)
    home = (47.0, 8.0)
    dlat = 1.0 / 111194.9  # about 1 m north
    items = [
        rig.gcs.mav.mission_item_int_encode(
            1,
            1,
            k,
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mav.MAV_CMD_NAV_WAYPOINT,
            0,
            1,
            0,
            0,
            0,
            math.nan,
            int((home[0] + (k + 1) * dlat) * 1e7),
            int(home[1] * 1e7),
            1.0,
            mav.MAV_MISSION_TYPE_MISSION,
        )  # fmt: skip
        for k in range(3)
    ]
    assert _upload(rig, items) == mav.MAV_MISSION_ACCEPTED
    # read back
    rig.gcs.mav.mission_request_list_send(1, 1, mav.MAV_MISSION_TYPE_MISSION)
    assert of(rig.run(0.02), "MISSION_COUNT")[0].count == 3
    rig.gcs.set_mode(3)  # AUTO
    msgs = rig.run(15.0)
    reached = [m.seq for m in of(msgs, "MISSION_ITEM_REACHED")]
    assert reached == [0, 1, 2]
    assert rig.twin.state.hip_position_m[0] == pytest.approx(3.0, abs=0.1)
    assert of(msgs, "MISSION_CURRENT")[-1].mission_state == mav.MISSION_STATE_COMPLETE


def test_gcs_lost_holds_then_lands(rig):
    take_off(rig, 1.0)
    rig.gcs.mav.set_position_target_local_ned_send(
        0, 1, 1, mav.MAV_FRAME_LOCAL_NED, 0b110111000111, 0, 0, 0, 0.3, 0, 0, 0, 0, 0, 0, 0
    )
    rig.run(1.0)
    msgs = rig.run(6.0, heartbeat=False)
    assert any("GCS" in m.text for m in of(msgs, "STATUSTEXT"))
    assert rig.vehicle.mode == "LOITER"
    msgs = rig.run(11.0, heartbeat=False)
    assert rig.vehicle.mode == "LAND"


def test_mocap_lost_legs_stand_and_vehicle_holds(rig):
    take_off(rig, 1.0)
    rig.twin.mocap_on = False
    msgs = rig.run(1.0)
    assert rig.vehicle.failsafe == "mocap" and rig.vehicle.mode == "LOITER"
    assert rig.vehicle.guidance.target.stand
    assert any("mocap" in m.text for m in of(msgs, "STATUSTEXT"))


def test_setpoints_lost_hold(rig):
    take_off(rig, 1.0)
    rig.gcs.mav.set_position_target_local_ned_send(
        0, 1, 1, mav.MAV_FRAME_LOCAL_NED, 0b110111000111, 0, 0, 0, 0.4, 0, 0, 0, 0, 0, 0, 0
    )
    rig.run(0.5)
    assert rig.vehicle.guidance.target.velocity_ned_mps[0] > 0.1
    rig.run(3.0)  # no setpoint for 3 s: PX4's COM_OF_LOSS_T is 1 s
    assert abs(rig.vehicle.guidance.target.velocity_ned_mps[0]) < 1e-3


def test_px4_personality_modes(px4_rig):
    rig = px4_rig
    msgs = rig.run(1.0)
    hb = of(msgs, "HEARTBEAT")[-1]
    assert hb.autopilot == mav.MAV_AUTOPILOT_PX4
    assert hb.custom_mode == (4 << 16) | (3 << 24)  # AUTO_LOITER
    # PX4's DO_SET_MODE: main mode in param2, sub mode in param3; OFFBOARD is main mode 6
    rig.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
    msgs = rig.run(1.1)
    assert acks(msgs, mav.MAV_CMD_DO_SET_MODE) == [ACCEPTED]
    assert of(msgs, "HEARTBEAT")[-1].custom_mode == 6 << 16
    assert rig.vehicle.mode == "OFFBOARD"


def test_signed_vehicle_ignores_unsigned_commands():
    from bridge.mavlink.link import passphrase_key

    key = passphrase_key("twin-test")
    rig = make_rig(key=key)
    try:
        rig.run(0.3)
        arm(rig)
        assert not rig.vehicle.armed and rig.vehicle.counters.rejected_unsigned >= 1
        rig.gcs.setup_signing(passphrase_key("wrong"), sign_outgoing=True)
        arm(rig)
        assert not rig.vehicle.armed
        rig.gcs.setup_signing(key, sign_outgoing=True)
        msgs = arm(rig)
        assert rig.vehicle.armed
        assert acks(msgs, mav.MAV_CMD_COMPONENT_ARM_DISARM) == [ACCEPTED]
    finally:
        rig.close()


def _garbage(rng: random.Random, good: list[bytes]) -> bytes:
    kind = rng.randrange(4)
    frame = bytearray(rng.choice(good))
    if kind == 0:  # random bytes, sometimes with a start marker
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 60)))
    if kind == 1:  # truncated
        return bytes(frame[: rng.randrange(1, len(frame))])
    if kind == 2:  # a flipped payload byte: bad CRC
        i = rng.randrange(10, len(frame) - 2)
        frame[i] ^= 1 + rng.randrange(255)
        return bytes(frame)
    return bytes(frame)  # a well-formed command for another system


def test_garbage_frames_execute_nothing_and_keep_telemetry(rig):
    take_off(rig, 1.0)
    sender = mavutil.mavlink.MAVLink(None, srcSystem=GCS_SYSID, srcComponent=GCS_COMPID)
    # commands that would change the flight, addressed to system 7 (another vehicle)
    disarm = mav.MAV_CMD_COMPONENT_ARM_DISARM
    good = [
        sender.command_long_encode(7, 1, disarm, 0, 0, 21196, 0, 0, 0, 0, 0).pack(sender),
        sender.command_long_encode(7, 1, mav.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0).pack(sender),
        sender.set_mode_encode(7, 1, 9).pack(sender),
        sender.param_set_encode(7, 1, b"PSC_VELXY_P", 0.1, mav.MAV_PARAM_TYPE_REAL32).pack(sender),
    ]
    rng = random.Random(0)
    sock = rig.gcs.port
    addr = next(iter(rig.gcs.clients))
    gains = rig.twin.fc.cfg.model_dump()
    attitude = 0
    for k in range(1000):  # 100k frames over 10 simulated seconds, 100 every 10 ms
        for _ in range(100):
            sock.sendto(_garbage(rng, good), addr)
        attitude += len(of(rig.run(0.01, heartbeat=k % 100 == 0), "ATTITUDE"))
    assert rig.vehicle.armed and rig.vehicle.mode == "GUIDED"
    assert rig.twin.fc.cfg.model_dump() == gains
    assert rig.vehicle.counters.bad > 10_000 and rig.vehicle.counters.wrong_target > 1000
    assert attitude == 500  # 50 Hz kept for the 10 s
    assert rig.twin.state.hip_position_m[2] > 1.2


def test_tlog_has_both_directions(tmp_path):

    port = free_udp_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255)
    sitl = loopback_sitl(port, tlog=tmp_path / "flight.tlog")
    for _ in range(300):
        sitl.step()
    gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
    gcs.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    for _ in range(100):
        sitl.step()
    sitl.close()
    gcs.close()
    log = mavutil.mavlink_connection(str(tmp_path / "flight.tlog"))
    kinds = []
    while (m := log.recv_msg()) is not None:
        kinds.append((m.get_type(), m.get_srcSystem()))
    assert ("COMMAND_LONG", 255) in kinds and ("COMMAND_ACK", 1) in kinds
    assert ("ATTITUDE", 1) in kinds


def test_reposition_then_return_to_launch_lands_at_home(rig):
    take_off(rig, 1.0)
    # DO_REPOSITION (COMMAND_INT, relative altitude): 2 m north at 1 m, at 0.5 m/s
    dlat = 2.0 / 111194.9
    rig.gcs.mav.command_int_send(
        1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_DO_REPOSITION, 0, 0,
        0.5, 0, 0, math.nan, int((47.0 + dlat) * 1e7), int(8.0e7), 1.0,
    )  # fmt: skip
    msgs = rig.run(7.0)
    assert acks(msgs, mav.MAV_CMD_DO_REPOSITION) == [ACCEPTED]
    assert rig.twin.state.hip_position_m[0] == pytest.approx(2.0, abs=0.1)
    rig.command(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    rig.run(15.0)
    assert not rig.vehicle.armed
    hip = rig.twin.state.hip_position_m
    assert abs(hip[0]) < 0.15 and rig.twin.state.foot_contacts.all()


def test_guided_mission_item_and_data_streams_as_mavproxy_sends_them(rig):
    take_off(rig, 1.0)
    # MAVProxy's `guided LAT LON ALT`: a MISSION_ITEM_INT with current 2 (ArduPilot's way)
    dlat = 1.0 / 111194.9
    rig.gcs.mav.mission_item_int_send(
        1, 1, 0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_NAV_WAYPOINT, 2, 0,
        0, 0, 0, 0, int((47.0 + dlat) * 1e7), int(8.0e7), 1.0, mav.MAV_MISSION_TYPE_MISSION,
    )  # fmt: skip
    msgs = rig.run(5.0)
    assert of(msgs, "MISSION_ACK")[0].type == mav.MAV_MISSION_ACCEPTED
    assert rig.twin.state.hip_position_m[0] == pytest.approx(1.0, abs=0.1)
    # REQUEST_DATA_STREAM (MAVProxy's --streamrate): the position group at 4 Hz
    rig.gcs.mav.request_data_stream_send(1, 1, mav.MAV_DATA_STREAM_POSITION, 4, 1)
    msgs = rig.run(1.0)
    assert len(of(msgs, "GLOBAL_POSITION_INT")) == 4
    assert len(of(msgs, "ATTITUDE")) == 50  # another group, untouched
