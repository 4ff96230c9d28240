"""``twin sitl --physics-for ardupilot``: the twin as ArduPilot SITL's physics, through its JSON
interface (``bridge.ardupilot_json``).  ArduPilot is the autopilot; the twin is the plant, the
mocap model and the onboard loop.

One servo packet, one frame: its PWMs become the plant's four ESC duties (``motors`` of
``configs/ardupilot.yaml``: pwm_min..pwm_max to 0..1, ArduCopter's quad-X motor n on SERVOn to
the plant rotor it names, checked against the rotor's place and spin); the plant steps the
frame's time (1 / frame_rate, a whole number of physics steps) with the onboard loop running
every step; the reply is the state after it.

What the legs do: the onboard loop walks them (mocap -> estimator -> policy -> servo targets)
when the robot moves forward at the floor: the ground rig has let go, the hip is less than
``legs.walk_band_m`` above the ride height (the feet down), the onboard estimate of the
forward speed is above ``legs.walk_speed_mps`` and the body is tilted less than
``legs.walk_max_tilt_deg`` (not fallen over).  Otherwise they stand in the zero posture
(on the rig, hovering, flying).  A biped cannot stand with its rotors off, so the ground rig
(``twin.cosim.scene``) holds the airframe from the start until the rotors lift
``rig.release_thrust_fraction`` of the robot's weight, and again when ArduPilot's motors are
all at pwm_min (disarmed) with a foot on the ground, as ``twin sitl``'s vehicle holds a
disarmed robot (motors off in the air, it falls until a foot touches).

The reply's timestamp, pose, velocity and gyro are the plant's at the end of the frame; the
accelerometer is MuJoCo's of the frame's last physics step (the plant solves it with the step,
so it is one physics step, 1 ms, older), as the twin's IMU model reads it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from aero.frames import flu_to_frd, quat_body_z
from aero.readings import Readings
from bridge.ardupilot_json import FdmState, JsonPhysicsServer, ServoPacket
from bridge.config import ArduPilotJsonConfig
from twin.clock import divider
from twin.config import default_config, load
from twin.errors import InputError
from twin.robot import Robot

_US = 1_000_000
_MIN_COS_TILT = 1e-3  # the down axis this close to level: the rangefinder sees no ground


def load_ardupilot(path: Path | None = None) -> tuple[ArduPilotJsonConfig, Path]:
    source = Path(path) if path is not None else default_config("ardupilot.yaml")
    return load(source, ArduPilotJsonConfig), source


def param_file(cfg: ArduPilotJsonConfig, source: Path) -> Path:
    """The ArduPilot parameter file the config names (relative to the config's folder)."""
    p = Path(cfg.param_file)
    p = p if p.is_absolute() else source.parent / p
    if not p.is_file():
        raise InputError(f"{source}: param_file: {p} not found")
    return p


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def check_motor_map(cfg: ArduPilotJsonConfig, twin: Robot, source: Path) -> None:
    """ArduPilot's frame against the plant: every motor once, every rotor once, each motor on
    the rotor at its bearing turning its way; bad input naming the key otherwise."""
    m = cfg.motors
    if m.pwm_max_us <= m.pwm_min_us:
        raise InputError(
            f"{source}: motors.pwm_max_us: {m.pwm_max_us} must be above pwm_min_us {m.pwm_min_us}"
        )
    params = twin.plant.quad.params
    for key, values in (
        ("motor", [f.motor for f in m.frame]),
        ("channel", [f.channel for f in m.frame]),
        ("rotor", [f.rotor for f in m.frame]),
    ):
        if len(set(values)) != len(values):
            raise InputError(f"{source}: motors.frame: {key} {values} must all differ")
    for k, f in enumerate(m.frame):
        x, y = params.rotor_xy_frd_m[f.rotor]
        bearing = math.degrees(math.atan2(y, x))  # FRD: from the nose, clockwise
        if abs(_wrap_deg(bearing - f.bearing_deg)) > m.bearing_tolerance_deg:
            raise InputError(
                f"{source}: motors.frame[{k}].rotor: motor {f.motor} is at {f.bearing_deg:g} deg "
                f"but the plant's rotor {f.rotor} is at {bearing:.0f} deg"
            )
        spin = "ccw" if params.rotor_ccw[f.rotor] else "cw"
        if spin != f.spin:
            raise InputError(
                f"{source}: motors.frame[{k}].spin: motor {f.motor} turns {f.spin} but the "
                f"plant's rotor {f.rotor} turns {spin}"
            )


class ArduPilotPhysics:
    """The twin stepped on ArduPilot's servo packets (``step``), reset on its restarts."""

    def __init__(self, twin: Robot, cfg: ArduPilotJsonConfig, source: Path):
        check_motor_map(cfg, twin, source)
        self.twin, self.cfg = twin, cfg
        # a served twin runs for hours: the estimator keeps no per-frame log
        twin.onboard.estimator.nis_log = None
        frame = cfg.motors.frame
        self._channels = [f.channel - 1 for f in frame]
        self._rotors = [f.rotor for f in frame]
        self._last_channel = max(self._channels)
        self.source = source
        self._pwm_min = float(cfg.motors.pwm_min_us)
        self._pwm_span = float(cfg.motors.pwm_max_us - cfg.motors.pwm_min_us)
        self._release_n = cfg.rig.release_thrust_fraction * twin.weight_n()
        self._ride_m = twin.setup.twin.coupling.ride_height_m
        self._cos_max_tilt = math.cos(math.radians(cfg.legs.walk_max_tilt_deg))
        self._duties = [0.0, 0.0, 0.0, 0.0]
        self._rates: dict[int, int] = {}
        self.frame_rate_hz: int | None = None
        self.stand = True
        self.physics_steps = 0  # over every restart
        self.walking_steps = 0
        self.free_steps = 0  # the rig not holding
        self.max_height_m = 0.0  # the CG above the ground
        self.reset()

    def reset(self) -> None:
        """A standing start on the rig, the onboard loop and the mocap from the seed again."""
        twin = self.twin
        twin.reset()
        twin.plant.hold(True)
        self.held = True
        self.stand = True

    # --- one frame ---------------------------------------------------------------------------
    def duties(self, pwm_us) -> list[float]:
        """ESC duties in the plant's rotor order from ArduPilot's channels (0 us: not
        output, off)."""
        d = self._duties
        lo, span = self._pwm_min, self._pwm_span
        if len(pwm_us) <= self._last_channel:
            raise InputError(
                f"{self.source}: motors.frame: channel {self._last_channel + 1} is not in "
                f"ArduPilot's {len(pwm_us)}-channel packets (SERVO_32_ENABLE 1 sends 32)"
            )
        for ch, rotor in zip(self._channels, self._rotors, strict=True):
            p = pwm_us[ch]
            d[rotor] = 0.0 if p == 0 else min(1.0, max(0.0, (p - lo) / span))
        return d

    def steps_per_frame(self, frame_rate_hz: int) -> int:
        n = self._rates.get(frame_rate_hz)
        if n is None:
            try:
                n = divider(
                    frame_rate_hz, self.twin.dt_us, "frame_rate", "ArduPilot's servo packet"
                )
            except InputError as exc:
                raise InputError(
                    f"{exc} (ArduPilot's SIM_RATE_HZ: configs/ardupilot/twin-quadx.parm sets 1000)"
                ) from None
            self._rates[frame_rate_hz] = n
        self.frame_rate_hz = frame_rate_hz
        return n

    def step(self, pkt: ServoPacket) -> FdmState:
        """Step the plant one frame on the packet's PWMs; the state after it."""
        n = self.steps_per_frame(pkt.frame_rate_hz)
        duties = self.duties(pkt.pwm_us)
        twin, plant = self.twin, self.twin.plant
        off = not any(duties)
        for _ in range(n):
            st = twin.state
            if off and not self.held and (st is None or st.foot_contacts.any()):
                plant.hold(True)  # disarmed on its feet: the rig takes it where it stands
                self.held = True
            elif self.held and not off and st is not None:
                if st.airframe_wrench_flu[2] >= self._release_n:
                    plant.hold(False)
                    self.held = False
            walk = (
                not self.held
                and st is not None
                and st.hip_position_m[2] - self._ride_m < self.cfg.legs.walk_band_m
                and twin.v_forward_est > self.cfg.legs.walk_speed_mps
                and quat_body_z(st.quat)[2] > self._cos_max_tilt  # cos(tilt)
            )
            self.stand = not walk
            st = twin.step_duties(duties, stand=self.stand)
            self.physics_steps += 1
            self.walking_steps += walk
            self.free_steps += not self.held
        return self.fdm()

    def fdm(self) -> FdmState:
        """The robot now, as SIM_JSON reads it."""
        twin = self.twin
        r = Readings(twin.plant.readings())
        st = twin.state
        accel = flu_to_frd(st.specific_force_flu_mps2) if st is not None else (0.0, 0.0, -9.80665)
        height = r.height_m
        self.max_height_m = max(self.max_height_m, height)
        rng = None
        rf = self.cfg.rangefinder
        if rf.enabled:
            c = r.tilt_cos
            rng = height / c if c > _MIN_COS_TILT else rf.max_m
            rng = min(max(rng, 0.0), rf.max_m)
        rpm = None
        if st is not None:
            rotor_rpm = st.rotor_rpm
            rpm = tuple(
                float(rotor_rpm[f.rotor])
                for f in sorted(self.cfg.motors.frame, key=lambda f: f.motor)
            )
        return FdmState(
            timestamp_s=twin.time_us / _US,
            gyro_frd_radps=r.rates_frd_radps,
            accel_frd_mps2=tuple(float(v) for v in accel),  # type: ignore[arg-type]
            position_ned_m=r.position_ned_m,
            velocity_ned_mps=r.velocity_ned_mps,
            euler_rad=r.euler_rad,
            rangefinder_m=rng,
            motor_rpm=rpm,
        )


def serve(
    physics: ArduPilotPhysics,
    server: JsonPhysicsServer,
    *,
    duration_s: float | None,
    poll_s: float,
    should_stop: Callable[[], bool] = lambda: False,
    on_poll: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Answer ArduPilot until ``duration_s`` of simulated time has been stepped (None: until
    ``should_stop``); returns the run's figures.  Lockstep: the physics waits for packets."""
    end_steps = None if duration_s is None else round(duration_s * _US / physics.twin.dt_us)
    wall0 = time.perf_counter()
    first_packet_wall: float | None = None
    while not should_stop() and (end_steps is None or physics.physics_steps < end_steps):
        if server.serve_once(poll_s) and first_packet_wall is None:
            first_packet_wall = time.perf_counter()
        if on_poll is not None:
            on_poll()
    wall = time.perf_counter() - wall0
    return figures(physics, server, wall, first_packet_wall)


def figures(
    physics: ArduPilotPhysics,
    server: JsonPhysicsServer,
    wall_s: float,
    first_packet_wall: float | None,
) -> dict[str, Any]:
    c = server.counters
    dt = physics.twin.dt_s
    sim = physics.physics_steps * dt
    served = time.perf_counter() - first_packet_wall if first_packet_wall is not None else 0.0
    return {
        "sim_s": sim,
        "wall_s": wall_s,
        # simulated time over the wall time since ArduPilot's first packet: ArduPilot paces it
        "realtime_factor": sim / served if served > 0 else 0.0,
        "physics_step_s": dt,
        "frame_rate_hz": physics.frame_rate_hz,
        "packets": c.packets,
        "packets_16ch": c.by_channels[16],
        "packets_32ch": c.by_channels[32],
        "frames": c.frames,
        "repeated_frames": c.repeated,
        "restarts": c.restarts,
        "lost_frames": c.lost,
        "bad_packets": dict(c.bad),
        "peer": f"{server.peer[0]}:{server.peer[1]}" if server.peer else None,
        "walking_s": physics.walking_steps * dt,
        "off_rig_s": physics.free_steps * dt,
        "max_height_m": physics.max_height_m,
        "held_at_end": physics.held,
        "battery_v": Readings(physics.twin.plant.readings()).battery_v,
    }
