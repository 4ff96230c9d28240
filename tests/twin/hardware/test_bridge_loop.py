"""The bridge's loop stepped by hand on a made-up clock: a recorded take as the mocap, a scripted
autopilot (pymavlink, loopback) and a simulated ICS chain.  The accelerometer and attitude
reach the IMU-aided estimator; the legs stand when the vehicle leaves the ground and after a
servo fault, and walk again after."""

from __future__ import annotations

import time
from pathlib import Path

from flights import PAPER_TWIN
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


def test_imu_ground_and_fault_in_the_loop():
    setup = load_setup(PAPER_TWIN)
    assert setup.estimation.estimator.aiding == "imu"
    hw = load_hardware()
    # the chain is a thread of this process: a generous wait (a silent servo still faults)
    hw = hw.model_copy(update={"servos": hw.servos.model_copy(update={"reply_timeout_s": 0.5})})
    port = free_udp_port()
    link = VehicleLink(
        f"udpin:127.0.0.1:{port}", hw.vehicle, position_std_m=0.0005, angle_std_rad=0.005
    )
    ap = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
    mocap = open_mocap(str(TAKE), hw.mocap, latency_us=10_000)
    with IcsChain() as chain:
        servos = ServoOutput(f"ics:{chain.name}", hw.servos, setup.legs)
        bridge = Bridge(setup, hw, mocap=mocap, vehicle=link, servos=servos)
        servos.start(bridge.stand_rad, 0)
        ticks = []

        def fly(t0_s, t1_s, down_m=0.0):
            for k in range(round(t0_s * 1000), round(t1_s * 1000)):
                if k % 10 == 0:  # the autopilot at 100 Hz
                    ap.mav.attitude_send(k, 0.0, 0.02, 0.0, 0, 0, 0)
                    ap.mav.highres_imu_send(
                        k * 1000, 0.1, 0.0, -9.8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0b111
                    )
                    ap.mav.local_position_ned_send(k, 0, 0, down_m, 0, 0, 0)
                    time.sleep(0.001)  # the datagrams on their way
                ticks.append(bridge.step(k * 1000))

        try:
            fly(0.0, 1.0)
            assert ticks[-1].mode == "walk", ticks[-1].why
            assert bridge.c.imu_samples > 50 and bridge.onboard.estimator._have_imu
            fly(1.0, 1.5, down_m=-0.1)  # 10 cm up: the feet leave the ground
            assert ticks[-1].mode == "stand" and ticks[-1].why == "vehicle off the ground"
            fly(1.5, 2.0)
            assert ticks[-1].mode == "walk"
            chain.silent.add(1)
            fly(2.0, 2.1)
            chain.silent.clear()
            assert ticks[-1].mode == "stand" and ticks[-1].why == "servo fault"
            fly(2.1, 2.1 + hw.servos.fault_stand_s + 0.1)
            assert ticks[-1].mode == "walk"
            assert bridge.c.servo_faults >= 1
        finally:
            bridge.close()
            ap.close()
