"""``twin bench sitl``: the MAVLink vehicle's figures while it walks, paced to the wall clock and
flown by a pymavlink ground station on loopback: the telemetry rates the station receives, the
latency from a setpoint's arrival to the autopilot using it, and the loop's real-time headroom;
optionally with a flood of bad frames at the vehicle.

Rates are per wall-clock second at the receiving station (what a ground station sees);
the headroom is simulated time over the loop's busy time (how many times real time it could
run), measured in the same run, so it reads the same on a fast and a slow machine.
"""

from __future__ import annotations

import random
import time
from collections import Counter
from typing import TYPE_CHECKING, Any

import numpy as np

from twin.flights.groundstation import GCS_COMPID, GCS_SYSID, Served, make_rig

if TYPE_CHECKING:
    from twin.flights.view_config import ViewConfig

_STREAMS = ("ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "HEARTBEAT")
_SETPOINT_HZ = 10  # a ground station's or offboard API's usual stream (MAVSDK offboard: 20 Hz)


def bench_sitl(
    walk_s: float,
    *,
    garbage_per_s: int = 0,
    seed: int = 0,
    log=lambda _m: None,
    rerun: str | None = None,
    view: ViewConfig | None = None,
) -> dict[str, Any]:
    """Take off, descend to the floor walking at 0.5 m/s for ``walk_s`` seconds, land; count
    what the station receives while walking.  ``rerun``: a Rerun viewer's connect URL to
    stream the robot to live (``view.rerun``'s rate), and what that costs the loop."""
    from bridge.mavlink.link import mavutil

    mv = mavutil.mavlink
    rig = make_rig(seed=seed)
    gcs, v = rig.gcs, rig.vehicle
    live = None
    if rerun is not None:
        from twin.flights.rerun_log import LiveStream, RobotRecording

        twin = rig.sitl.twin
        rec = RobotRecording.live(rerun, twin.plant.model, view.rerun, weight_n=twin.weight_n())
        live = LiveStream(rec, view.rerun.live_hz)
    rng = random.Random(seed)
    counts: Counter[str] = Counter()
    try:
        rig.run(0.3)  # the station learns the vehicle's address
        bad = _bad_frames(rng)
        addr = next(iter(gcs.clients))
        sent_wall: list[float] = []
        on_step = (lambda s, _target: live.robot(s.twin)) if live is not None else None
        with Served(rig.sitl, on_step) as served:
            rig.heartbeat()
            gcs.set_mode(4)  # GUIDED (ArduCopter)
            _wait(lambda: v.mode == "GUIDED", 10)
            rig.command(mv.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            _wait(lambda: v.armed, 10)
            rig.command(mv.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 1.0)
            _wait(lambda: v.guidance.landed_state.name == "IN_AIR", 15)
            log("walking ...")
            # forward and down at the setpoint rate: down to the floor, then walking
            used0 = len(v.counters.setpoint_used_wall_s)
            walk_start: float | None = None
            walking = ticks = 0
            next_sp = time.perf_counter()
            while walk_start is None or time.perf_counter() - walk_start < walk_s:
                now = time.perf_counter()
                if now >= next_sp:
                    next_sp += 1.0 / _SETPOINT_HZ
                    sent_wall.append(time.perf_counter())
                    gcs.mav.set_position_target_local_ned_send(
                        0, 1, 1, mv.MAV_FRAME_LOCAL_NED, 0b110111000111,
                        0, 0, 0, 0.5, 0, 0.5, 0, 0, 0, 0, 0,
                    )  # fmt: skip
                    if ticks % _SETPOINT_HZ == 0:
                        rig.heartbeat()
                    if walk_start is None and not v.guidance.target.stand:
                        walk_start, ticks, walking = now, 0, 0
                        counts.clear()
                    walking += not v.guidance.target.stand
                    ticks += 1
                if walk_start is not None:
                    for _ in range(garbage_per_s // 1000):  # about garbage_per_s a second
                        gcs.port.sendto(rng.choice(bad), addr)
                for msg in rig.drain():
                    counts[msg.get_type()] += 1
                time.sleep(0.001)
            walk_wall = time.perf_counter() - walk_start
            # each setpoint from the station's send to the step whose autopilot flies it
            # (loopback loses none: the n-th used is the n-th sent)
            used = v.counters.setpoint_used_wall_s[used0:]
            n = min(len(used), len(sent_wall))
            lats = (np.array(used[:n]) - np.array(sent_wall[:n])) * 1e6
            rig.command(mv.MAV_CMD_NAV_LAND)
            _wait(lambda: not v.armed, 20)
        cfg = rig.sitl.cfg
        streamed = {}
        if live is not None:
            live.close()
            # the whole served run's: its busy time includes the stream's
            streamed = {"rerun": live.summary(rerun, rig.sitl.busy_s)}
        return {
            "walk_s": walk_wall,
            "walking_frac": walking / max(ticks, 1),
            "received_hz": {k: counts[k] / walk_wall for k in _STREAMS},
            "configured_hz": {
                k: cfg.links.heartbeat_hz if k == "HEARTBEAT" else cfg.links.streams_hz[k]
                for k in _STREAMS
            },
            "setpoint_latency_us": {
                "sent": len(sent_wall),
                "used": len(used),
                "p50": float(np.percentile(lats, 50)),
                "p95": float(np.percentile(lats, 95)),
                "max": float(lats.max()),
                "poll_period_us": 1e6 / cfg.links.poll_hz,
            },
            "headroom": served.figures["headroom"],
            "fell_behind": served.figures["fell_behind"],
            "garbage_per_s": garbage_per_s,
            "bad_frames": v.counters.bad,
            "landed_disarmed": not v.armed,
            **streamed,
        }
    finally:
        rig.close()


def _wait(cond, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not cond():
        time.sleep(0.05)
    return cond()


def _bad_frames(rng: random.Random) -> list[bytes]:
    """Truncated, bad-CRC and wrong-target frames of a flight-changing command, and noise."""
    from bridge.mavlink.link import mavutil

    mv = mavutil.mavlink
    sender = mv.MAVLink(None, srcSystem=GCS_SYSID, srcComponent=GCS_COMPID)
    land = bytes(
        sender.command_long_encode(7, 1, mv.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0).pack(sender)
    )
    out = [land]
    for _ in range(200):
        f = bytearray(land)
        f[rng.randrange(10, len(f) - 2)] ^= 0x5A
        out += [bytes(f), land[: rng.randrange(1, len(land))]]
        out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))))
    return out
