"""The measured loop's failsafe table, stepped by hand on a made-up clock: a recorded take as
the mocap, a scripted autopilot (pymavlink, loopback) and a simulated ICS chain.  The default
walker stands before its sources come and when one goes stale (the accelerometer, the
attitude), holds when the whole link goes, and walks with all of them."""

from __future__ import annotations

import time
from pathlib import Path

from sim_hardware import IcsChain

from bridge.mavlink.link import mavutil
from twin.flights.groundstation import free_udp_port
from twin.hardware import load_hardware
from twin.hardware.bridge import Bridge
from twin.hardware.mocap_in import open_mocap
from twin.hardware.servo_out import ServoOutput
from twin.hardware.vehicle_in import VehicleLink
from twin.settings import load_setup

TAKE = Path(__file__).resolve().parents[2] / "data" / "motive_sample_take.csv"
mavlink = mavutil.mavlink


def test_the_measured_loops_failsafes():
    setup = load_setup()  # configs/twin.yaml: the default walker, measured
    assert setup.twin.policy.joint_angles == "measured"
    hw = load_hardware()
    # no weight support here (the autopilot carries the robot); a generous reply timeout for a
    # chain that is a thread of this process (a dead chain still faults)
    hw = hw.model_copy(
        update={
            "support": None,
            "servos": hw.servos.model_copy(update={"reply_timeout_s": 1.0}),
        }
    )
    port = free_udp_port()
    link = VehicleLink(
        f"udpin:127.0.0.1:{port}", hw.vehicle, position_std_m=0.0005, angle_std_rad=0.005
    )
    ap = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
    mocap = open_mocap(str(TAKE), hw.mocap, latency_us=10_000)
    dt_us = setup.dt_us
    with IcsChain() as chain:
        servos = ServoOutput(f"ics:{chain.name}", hw.servos, setup.legs)
        bridge = Bridge(setup, hw, mocap=mocap, vehicle=link, servos=servos)
        servos.start(bridge.stand_rad, 0)
        ticks = []
        clock = {"k": 0}

        def fly(seconds, *, attitude=True, imu=True, link_on=True):
            for _ in range(round(seconds * 1e6 / dt_us)):
                k = clock["k"]
                t_us = k * dt_us
                if link_on and k % 4 == 0:  # the autopilot at 50 Hz (its clock: the bridge's)
                    if attitude:
                        ap.mav.attitude_send(t_us // 1000, 0.0, 0.0, 0.0, 0, 0, 0)
                    if imu:
                        ap.mav.highres_imu_send(
                            t_us, 0.0, 0.0, -9.80665, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0b111
                        )
                    ap.mav.local_position_ned_send(t_us // 1000, 0, 0, 0, 0, 0, 0)
                    time.sleep(0.001)  # the datagrams on their way
                ticks.append(bridge.step(t_us + dt_us))
                clock["k"] = k + 1

        def why() -> tuple[str, str]:
            return ticks[-1].mode, ticks[-1].why

        try:
            fly(0.2, attitude=False, imu=False)
            assert why() == ("stand", "no attitude from the vehicle")
            fly(1.0)
            assert why() == ("walk", ""), why()
            assert bridge.joints.replies > 50 and bridge.c.imu_samples > 40
            timeout = hw.vehicle.imu_timeout_s
            fly(timeout + 0.1, imu=False)
            assert why() == ("stand", "IMU stale")
            fly(0.3)
            assert why() == ("walk", "")
            fly(hw.vehicle.attitude_timeout_s + 0.1, attitude=False)
            assert why() == ("stand", "attitude stale")
            fly(0.3)
            assert why() == ("walk", "")
            fly(hw.vehicle.timeout_s + 0.1, link_on=False)
            assert why() == ("hold", "vehicle link lost")
        finally:
            bridge.close()
            ap.close()
