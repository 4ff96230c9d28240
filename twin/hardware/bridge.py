"""``twin bridge``: the robot's computer on real hardware.  The onboard loop (``twin.onboard``,
unchanged) between live mocap, the real autopilot and the legs' servos, paced to the wall clock
(or stepped on another clock: the chain in lockstep, ``twin.flights.hil``).

Every tick of the robot (``rates.autopilot_hz``, as in the twin): the mocap frames that came go
to the velocity estimator (with the autopilot's accelerometer and attitude when the estimator is
IMU-aided), and the policy runs at its rate in the twin's loop (``policy.joint_angles``):
``shadow``, the paper's loop on the real robot (III.B), drives its own model and the servos
follow that model's joints; ``measured`` (the default walker) reads the joints from the servos'
position replies (ICS) and the body state from the mocap estimate (height, vertical speed) and
the autopilot's ATTITUDE (pitch, rates, heading), and its targets go to the servos.  With the
walking mode (``autopilot.walk_mode: weight_support``) and ``support:`` in the hardware file, the
bridge carries the robot's share of the weight itself (``twin.hardware.support``): attitude and
thrust setpoints to the autopilot every ``support.rate_hz``, on a scenario's walking command.
Out, each at its rate: the mocap pose to the autopilot as external vision, the targets to the
servos, the attitude setpoints, a heartbeat and TIMESYNC.

Failsafes, first match wins:
- killed (MAVLink MAV_CMD_DO_FLIGHTTERMINATION to the bridge, or SIGUSR1 to the process): no
  servo output at all from then on (the servos keep their last command);
- mocap lost (no valid frame of the body for ``mocap.timeout_s``): the legs stand (the zero
  posture, rate-limited); no attitude setpoints (the autopilot's own timeout takes over);
- a servo bus fault (a reply missing or wrong), within ``servos.fault_stand_s`` of it: the legs
  stand; in the measured loop also before the servos' first reply (no joints to read);
- measured loop: the autopilot's attitude stale (no ATTITUDE for ``vehicle.attitude_timeout_s``)
  or, IMU-aided, its accelerometer stale (``vehicle.imu_timeout_s``): the legs stand;
- vehicle link lost (nothing from the autopilot for ``vehicle.timeout_s``): the legs hold the
  last targets sent;
- the vehicle away from its start height by more than ``vehicle.walk_band_m``: the legs stand;
- the walking command has the legs stand (its standing segments, before the support starts);
- otherwise the legs walk.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aero.frames import world_to_ned
from aero.readings import N_READINGS
from bridge.config import HardwareConfig
from legs.export import NumpyPolicy
from twin.hardware.mocap_in import Pose
from twin.hardware.servo_out import ServoOutput
from twin.hardware.vehicle_in import VehicleLink
from twin.onboard.estimator import VelocityEstimator
from twin.onboard.loop import Onboard, measured_onboard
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


class ServoJoints:
    """The legs' joints as the servos report them (ICS position replies), for the measured
    loop's observation: the latest angle of each and its speed between the last two replies."""

    def __init__(self, joint_low: np.ndarray, joint_high: np.ndarray):
        self.joint_low, self.joint_high = joint_low, joint_high
        n = len(joint_low)
        self._q = np.zeros(n)
        self._dq = np.zeros(n)
        self._t_us: int | None = None
        self.replies = 0

    @property
    def known(self) -> bool:
        return self._t_us is not None

    def update(self, now_us: int, reported: list[float | None]) -> None:
        if any(v is None for v in reported):
            return  # a missing reply: the fault failsafe's
        q = np.array(reported, dtype=float)
        if self._t_us is not None and now_us > self._t_us:
            self._dq = (q - self._q) / ((now_us - self._t_us) * 1e-6)
        self._q, self._t_us = q, now_us
        self.replies += 1

    def joint_angles(self) -> np.ndarray:
        return self._q

    def joint_velocities(self) -> np.ndarray:
        return self._dq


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
    attitude_targets: int = 0
    ticks: int = 0
    fell_behind: int = 0
    mode_ticks: dict[str, int] = field(default_factory=lambda: dict.fromkeys(MODES, 0))
    events: list[tuple[float, str, str]] = field(default_factory=list)  # (t_s, mode, why)
    # a mocap frame's arrival to the servo command its policy step caused: on the bridge's
    # clock (us) and its own computing (perf_counter, us)
    latency_us: list[int] = field(default_factory=list)
    compute_us: list[float] = field(default_factory=list)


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
        seed: int = 0,
    ):
        self.setup, self.hw = setup, hw
        self.mocap, self.vehicle, self.servos = mocap, vehicle, servos
        self.policy = policy if policy is not None else NumpyPolicy.load(setup.policy_path)
        self.dt_us = setup.dt_us
        policy_ticks = setup.ticks(setup.twin.rates.policy_hz, "rates.policy_hz")
        self.measured = setup.twin.policy.joint_angles == "measured"
        self.joints: ServoJoints | None = None
        self.support = None
        self._aided = setup.estimation.estimator.aiding == "imu"
        if self.measured:
            from twin.cosim.plant import Plant
            from twin.hardware.support import WeightSupport

            # the robot's model: its joints' range, the CG's height over the hip and the
            # ride height the body state is measured from, the mass the walking mode carries
            plant = Plant(
                setup.aero, setup.legs, setup.twin.coupling, seed=seed, substeps=setup.substeps
            )
            self.joints = ServoJoints(plant.legs.joint_low, plant.legs.joint_high)
            self.lever_m = plant.lever_m
            self.onboard = measured_onboard(
                setup,
                self.policy,
                joint_sensors=self.joints,  # type: ignore[arg-type]
                lever_m=plant.lever_m,
                seed=seed,
                loop="measured",
            )
            self.onboard.obs.rng = None  # the servos' own readout noise, none added
            if hw.support is not None and setup.twin.autopilot.walk_mode == "weight_support":
                self.support = WeightSupport(setup, plant)
        else:
            self.onboard = Onboard(
                setup.legs,
                setup.estimation.estimator,
                self.policy,
                policy_ticks=policy_ticks,
                loop="shadow",  # on hardware the policy drives its own model (paper III.B)
                substeps=setup.substeps,
            )
        self.onboard.estimator.nis_log = None  # runs for hours: no per-frame log
        self._readings = np.zeros(N_READINGS)
        if self.support is not None:  # the battery the cascade's mixer reads (its ceiling)
            self._readings[:] = self.support.readings
        self._frame_in: tuple[int, float] | None = None  # the newest valid frame's arrival
        self._caused: tuple[int, float] | None = None  # the frame of a policy step not yet out
        self._frame_used: tuple[int, float] | None = None  # the last policy step's frame
        self.stand_rad = self.onboard.zero_pose.copy()
        self.c = Counters()
        self.killed = False
        self.mode = "stand"
        self._mocap_ok_us: int | None = None
        self._fault_us: int | None = None
        self._pose: Pose | None = None  # the latest valid pose, until sent as vision
        self._frames: list = []
        self._targets = self.stand_rad.copy()  # the onboard loop's latest
        self._support_out: tuple = ((1.0, 0.0, 0.0, 0.0), 0.0)
        self._t = {"vision": 0, "servo": 0, "heartbeat": 0, "support": 0}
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
                self._frame_in = (pose.arrival_us, time.perf_counter())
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
        if self.measured:
            if self.joints is not None and not self.joints.known:
                return "stand", "no joint replies yet"
            st = v.state if v is not None else None
            if st is None or st.attitude_us is None:
                return "stand", "no attitude from the vehicle"
            if (now_us - st.attitude_us) * 1e-6 > hw.vehicle.attitude_timeout_s:
                if v.age_s(now_us) <= hw.vehicle.timeout_s:
                    return "stand", "attitude stale"
            elif self._aided and (
                st.imu_us is None or (now_us - st.imu_us) * 1e-6 > hw.vehicle.imu_timeout_s
            ):
                if v.age_s(now_us) <= hw.vehicle.timeout_s:
                    return "stand", "IMU stale"
        if v is not None:
            if v.age_s(now_us) > hw.vehicle.timeout_s:
                return "hold", "vehicle link lost"
            h = v.state.height_above_start_m()
            if h is not None and abs(h) > hw.vehicle.walk_band_m:
                return "stand", "vehicle off the ground"
        if self.support is not None and self.support.ref_stand:
            return "stand", "walking command: stand"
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
            frames = self._frames if last else ()
            if self.measured:
                self._measured_tick(frames, mode)
            else:
                self._targets[:] = self.onboard.tick(self.time_us, frames, stand=mode != "walk")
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
                if self.support is not None:
                    v.timesync(now_us)
                    v.ask_hover_thrust(now_us)
            if self.support is not None:
                self._send_support(now_us, mode)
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
            elif mode == "stand" and not self.measured:
                want = self.stand_rad
            else:  # the measured loop stands through the onboard loop (its stand posture)
                want = self._targets
            res = s.command(want, now_us)
            c.servo_commands += 1
            sent = True
            out = s.sent_rad
            if self.joints is not None:
                self.joints.update(now_us, s.reported_rad)
            if self._caused is not None and mode in ("walk", "stand"):
                arrival_us, wall = self._caused
                c.latency_us.append(now_us - arrival_us)
                c.compute_us.append((time.perf_counter() - wall) * 1e6)
                self._caused = None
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

    # --- the measured loop ----------------------------------------------------------------
    def _body_readings(self, time_us: int) -> np.ndarray | None:
        """An autopilot's readings (``aero.readings``) of the CG now: position and velocity
        from the mocap estimate (NED), attitude and rates from the autopilot's ATTITUDE."""
        v = self.vehicle
        st = v.state if v is not None else None
        if st is None or st.euler_rad is None or st.rates_frd_radps is None:
            return None
        e = self.onboard.estimator.estimate(time_us)
        if not e.initialised:
            return None
        r = self._readings
        r[0:3] = world_to_ned(e.position_m)
        r[3:6] = world_to_ned(e.velocity_mps)
        r[6:9] = st.euler_rad
        r[9:12] = st.rates_frd_radps
        return r

    def _measured_tick(self, frames, mode: str) -> None:
        ob, sup = self.onboard, self.support
        ob.sense(frames, None)  # the accelerometer went in as it came (step)
        due = ob.policy_due
        readings = self._body_readings(self.time_us) if (due or sup is not None) else None
        stand = mode != "walk" or readings is None
        if sup is not None and readings is not None:
            v = self.vehicle
            if not sup.started and v is not None and v.state.armed and self._mocap_ok_us:
                sup.start(readings)
            if sup.started:
                self._support_out = sup.update(readings, stand=stand)
        if due:
            ob.observe(
                self.time_us,
                stand=stand,
                readings=readings,
                yaw_ref_rad=sup.yaw_hold_ned if sup is not None else 0.0,
            )
            ob.decide()
            # the step a frame causes: the first after it came (an older one caused another)
            if self._frame_in is not None and self._frame_in != self._frame_used:
                self._caused = self._frame_used = self._frame_in
        self._targets[:] = ob.output(stand)

    def _send_support(self, now_us: int, mode: str) -> None:
        """The walking mode's attitude and thrust to the autopilot, at ``support.rate_hz``,
        while the mocap is fresh and the hover thrust known."""
        sup, v, hw = self.support, self.vehicle, self.hw
        assert sup is not None and v is not None and hw.support is not None
        if not sup.started or mode == "killed" or now_us < self._t["support"]:
            return
        ok = self._mocap_ok_us
        if ok is None or (now_us - ok) * 1e-6 > hw.mocap.timeout_s:
            return  # mocap lost: no setpoints, the autopilot's timeout holds it
        hover = hw.support.hover_thrust or v.state.hover_thrust
        if hover is None:
            return
        self._t["support"] = _next(self._t["support"], hw.support.rate_hz, now_us)
        q, thrust_n = self._support_out
        v.send_attitude_target(now_us, q, sup.normalised(thrust_n, hover))
        self.c.attitude_targets += 1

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
