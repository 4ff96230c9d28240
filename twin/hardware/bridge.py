"""``twin bridge``: the robot's computer on real hardware.  The onboard loop (``twin.onboard``,
unchanged) between live mocap, the real autopilot and the legs' servos, paced to the wall clock.

Every physics step (the legs' 1 kHz, as in the twin): the mocap frames that came go to the
velocity estimator (with the autopilot's accelerometer and attitude when the estimator is
IMU-aided), the policy runs at its rate and drives its shadow model (the paper's loop on the
real robot, III.B), and the servo targets are that model's joints.  Out, each at its rate: the
mocap pose to the autopilot as external vision, the targets to the servos, a heartbeat.

Failsafes, first match wins:
- killed (MAVLink MAV_CMD_DO_FLIGHTTERMINATION to the bridge, or SIGUSR1 to the process): no
  servo output at all from then on (the servos keep their last command);
- mocap lost (no valid frame of the body for ``mocap.timeout_s``): the legs stand (the zero
  posture, rate-limited);
- a servo bus fault, within ``servos.fault_stand_s`` of it: the legs stand;
- vehicle link lost (nothing from the autopilot for ``vehicle.timeout_s``): the legs hold the
  last targets sent;
- the vehicle away from its start height by more than ``vehicle.walk_band_m``: the legs stand;
- otherwise the legs walk.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bridge.config import HardwareConfig
from legs.export import NumpyPolicy
from twin.hardware.mocap_in import Pose
from twin.hardware.servo_out import ServoOutput
from twin.hardware.vehicle_in import VehicleLink
from twin.onboard.estimator import VelocityEstimator
from twin.onboard.loop import Onboard
from twin.onboard.mocap import MocapFrame
from twin.settings import Setup

_US = 1_000_000
MODES = ("walk", "stand", "hold", "killed")
# a loop this many physics steps late skips ahead rather than replaying them all
_MAX_CATCH_UP = 50


def _next(due_us: int, rate_hz: float, now_us: int) -> int:
    """The next send of a loop at ``rate_hz`` that was due at ``due_us``; after a stall it
    starts again from now rather than sending the missed ones in a burst."""
    nxt = due_us + round(_US / rate_hz)
    return nxt if nxt > now_us else now_us + round(_US / rate_hz)


@dataclass
class Tick:
    """What one pass of the loop did, for the log and the tests."""

    time_us: int
    mode: str
    why: str
    targets_rad: np.ndarray
    sent: bool
    mocap_age_s: float
    link_age_s: float
    v_forward_est_mps: float


@dataclass
class Counters:
    mocap_frames: int = 0
    mocap_valid: int = 0
    vision_sent: int = 0
    servo_commands: int = 0
    servo_faults: int = 0
    imu_samples: int = 0
    ticks: int = 0
    fell_behind: int = 0
    mode_ticks: dict[str, int] = field(default_factory=lambda: dict.fromkeys(MODES, 0))
    events: list[tuple[float, str, str]] = field(default_factory=list)  # (t_s, mode, why)


class Bridge:
    def __init__(
        self,
        setup: Setup,
        hw: HardwareConfig,
        *,
        mocap: Any,
        vehicle: VehicleLink | None,
        servos: ServoOutput | None,
        policy: NumpyPolicy | None = None,
    ):
        self.setup, self.hw = setup, hw
        self.mocap, self.vehicle, self.servos = mocap, vehicle, servos
        self.policy = policy if policy is not None else NumpyPolicy.load(setup.policy_path)
        self.dt_us = setup.dt_us
        self.onboard = Onboard(
            setup.legs,
            setup.estimation.estimator,
            self.policy,
            policy_ticks=setup.ticks(setup.twin.rates.policy_hz, "rates.policy_hz"),
            loop="shadow",  # on hardware the policy drives its own model (paper III.B)
            substeps=setup.substeps,
        )
        self.onboard.estimator.nis_log = None  # runs for hours: no per-frame log
        self.stand_rad = self.onboard.zero_pose.copy()
        self.c = Counters()
        self.killed = False
        self.mode = "stand"
        self._mocap_ok_us: int | None = None
        self._fault_us: int | None = None
        self._pose: Pose | None = None  # the latest valid pose, until sent as vision
        self._frames: list = []
        self._targets = self.stand_rad.copy()  # the onboard loop's latest
        self._t = {"vision": 0, "servo": 0, "heartbeat": 0}
        self.time_us = 0

    def kill(self) -> None:
        """Stop the servo output (the signal handler's and the MAVLink command's)."""
        self.killed = True

    # --- one pass -------------------------------------------------------------------------
    def _inputs(self, now_us: int) -> None:
        c = self.c
        for pose in self.mocap.poll(now_us):
            c.mocap_frames += 1
            self._frames.append(pose.frame())
            if pose.valid:
                c.mocap_valid += 1
                self._mocap_ok_us = pose.arrival_us
                self._pose = pose
        v = self.vehicle
        if v is not None:
            v.poll(now_us)
            if v.state.killed:
                self.killed = True

    def _decide(self, now_us: int) -> tuple[str, str]:
        hw, v = self.hw, self.vehicle
        if self.killed:
            return "killed", "kill command"
        ok = self._mocap_ok_us
        if ok is None or (now_us - ok) * 1e-6 > hw.mocap.timeout_s:
            err = getattr(self.mocap, "error", "")
            return "stand", f"mocap lost: {err}" if err else "mocap lost"
        if (
            self._fault_us is not None
            and (now_us - self._fault_us) * 1e-6 < hw.servos.fault_stand_s
        ):
            return "stand", "servo fault"
        if v is not None:
            if v.age_s(now_us) > hw.vehicle.timeout_s:
                return "hold", "vehicle link lost"
            h = v.state.height_above_start_m()
            if h is not None and abs(h) > hw.vehicle.walk_band_m:
                return "stand", "vehicle off the ground"
        return "walk", ""

    def step(self, now_us: int) -> Tick:
        """Read what came, run the physics steps due up to ``now_us``, send what is due."""
        c, hw = self.c, self.hw
        self._inputs(now_us)
        mode, why = self._decide(now_us)
        if mode != self.mode or not c.events:
            c.events.append((now_us * 1e-6, mode, why))
            self.mode = mode
        imu = self.vehicle.take_imu() if self.vehicle is not None else []
        c.imu_samples += len(imu)
        est = self.onboard.estimator
        for s in imu:  # before the frames captured after them (the estimator's order)
            est.add_imu(s)
        due = (now_us - self.time_us) // self.dt_us
        if due > _MAX_CATCH_UP:
            c.fell_behind += 1
            self.time_us += (due - _MAX_CATCH_UP) * self.dt_us
            due = _MAX_CATCH_UP
        for k in range(due):
            last = k == due - 1
            self._targets[:] = self.onboard.tick(
                self.time_us,
                self._frames if last else (),
                stand=mode != "walk",
            )
            self.time_us += self.dt_us
            c.ticks += 1
            c.mode_ticks[mode] += 1
        if due:
            self._frames = []
        sent = False
        v = self.vehicle
        if v is not None:
            if now_us >= self._t["heartbeat"]:
                self._t["heartbeat"] = now_us + round(_US / hw.vehicle.heartbeat_hz)
                v.heartbeat()
                v.request_streams(now_us)
            if self._pose is not None and now_us >= self._t["vision"]:
                self._t["vision"] = _next(self._t["vision"], hw.vision.rate_hz, now_us)
                v.send_vision(self._pose)
                self._pose = None
                c.vision_sent += 1
        s = self.servos
        # what the servos were sent; without servos, what the onboard loop wants
        out = s.sent_rad if s is not None and s.sent_rad is not None else self._targets
        if s is not None and mode != "killed" and now_us >= self._t["servo"]:
            self._t["servo"] = _next(self._t["servo"], hw.servos.rate_hz, now_us)
            if mode == "hold":
                want = s.sent_rad if s.sent_rad is not None else self.stand_rad
            elif mode == "stand":
                want = self.stand_rad
            else:
                want = self._targets
            res = s.command(want, now_us)
            c.servo_commands += 1
            sent = True
            out = s.sent_rad
            if not res.ok:
                c.servo_faults += 1
                self._fault_us = now_us
        ok = self._mocap_ok_us
        return Tick(
            now_us,
            mode,
            why,
            np.array(out, dtype=float),
            sent,
            math.inf if ok is None else (now_us - ok) * 1e-6,
            v.age_s(now_us) if v is not None else math.inf,
            float(self.onboard.v_forward_est),
        )

    # --- the loop -------------------------------------------------------------------------
    def run(
        self,
        duration_s: float | None,
        *,
        should_stop: Callable[[], bool] = lambda: False,
        on_tick: Callable[[Tick], None] | None = None,
    ) -> dict[str, Any]:
        """Run until ``duration_s`` of wall time (None: until ``should_stop``); returns the
        run's figures."""
        self._warm_up()
        # what came before the clock started is stale: it would arrive all at once at 0
        self.mocap.poll(-1)
        if self.vehicle is not None:
            self.vehicle.poll(0)
            self.vehicle.take_imu()
        perf = time.perf_counter
        t0 = perf()
        end_us = None if duration_s is None else round(duration_s * _US)
        if self.servos is not None:
            self.servos.start(self.stand_rad, 0)
        busy = 0.0
        while not should_stop():
            now_us = int((perf() - t0) * _US)
            if end_us is not None and now_us >= end_us:
                break
            start = perf()
            tick = self.step(now_us)
            if on_tick is not None:
                on_tick(tick)
            busy += perf() - start
            # sleep to the next physics step (the inputs are read at least that often)
            next_us = self.time_us + self.dt_us
            wait = next_us * 1e-6 - (perf() - t0)
            if wait > 0:
                time.sleep(wait)
        wall = perf() - t0
        return self.summary(wall, busy)

    def _warm_up(self) -> None:
        # The estimator's compiled kernels load at their first frame (numba's cache, about
        # 0.2-0.4 s measured): a throwaway estimator takes that before the clock starts, so
        # the first real frame does not stall the legs' loop.
        est = VelocityEstimator(self.onboard.estimator.cfg)
        period = self.setup.estimation.mocap.period_us
        for k in range(3):
            est.update(MocapFrame(k * period, k * period, np.zeros(3), 0.0, True, False))
        est.estimate(3 * period)

    def summary(self, wall_s: float, busy_s: float) -> dict[str, Any]:
        c, v, s = self.c, self.vehicle, self.servos
        dt = self.dt_us * 1e-6
        out: dict[str, Any] = {
            "wall_s": wall_s,
            "loop_s": c.ticks * dt,
            "headroom": (c.ticks * dt) / busy_s if busy_s > 0 else math.inf,
            "fell_behind": c.fell_behind,
            "mode_s": {m: n * dt for m, n in c.mode_ticks.items()},
            "events": [{"t_s": t, "mode": m, "why": w} for t, m, w in c.events],
            "killed": self.killed,
            "mocap": {
                "frames": c.mocap_frames,
                "valid": c.mocap_valid,
                "bad_packets": getattr(self.mocap, "bad_packets", 0),
                "error": getattr(self.mocap, "error", ""),
                "rate_hz": c.mocap_frames / wall_s if wall_s > 0 else 0.0,
            },
            "vision": {
                "sent": c.vision_sent,
                "rate_hz": c.vision_sent / wall_s if wall_s > 0 else 0.0,
                "configured_hz": self.hw.vision.rate_hz,
            },
            "servos": {
                "protocol": s.protocol if s is not None else None,
                "commands": c.servo_commands,
                "faults": c.servo_faults,
                "last_error": s.last_error if s is not None else "",
            },
        }
        if v is not None:
            out["vehicle"] = {
                "url": v.url,
                "received": dict(sorted(v.state.received.items())),
                "bad": v.bad,
                "imu_samples": c.imu_samples,
                "armed": v.state.armed,
            }
        return out

    def close(self) -> None:
        for part in (self.mocap, self.vehicle, self.servos):
            if part is not None:
                part.close()
