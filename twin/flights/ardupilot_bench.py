"""``twin bench ardupilot``: what serving ArduPilot's JSON interface costs the twin per frame,
against the physics alone, measured in the same run.

A lockstep client on loopback (one packet, then its reply, as SITL sends them) flies the twin
with an autopilot that knows only the replies (the twin's PX4-style controller, PWMs by
ArduPilot's motor numbers): a take-off to 0.3 m and a hover.  The server's side of each frame
(receive, parse, step, encode, send: :meth:`JsonPhysicsServer.serve_once`) is timed, and
inside it the physics (:meth:`ArduPilotPhysics.step`); their ratio is the protocol's cost, and
1 / the server's time per frame the fastest frame rate the twin could answer, as a multiple of
the param file's ``SIM_RATE_HZ`` 1000 (ArduPilot's own side of the frame comes on top).
"""

from __future__ import annotations

import json
import socket
import time
from typing import Any

import numpy as np

from aero.controller import Mode, Setpoint
from aero.readings import Readings
from bridge.ardupilot_json import JsonPhysicsServer, pack_servo_packet
from twin.flights.ardupilot import ArduPilotPhysics, load_ardupilot
from twin.robot import Robot
from twin.settings import load_setup, with_autopilot_rate

_RATE_HZ = 1000  # configs/ardupilot/twin-quadx.parm SIM_RATE_HZ
_CLIMB_M = 0.3  # the take-off height above the start


def bench_ardupilot(frames: int, *, seed: int = 0, log=lambda _m: None) -> dict[str, Any]:
    cfg, source = load_ardupilot()
    twin = Robot(with_autopilot_rate(load_setup(None), None), seed=seed)  # ArduPilot's ticks
    physics = ArduPilotPhysics(twin, cfg, source)
    step_s: list[float] = []
    perf = time.perf_counter

    def timed_step(pkt):
        t0 = perf()
        state = physics.step(pkt)
        step_s.append(perf() - t0)
        return state

    server = JsonPhysicsServer("127.0.0.1", 0, step=timed_step, reset=physics.reset)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.settimeout(5.0)
    channel_of_rotor = {m.rotor: m.channel - 1 for m in cfg.motors.frame}
    lo, span = cfg.motors.pwm_min_us, cfg.motors.pwm_max_us - cfg.motors.pwm_min_us
    pwm = [lo] * 16
    fc = twin.fc
    serve_s: list[float] = []
    try:
        wall0 = perf()
        reply: dict[str, Any] | None = None
        sp = Setpoint(mode=Mode.POSITION)
        start_d = 0.0
        for k in range(frames):
            if reply is not None:
                r = reply
                readings = (*r["position"], *r["velocity"], *r["attitude"], *r["imu"]["gyro"])
                battery_v = Readings(twin.plant.readings()).battery_v  # not in the reply
                readings += (battery_v, 0.0)
                if k == 1:
                    fc.arm(readings)
                    n, e, start_d = r["position"]
                    sp.position_ned_m = (n, e, start_d - _CLIMB_M)
                for rotor, duty in enumerate(fc.update(readings, sp)):
                    pwm[channel_of_rotor[rotor]] = round(lo + span * duty)
            client.sendto(pack_servo_packet(_RATE_HZ, k, pwm), server.address)
            t0 = perf()
            if not server.serve_once(5.0):
                raise RuntimeError(f"frame {k}: the server did not answer")
            serve_s.append(perf() - t0)
            reply = json.loads(client.recv(65536))
            if k and k % 1000 == 0:
                log(f"  {k} frames")
        wall = perf() - wall0
    finally:
        client.close()
        server.close()
    serve = np.array(serve_s)
    step = np.array(step_s)
    assert reply is not None
    return {
        "frames": frames,
        "frame_rate_hz": _RATE_HZ,
        "sim_s": physics.physics_steps * twin.dt_s,
        "physics_us_per_frame": float(step.mean() * 1e6),
        "served_us_per_frame": float(serve.mean() * 1e6),
        "served_p95_us": float(np.percentile(serve, 95) * 1e6),
        "protocol_ratio": float(serve.mean() / step.mean()),
        "headroom_at_frame_rate": float(1.0 / serve.mean() / _RATE_HZ),
        "loop_frames_per_s": frames / wall,
        "off_rig": not physics.held,
        "climbed_m": float(start_d - reply["position"][2]),
    }
