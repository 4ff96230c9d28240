"""The vehicle flown by the real peers users fly it with, on loopback and paced to the wall
clock: MAVProxy (scripted through its command line) and MAVSDK's native binding.  Each flight
is bounded in time and stops by itself."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from twin.flights.groundstation import Served, free_udp_port, loopback_sitl

pytestmark = pytest.mark.wallclock  # every test here runs on the wall clock

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


def _wait(cond, timeout_s: float, poll_s: float = 0.1) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(poll_s)
    return cond()


class MavProxy:
    """MAVProxy 1.8 as a user runs it, its console on a pipe."""

    def __init__(self, port: int, tmp: Path):
        self.proc = subprocess.Popen(
            [sys.executable, str(MAVPROXY), f"--master=udpin:127.0.0.1:{port}", "--no-state"],
            stdin=subprocess.PIPE,
            stdout=(tmp / "mavproxy.log").open("w"),
            stderr=subprocess.STDOUT,
            cwd=tmp,
            text=True,
        )
        self.log = tmp / "mavproxy.log"

    def send(self, line: str) -> None:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def output(self) -> str:
        return self.log.read_text()

    def connected(self) -> bool:
        out = self.output()
        return "Detected vehicle" in out or "online system" in out

    def close(self) -> None:
        try:
            self.send("exit")
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()


def test_mavproxy_flies_guided_takeoff_walk_land(tmp_path):
    port = free_udp_port()
    sitl = loopback_sitl(port, "arducopter")
    with Served(sitl):
        mp = MavProxy(port, tmp_path)
        try:
            assert _wait(mp.connected, 30)
            v, twin = sitl.vehicle, sitl.twin
            mp.send("mode GUIDED")
            assert _wait(lambda: v.mode == "GUIDED", 10)
            mp.send("arm throttle")
            assert _wait(lambda: v.armed, 10)
            mp.send("takeoff 1")
            assert _wait(lambda: v.guidance.altitude_m(twin.plant.readings()[2]) > 0.9, 15)
            x0 = float(twin.state.hip_position_m[0])
            walking = 0
            for _ in range(20):  # MAVProxy's `velocity` (body frame) forward and down: a walk
                mp.send("velocity 0.5 0 0.5")
                time.sleep(0.5)
                walking += not v.guidance.target.stand
            assert walking >= 8
            assert twin.state.hip_position_m[0] - x0 > 2.0
            mp.send("mode LAND")
            assert _wait(lambda: not v.armed, 20)
            contacts = []
            for _ in range(10):  # standing on the rig, disarmed
                contacts.append(bool(twin.state.foot_contacts.all()))
                time.sleep(0.05)
            assert all(contacts)
            assert "ARMED" in mp.output() and "DISARMED" in mp.output()
        finally:
            mp.close()


def test_mavproxy_signing(tmp_path):
    from bridge.mavlink.link import passphrase_key

    port = free_udp_port()
    sitl = loopback_sitl(port, "arducopter", key=passphrase_key("twin-secret"))
    with Served(sitl):
        mp = MavProxy(port, tmp_path)
        try:
            v = sitl.vehicle
            assert _wait(mp.connected, 30)
            mp.send("arm throttle")
            time.sleep(2.0)
            assert not v.armed and v.counters.rejected_unsigned > 0
            mp.send("signing key twin-secret")
            mp.send("arm throttle")
            assert _wait(lambda: v.armed, 10)
        finally:
            mp.close()


def test_mavsdk_flies_arm_takeoff_mission_offboard_hold_land():
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
    from mavsdk.plugins.offboard import Offboard, VelocityNedYaw
    from mavsdk.plugins.telemetry import Telemetry

    port = free_udp_port()
    sitl = loopback_sitl(port, "px4")
    with Served(sitl):
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
            system = sdk.first_autopilot(timeout_s=20.0)
            assert system is not None
            action, offboard = Action(system), Offboard(system)
            telemetry, mission = Telemetry(system), Mission(system)
            assert _wait(lambda: math.isfinite(telemetry.home().latitude_deg), 20)
            v, twin = sitl.vehicle, sitl.twin
            home = telemetry.home()
            dlat = 1.0 / 111194.9  # about 1 m north
            plan = MissionPlan(
                [
                    MissionItem(
                        latitude_deg=home.latitude_deg + k * dlat,
                        longitude_deg=home.longitude_deg,
                        relative_altitude_m=1.0,
                        speed_m_s=0.5,
                        is_fly_through=False,
                        acceptance_radius_m=0.1,
                    )
                    for k in (1, 2, 3)
                ]
            )
            mission.upload_mission(plan)
            assert len(mission.download_mission().mission_items) == 3
            action.set_takeoff_altitude(1.0)
            action.arm()
            action.takeoff()
            assert _wait(lambda: telemetry.position().relative_altitude_m > 0.9, 15)
            assert telemetry.in_air()
            mission.start_mission()
            assert _wait(mission.is_mission_finished, 30)
            assert twin.state.hip_position_m[0] == pytest.approx(3.0, abs=0.15)
            # offboard velocity: down to the floor and walking forward at 0.5 m/s
            offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
            offboard.start()
            walking = []
            for _ in range(16):
                offboard.set_velocity_ned(VelocityNedYaw(0.5, 0.0, 0.5, 0.0))
                time.sleep(0.5)
                walking.append(not v.guidance.target.stand)
            assert np.mean(walking) > 0.4
            action.hold()
            assert _wait(lambda: v.mode == "AUTO_LOITER", 5)
            action.land()
            assert _wait(lambda: not telemetry.armed(), 20)
            assert twin.state.foot_contacts.all()
        finally:
            sdk.destroy()
