"""The real-hardware chain without hardware: ``twin sitl``'s vehicle (the robot, its autopilot
and its MAVLink side) <-> ``twin bridge``'s loop (``twin.hardware``) <-> an ICS servo chain on a
pty whose servos are the robot's own, and a Motive NatNet server on loopback UDP that streams the
twin's mocap model of the robot's body.  Every link is real (UDP, a pty, the protocols' bytes);
the clock is the twin's, stepped in lockstep (the vehicle's tick, then the bridge's), so the
flight is the same whatever the machine's load, and its figures come from the vehicle's truth.

- :class:`RobotServos`: the four servos of the legs on one ICS 3.5 chain (echo, then the
  addressed servo's position): a position command sets the robot's servo target, the answer is
  the robot's joint angle, in the same counts as ``twin.hardware.servo_out``'s;
- :class:`MotiveServer`: answers NAT_CONNECT with its server info (10 MHz stamps) and streams
  each frame of ``twin.onboard.mocap.MocapModel`` (rate, latency, noise, dropouts, outliers) as
  NAT_FRAMEOFDATA when it arrives, Y-up, with Motive's latency stamps;
- :class:`Chain`: the three with ``twin.hardware.bridge.Bridge`` and ``twin.flights.sitl.Sitl``,
  an operator who arms the vehicle and puts it in its attitude mode (PX4 OFFBOARD, ArduCopter
  GUIDED_NOGPS with GUID_OPTIONS 8), and the walking command's scenario; :func:`chain_figures`.
"""

from __future__ import annotations

import math
import os
import select
import socket
import struct
import threading
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aero.frames import quat_world_to_motive, world_to_motive
from bridge import natnet
from bridge.config import HardwareConfig, ServoLinkConfig
from bridge.mavlink.link import mavutil
from legs.metrics import gait_metrics
from twin.onboard.mocap import MocapFrame, MocapModel

mavlink = mavutil.mavlink
_US = 1_000_000
_CLOCK_HZ = 10_000_000  # the stamps' clock, as Motive's high-resolution clock
# the operator's script (s of the vehicle's clock): parameters and arming, then the mode
_ARM_S, _MODE_S = 0.3, 0.5
# an attitude mode each personality takes SET_ATTITUDE_TARGET in: PX4 OFFBOARD (main mode 6,
# px4_custom_mode.h), ArduCopter GUIDED_NOGPS (20)
ATTITUDE_MODE = {"px4": ("OFFBOARD", 6 << 16), "arducopter": ("GUIDED_NOGPS", 20)}
_GUID_THRUST_AS_THRUST = 8  # ArduCopter GUID_OPTIONS bit 3
_REPLY_TIMEOUT_S = 2.0  # choice: far above a loaded machine's thread switch (5 ms and more)
# the stop's figure: the last second of the standing end, both feet down (twin fly's)
_END_WINDOW_S, _END_BOTH_DOWN_FRAC = 1.0, 0.95


class RobotServos:
    """The legs' four servos on an ICS chain at the far end of a pty (the bridge opens
    :attr:`name`): each position command sets the robot's servo target (``targets``, rad, read
    by ``Sitl.servos``), each answer is the robot's joint angle (``joint_rad``, set by the
    chain after every tick).  A thread answers until :meth:`close`."""

    def __init__(self, cfg: ServoLinkConfig):
        self.cfg = cfg
        ics = cfg.ics
        self._index = {sid: k for k, sid in enumerate(ics.ids)}
        self._counts_per_rad = (ics.range_counts[1] - ics.range_counts[0]) / math.radians(
            ics.travel_deg
        )
        self._signs = np.array(cfg.signs, dtype=float)
        self._offsets = np.array(cfg.offsets_rad, dtype=float)
        self.targets: np.ndarray | None = None
        self.joint_rad = np.zeros(len(ics.ids))
        self.commands = 0
        self._master, self._slave = os.openpty()
        tty.setraw(self._master)
        tty.setraw(self._slave)
        self.name = os.ttyname(self._slave)
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _counts(self, k: int) -> int:
        c = (
            self.cfg.ics.centre_counts
            + self._signs[k] * (self.joint_rad[k] - self._offsets[k]) * self._counts_per_rad
        )
        lo, hi = self.cfg.ics.range_counts
        return int(min(max(round(c), lo), hi))

    def _run(self) -> None:
        fd, buf = self._master, b""
        while not self._stop:
            r, _, _ = select.select([fd], [], [], 0.05)
            if not r:
                continue
            try:
                buf += os.read(fd, 256)
            except OSError:
                return
            while len(buf) >= 3:
                if not buf[0] & 0x80 or buf[1] & 0x80 or buf[2] & 0x80:
                    buf = buf[1:]  # not a command's first byte: resynchronise
                    continue
                cmd, buf = buf[:3], buf[3:]
                out = cmd if self.cfg.ics.echo else b""
                sid = cmd[0] & 0x1F
                k = self._index.get(sid)
                if k is not None and cmd[0] & 0xE0 == 0x80:
                    pos = (cmd[1] << 7) | cmd[2]
                    if pos:  # 0 frees the servo: it keeps its target
                        if self.targets is None:
                            self.targets = self.joint_rad.copy()
                        self.targets[k] = (
                            pos - self.cfg.ics.centre_counts
                        ) / self._counts_per_rad / self._signs[k] + self._offsets[k]
                    self.commands += 1
                    cur = self._counts(k)
                    out += bytes((sid, (cur >> 7) & 0x7F, cur & 0x7F))
                elif k is not None and cmd[0] & 0xE0 == 0xC0:  # a parameter write: its echo
                    out += bytes((cmd[0] & 0x7F, cmd[1], cmd[2]))
                os.write(fd, out)

    def close(self) -> None:
        self._stop = True
        self._thread.join(5)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


class MotiveServer:
    """Motive streaming one rigid body in unicast on loopback: :meth:`serve` answers
    NAT_CONNECT (and notes keep-alives), :meth:`send` streams a frame to every client."""

    def __init__(self, body_id: int = 1):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.body_id = body_id
        self.clients: set = set()
        self.sent = 0
        self._number = 0

    def serve(self) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(2048)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            if len(data) < 4:
                continue
            msg_id = struct.unpack_from("<H", data)[0]
            if msg_id in (natnet.NAT_CONNECT, natnet.NAT_KEEPALIVE):
                self.clients.add(addr)
            if msg_id == natnet.NAT_CONNECT:
                self.sock.sendto(natnet.server_info_packet(clock_hz=_CLOCK_HZ), addr)

    def send(self, frame: MocapFrame) -> None:
        """One frame of the body (twin world, z up) as Motive sends it (Y-up), sent at its
        arrival: the stamps' difference is its latency."""
        self._number += 1
        pos = world_to_motive(frame.position_m)
        half = 0.5 * frame.yaw_rad
        w, x, y, z = quat_world_to_motive((math.cos(half), 0.0, 0.0, math.sin(half)))
        mid = frame.capture_time_us * (_CLOCK_HZ // _US)
        sent = frame.arrival_time_us * (_CLOCK_HZ // _US)
        pkt = natnet.frame_packet(
            self._number,
            [(self.body_id, tuple(pos.tolist()), (x, y, z, w), frame.valid)],
            timestamp_s=frame.arrival_time_us / _US,
            stamps=(mid, mid, sent),
        )
        for c in self.clients:
            self.sock.sendto(pkt, c)
            self.sent += 1

    def close(self) -> None:
        self.sock.close()


@dataclass
class Truth:
    """The vehicle's truth at every tick, and what the bridge's walking command said."""

    time_s: list[float] = field(default_factory=list)
    contact: list[np.ndarray] = field(default_factory=list)
    foot_pos: list[np.ndarray] = field(default_factory=list)
    foot_vel: list[np.ndarray] = field(default_factory=list)
    hip_pos: list[np.ndarray] = field(default_factory=list)
    walking: list[bool] = field(default_factory=list)  # the command walks, steady
    stand_end: list[bool] = field(default_factory=list)  # the command's standing end
    attitude_mode: list[bool] = field(default_factory=list)  # the vehicle flown from outside


class Chain:
    """``twin sitl`` (``personality``) <-> ``twin bridge`` <-> :class:`RobotServos` and
    :class:`MotiveServer`, on loopback, stepped together (:meth:`fly`)."""

    def __init__(
        self,
        personality: str,
        *,
        seed: int = 0,
        twin_config: Path | None = None,
        scenario: Path | None = None,
        hardware: HardwareConfig | None = None,
        tlog: Path | None = None,
    ):
        from twin.config import default_config
        from twin.flights.groundstation import free_udp_port
        from twin.flights.sitl import Sitl, load_sitl
        from twin.hardware import load_hardware
        from twin.hardware.bridge import Bridge
        from twin.hardware.mocap_in import NatNetSource
        from twin.hardware.servo_out import ServoOutput
        from twin.hardware.vehicle_in import VehicleLink
        from twin.robot import Robot
        from twin.settings import load_setup

        scenario = scenario or default_config("scenarios/bridge_walk.yaml")
        self.setup = setup = load_setup(twin_config, scenario=scenario)
        hw = hardware if hardware is not None else load_hardware()
        # the servos are a thread of this process: a reply waits for the interpreter, not the
        # bus, so the wait is generous (a dead chain still faults, after it); the clock is
        # the chain's, whatever the wait
        hw = hw.model_copy(
            update={"servos": hw.servos.model_copy(update={"reply_timeout_s": _REPLY_TIMEOUT_S})}
        )
        self.hw, self.personality = hw, personality
        cfg = load_sitl()
        port = free_udp_port()
        links = cfg.links.model_copy(update={"urls": [f"udpout:127.0.0.1:{port}"]})
        cfg = cfg.model_copy(update={"personality": personality, "links": links})
        self.robot = Robot(setup, seed=seed)
        self.sitl = Sitl(self.robot, cfg, tlog=tlog)
        est = setup.estimation.mocap
        # the twin's mocap model of the body, its own stream of the seed (as the robot's)
        self.mocap_model = MocapModel(est, np.random.default_rng((seed, 7)))
        self.motive = MotiveServer(hw.mocap.rigid_body_id)
        self.servos = RobotServos(hw.servos)
        parts: list[Any] = []
        try:
            mocap = NatNetSource(
                "127.0.0.1",
                hw.mocap,
                latency_us=est.latency_us,
                unicast=True,
                command_port=self.motive.port,
            )
            parts.append(mocap)
            link = VehicleLink(
                f"udpin:127.0.0.1:{port}",
                hw.vehicle,
                position_std_m=est.position_noise_std_m,
                angle_std_rad=est.yaw_noise_std_rad,
            )
            parts.append(link)
            out = ServoOutput(f"ics:{self.servos.name}", hw.servos, setup.legs)
            parts.append(out)
        except BaseException:
            for p in parts:
                p.close()
            self.close_peers()
            raise
        self.bridge = Bridge(setup, hw, mocap=mocap, vehicle=link, servos=out, seed=seed)
        self.truth = Truth()
        self.ticks: list = []

    # --- the flight ----------------------------------------------------------------------------
    def _operator(self, t_s: float, done: set) -> None:
        """What a ground station's operator does (through the bridge's link, which the
        vehicle answers like any other): thrust as thrust, arm, the attitude mode."""
        mav = self.bridge.vehicle.mav  # type: ignore[union-attr]
        if t_s >= _ARM_S and "arm" not in done:
            done.add("arm")
            if self.personality == "arducopter":
                mav.param_set_send(
                    1, 1, b"GUID_OPTIONS", _GUID_THRUST_AS_THRUST, mavlink.MAV_PARAM_TYPE_INT32
                )
            arm = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
            mav.command_long_send(1, 1, arm, 0, 1, 0, 0, 0, 0, 0, 0)
        if t_s >= _MODE_S and "mode" not in done:
            done.add("mode")
            mav.set_mode_send(
                1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, ATTITUDE_MODE[self.personality][1]
            )

    def fly(self, extra_s: float = 1.0) -> dict[str, Any]:
        """The walking command's scenario from the support's start, and ``extra_s`` after;
        returns :func:`chain_figures`."""
        robot, sitl, bridge, motive = self.robot, self.sitl, self.bridge, self.motive
        sup = bridge.support
        if sup is None:
            raise ValueError("the chain needs the bridge's weight support (hardware support:)")
        period = self.setup.estimation.mocap.period_us
        bridge.servos.start(bridge.stand_rad, 0)  # type: ignore[union-attr]
        bridge._warm_up()
        done: set = set()
        end_after = round((sup.ref.n * sup.dt_s + extra_s) * _US)
        started_us: int | None = None
        limit_us = round((sup.ref.n * sup.dt_s + extra_s + 5.0) * _US)  # the start's allowance
        wall = time.perf_counter()
        while True:
            t_us = robot.time_us
            self._operator(t_us / _US, done)
            sitl.servos = self.servos.targets
            sitl.step()
            t1 = robot.time_us
            if t1 % period == 0:
                pos, yaw = robot.plant.cg_pose_now()
                self.mocap_model.capture(t1, pos, yaw)
            motive.serve()
            for f in self.mocap_model.poll(t1):
                motive.send(f)
            state = robot.state
            assert state is not None
            self.servos.joint_rad[:] = state.joint_angles_rad
            self.ticks.append(bridge.step(t1))
            if sup.started and started_us is None:
                started_us = t1
            self._record(state)
            if started_us is not None and t1 - started_us >= end_after:
                break
            if t1 >= limit_us:
                break
        self.wall_s = time.perf_counter() - wall
        return chain_figures(self)

    def _record(self, state) -> None:
        tr, sup = self.truth, self.bridge.support
        assert sup is not None
        tr.time_s.append(state.time_s)
        tr.contact.append(state.foot_contacts.copy())
        tr.foot_pos.append(state.foot_positions_m.copy())
        tr.foot_vel.append(state.foot_velocities_mps.copy())
        tr.hip_pos.append(state.hip_position_m.copy())
        k = min(sup.tick, sup.ref.n) - 1
        started = sup.started and k >= 0
        ref = sup.ref
        walking = started and k < ref.n and not ref.stand[k] and bool(ref.steady[k])
        last_seg = int(ref.segment[-1])
        tr.walking.append(bool(walking))
        tr.stand_end.append(bool(started and (k >= ref.n - 1 or ref.segment[k] == last_seg)))
        tr.attitude_mode.append(self.robot.sp.mode.value == "attitude")

    def close_peers(self) -> None:
        self.servos.close()
        self.motive.close()

    def close(self) -> None:
        self.bridge.close()
        self.sitl.close()
        self.close_peers()


def _pct(values, q: float) -> float:
    return float(np.percentile(values, q)) if len(values) else float("nan")


def chain_figures(chain: Chain) -> dict[str, Any]:
    """The chain's figures from the vehicle's truth: the steady walk's both-feet-off fraction
    and stance-foot speeds, the stop's both-feet-down fraction over its last second, the loop's
    latency (a mocap frame's arrival to the servo command its policy step caused: on the
    chain's clock, and the bridge's own computing), how the vehicle was flown."""
    tr, bridge, setup = chain.truth, chain.bridge, chain.setup
    dt = setup.dt_us / _US
    contact = np.array(tr.contact, dtype=bool)
    walking = np.array(tr.walking, dtype=bool)
    end = np.array(tr.stand_end, dtype=bool)
    out: dict[str, Any] = {"personality": chain.personality, "sim_s": len(tr.time_s) * dt}
    idx = np.flatnonzero(walking)
    walk: dict[str, Any] = {"window_s": len(idx) * dt}
    if len(idx):
        a, b = idx[0], idx[-1] + 1
        g = gait_metrics(
            contact[a:b],
            np.array(tr.foot_pos[a:b]),
            np.array(tr.foot_vel[a:b]),
            dt,
            midstance_trim_s=setup.legs.eval.midstance_trim_s,
            hip_pos_m=np.array(tr.hip_pos[a:b]),
        )
        hip = np.array(tr.hip_pos[a:b])
        walk |= {
            "both_feet_off_frac": float((~contact[a:b].any(axis=1)).mean()),
            "stance_foot_speed_median_mps": g["stance_foot_speed_median_mps"],
            "stance_foot_speed_mean_mps": g["stance_foot_speed_mean_mps"],
            "speed_mps": float(np.linalg.norm(hip[-1, :2] - hip[0, :2]) / ((b - a) * dt)),
        }
    out["walk"] = walk
    n_end = max(1, round(_END_WINDOW_S / dt))
    end_idx = np.flatnonzero(end)[-n_end:]
    down = float(contact[end_idx].all(axis=1).mean()) if len(end_idx) else 0.0
    out["stop"] = {
        "window_s": len(end_idx) * dt,
        "both_feet_down_frac": down,
        "both_feet_down": down >= _END_BOTH_DOWN_FRAC,
    }
    c = bridge.c
    lat = np.array(c.latency_us) / 1000.0
    comp = np.array(c.compute_us) / 1000.0
    policy_ms = 1000.0 / setup.twin.rates.policy_hz
    out["latency_ms"] = {
        "n": len(lat),
        "p50": _pct(lat, 50),
        "p95": _pct(lat, 95),
        "max": float(lat.max()) if len(lat) else float("nan"),
        "compute_p50": _pct(comp, 50),
        "compute_p95": _pct(comp, 95),
        "compute_max": float(comp.max()) if len(comp) else float("nan"),
        "budget": policy_ms,
    }
    v = chain.sitl.vehicle
    out["vehicle"] = {
        "mode": v.mode,
        "attitude_targets": v.attitude_targets,
        "attitude_mode_s": float(np.sum(tr.attitude_mode) * dt),
        "hover_thrust": bridge.vehicle.state.hover_thrust,  # type: ignore[union-attr]
        "clock": bridge.vehicle.clock_source,  # type: ignore[union-attr]
        "imu_late": bridge.vehicle.state.imu_late,  # type: ignore[union-attr]
    }
    out["bridge"] = {
        "mode_s": {m: n * dt for m, n in c.mode_ticks.items()},
        "events": [{"t_s": t, "mode": m, "why": w} for t, m, w in c.events],
        "imu_samples": c.imu_samples,
        "attitude_targets": c.attitude_targets,
        "servo_commands": c.servo_commands,
        "servo_faults": c.servo_faults,
        "mocap_valid": c.mocap_valid,
        "estimator_imu_reordered": bridge.onboard.estimator.imu_reordered,
        "estimator_imu_late": bridge.onboard.estimator.imu_late,
    }
    out["wall_s"] = getattr(chain, "wall_s", float("nan"))
    return out
