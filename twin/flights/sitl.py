"""``twin sitl``: the twin served as a MAVLink vehicle (``bridge.mavlink``), paced to the wall
clock, the onboard loop walking the legs whenever the robot moves at the floor.

One physics step: the vehicle reads its links and runs its guidance on the robot's state (the
autopilot's readings, the legs, the onboard estimate) and gives a target; arming and
disarming reach the twin; the autopilot flies the target and the plant steps.  The run folder
gets the time series, ``flight.tlog`` (every message both ways) and ``summary.json``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from aero.config import ControllerConfig
from aero.controller import Mode
from aero.readings import Readings
from bridge.config import SitlConfig
from bridge.mavlink.guidance import Target
from bridge.mavlink.link import passphrase_key
from bridge.mavlink.vehicle import HOVER_THRUST_PARAM, Param, Telemetry, Vehicle
from twin.clock import Pacer
from twin.config import default_config, load
from twin.errors import InputError
from twin.onboard.imu import ImuModel
from twin.robot import Robot

_US = 1_000_000
# how often the estimator's health (stale, initialised) is read for the vehicle: it predicts
# the filter forward, too dear for every physics step
_HEALTH_HZ = 10
# the vehicle's accelerometer (HIGHRES_IMU): its own random stream of the seed, beside the
# mocap's, the robot's IMU's and the servo readout's (twin.robot, twin.onboard)
VEHICLE_IMU_STREAM = 3

# The autopilot's gains as each personality names them, where the meaning and the unit are
# the autopilot's own (ArduCopter's PSC_*/ATC_ANG_*, PX4's MPC_*/MC_*_P: m/s^2 per m/s, 1/s).
# The rate loop's gains are angular accelerations per rate error (aero/config.py), not the
# autopilots' normalised torques, so they keep the twin's names (TWIN_RATE_<axis>_<term>).
_AXES = ("R", "P", "Y")
_COMMON = {
    **{
        f"TWIN_RATE_{a}_{t.upper()}": ("rate", t, k, 1.0)
        for k, a in enumerate(_AXES)
        for t in ("p", "i", "d")
    },
    **{f"TWIN_RATE_{a}_IMAX": ("rate", "i_limit_radps2", k, 1.0) for k, a in enumerate(_AXES)},
}
CONTROLLER_PARAMS: dict[str, dict[str, tuple[str, str, int | None, float]]] = {
    # name -> (section, field, index or None, scale: parameter = scale * config value)
    "arducopter": {
        "PSC_POSXY_P": ("position", "p_xy", None, 1.0),
        "PSC_POSZ_P": ("position", "p_z", None, 1.0),
        "PSC_VELXY_P": ("velocity", "p_xy", None, 1.0),
        "PSC_VELXY_I": ("velocity", "i_xy", None, 1.0),
        "PSC_VELXY_D": ("velocity", "d_xy", None, 1.0),
        "PSC_VELZ_P": ("velocity", "p_z", None, 1.0),
        "PSC_VELZ_I": ("velocity", "i_z", None, 1.0),
        "ATC_ANG_RLL_P": ("attitude", "p", 0, 1.0),
        "ATC_ANG_PIT_P": ("attitude", "p", 1, 1.0),
        "ATC_ANG_YAW_P": ("attitude", "p", 2, 1.0),
        "ANGLE_MAX": ("limits", "max_tilt_deg", None, 100.0),  # centidegrees
        **_COMMON,
    },
    "px4": {
        "MPC_XY_P": ("position", "p_xy", None, 1.0),
        "MPC_Z_P": ("position", "p_z", None, 1.0),
        "MPC_XY_VEL_P_ACC": ("velocity", "p_xy", None, 1.0),
        "MPC_XY_VEL_I_ACC": ("velocity", "i_xy", None, 1.0),
        "MPC_XY_VEL_D_ACC": ("velocity", "d_xy", None, 1.0),
        "MPC_Z_VEL_P_ACC": ("velocity", "p_z", None, 1.0),
        "MPC_Z_VEL_I_ACC": ("velocity", "i_z", None, 1.0),
        "MPC_Z_VEL_D_ACC": ("velocity", "d_z", None, 1.0),
        "MC_ROLL_P": ("attitude", "p", 0, 1.0),
        "MC_PITCH_P": ("attitude", "p", 1, 1.0),
        "MC_YAW_P": ("attitude", "p", 2, 1.0),
        "MC_YAW_WEIGHT": ("attitude", "yaw_weight", None, 1.0),
        "MC_ROLLRATE_MAX": ("rate", "max_rate_dps", 0, 1.0),
        "MC_PITCHRATE_MAX": ("rate", "max_rate_dps", 1, 1.0),
        "MC_YAWRATE_MAX": ("rate", "max_rate_dps", 2, 1.0),
        "MPC_TILTMAX_AIR": ("limits", "max_tilt_deg", None, 1.0),
        **_COMMON,
    },
}


def load_sitl(path: Path | None = None) -> SitlConfig:
    return load(Path(path) if path is not None else default_config("sitl.yaml"), SitlConfig)


def controller_params(twin: Robot, personality: str) -> dict[str, Param]:
    """The autopilot's gains as parameters; setting one retunes the flying controller (a value
    the controller's config refuses is refused)."""
    fc = twin.fc
    params: dict[str, Param] = {}
    for name, (section, key, index, scale) in CONTROLLER_PARAMS[personality].items():

        def read(section=section, key=key, index=index) -> float:
            v = getattr(getattr(fc.cfg, section), key)
            return float(v if index is None else v[index])

        def apply(value: float, section=section, key=key, index=index, scale=scale):
            data = fc.cfg.model_dump()
            v = value / scale
            if index is None:
                data[section][key] = v
            else:
                data[section][key] = list(data[section][key])
                data[section][key][index] = v
            try:
                cfg = ControllerConfig.model_validate(data)
            except ValidationError:
                return None
            fc.retune(cfg)
            return value

        params[name] = Param(read() * scale, apply)
    return params


class Sitl:
    """The twin and its MAVLink vehicle on one clock."""

    def __init__(
        self,
        twin: Robot,
        cfg: SitlConfig,
        *,
        tlog: Path | None,
        key: bytes | None = None,
        log: Callable[[str], None] = lambda _m: None,
    ):
        self.twin, self.cfg = twin, cfg
        # servo targets from outside the robot's computer (a servo bus in the loop,
        # twin.flights.hil): replace the onboard loop's while set
        self.servos: np.ndarray | None = None
        twin.disarm()  # on the rig, motors off, until a ground station arms it
        # a served vehicle runs for hours: the estimator keeps no per-frame log (36 MB an hour)
        twin.onboard.estimator.nis_log = None
        home = Readings(twin.plant.readings()).position_ned_m
        self._home_d = home[2]
        params = controller_params(twin, cfg.personality)
        if cfg.personality == "px4":
            params["MIS_TAKEOFF_ALT"] = Param(
                cfg.guidance.takeoff_alt_m, lambda v: v if v > 0 else None
            )
        else:
            # ArduCopter's default 0: SET_ATTITUDE_TARGET's thrust is a climb rate; bit 3 (8)
            # makes it a thrust, which is what the bridge sends
            params["GUID_OPTIONS"] = Param(0.0, lambda v: v if v == int(v) and v >= 0 else None)
        # the hover thrust as the autopilot learns it (PX4 MPC_THR_HOVER, ArduCopter
        # MOT_THST_HOVER): the robot's weight over the most the rotors give at the start
        r0 = Readings(twin.plant.readings())
        hover = twin.weight_n() / twin.fc.max_collective_thrust_n(r0.battery_v, r0.battery_a)
        params[HOVER_THRUST_PARAM[cfg.personality]] = Param(
            hover, lambda v: v if 0.0 < v < 1.0 else None
        )
        imu_cfg = twin.setup.estimation.imu
        self._imu = (
            ImuModel(imu_cfg, np.random.default_rng((twin.seed, VEHICLE_IMU_STREAM)))
            if imu_cfg is not None
            else None
        )
        self.vehicle = Vehicle(
            cfg,
            params,
            dt_us=twin.dt_us,
            home_ned_m=home,
            tlog=tlog,
            key=key,
            log=log,
            weight_n=twin.weight_n(),
            imu_noise=self._imu_noise if self._imu is not None else None,
        )
        self._health_every = twin.setup.ticks(_HEALTH_HZ, "sitl health check rate")
        self._estimator_ok = False
        self.tel = Telemetry(battery_cells=twin.plant.quad.battery_cells())
        self.busy_s = 0.0
        self.steps = 0

    def _imu_noise(self, time_us: int, frd: tuple[float, float, float]):
        """The vehicle's accelerometer part on an exact mean specific force (FRD)."""
        assert self._imu is not None
        f = self._imu.read(time_us, np.array([frd[0], -frd[1], -frd[2]]), (1.0, 0.0, 0.0, 0.0))
        x, y, z = f.specific_force_flu_mps2.tolist()
        return (x, -y, -z)

    def telemetry(self) -> Telemetry:
        """The robot as the vehicle sees it: the autopilot's readings, the legs, the estimate."""
        twin, tel = self.twin, self.tel
        r = Readings(twin.plant.readings())
        tel.time_us = twin.time_us
        tel.position_ned_m = r.position_ned_m
        tel.velocity_ned_mps = r.velocity_ned_mps
        tel.euler_rad = r.euler_rad
        tel.rates_frd_radps = r.rates_frd_radps
        tel.battery_v, tel.battery_a = r.battery_v, r.battery_a
        if twin.state is not None:  # the last tick's accelerometer, the mean over it (FLU)
            fx, fy, fz = twin.plant.imu_reading()[twin.plant.imu_row_force_at :][:3].tolist()
            tel.specific_force_frd_mps2 = (fx, -fy, -fz)
        if self.steps % self._health_every == 0:
            est = twin.onboard.estimator.estimate(twin.time_us)
            self._estimator_ok = bool(est.initialised and not est.stale)
            tel.estimator_initialised = bool(est.initialised)
            state = twin.state
            if state is not None:
                tel.battery_soc = float(state.battery_soc)
                tel.joint_angles_rad = tuple(state.joint_angles_rad.tolist())
                tel.motor_duties = tuple(twin.duties)
            tel.servo_targets_rad = tuple(float(v) for v in twin.servos)
            tel.throttle = sum(tel.motor_duties) / len(tel.motor_duties)
            tel.v_forward_est_mps = float(twin.v_forward_est)
            std = twin.v_forward_std
            tel.v_forward_std_mps = float(std) if math.isfinite(std) else -1.0
        tel.estimator_ok = self._estimator_ok
        return tel

    def step(self) -> Target:
        twin, vehicle = self.twin, self.vehicle
        target = vehicle.step(self.telemetry())
        if vehicle.armed and not twin.armed:
            twin.arm()
        elif not vehicle.armed and twin.armed:
            twin.disarm()
        sp = twin.sp
        sp.position_ned_m = tuple(target.position_ned_m)
        sp.velocity_ned_mps = tuple(target.velocity_ned_mps)
        sp.yaw_rad = target.yaw_rad
        if target.attitude_rad is not None:
            # attitude and thrust from outside (SET_ATTITUDE_TARGET): the autopilot's attitude
            # loop on them; the legs' state is the outside's, the vehicle takes them as walking
            sp.mode = Mode.ATTITUDE
            sp.roll_rad, sp.pitch_rad, sp.yaw_rad = target.attitude_rad
            sp.thrust_n = target.thrust_n
            # the land detector's ground contact (PX4's): at the floor and not moving, the
            # rate integrators held against the ground's friction as the twin's own autopilot
            r = Readings(twin.plant.readings())
            g = self.cfg.guidance
            ground = (
                self._home_d - r.position_ned_m[2] < g.walk_band_m
                and math.hypot(*r.velocity_ned_mps[:2]) < g.arrived_speed_mps
            )
            twin.step_setpoint(sp, stand=False, ground=ground, servos=self.servos)
        else:
            sp.mode, sp.thrust_n = Mode.POSITION, None
            twin.step_setpoint(sp, stand=target.stand, ground=target.ground, servos=self.servos)
        self.steps += 1
        return target

    def run(
        self,
        duration_s: float | None,
        *,
        realtime: bool = True,
        speedup: float = 1.0,
        should_stop: Callable[[], bool] = lambda: False,
        on_step: Callable[[Sitl, Target], None] | None = None,
    ) -> dict[str, Any]:
        """Fly until ``duration_s`` of simulated time (None: until ``should_stop``), paced to
        the wall clock when ``realtime``, ``speedup`` times faster than it (ArduPilot's
        ``--speedup``, PX4's ``PX4_SIM_SPEED_FACTOR``); returns the run's figures."""
        twin = self.twin
        pacer = Pacer(realtime=realtime, check_every_s=0.05)
        pacer.restart()
        dt_s = twin.dt_s
        end_us = None if duration_s is None else round(duration_s * _US)
        t0 = twin.time_us
        busy = 0.0
        perf = time.perf_counter
        while (end_us is None or twin.time_us - t0 < end_us) and not should_stop():
            start = perf()
            target = self.step()
            if on_step is not None:
                on_step(self, target)
            busy += perf() - start
            pacer.tick((twin.time_us - t0) * 1e-6 / speedup)
        wall = pacer.elapsed_s()
        sim = (twin.time_us - t0) * 1e-6
        self.busy_s += busy
        v = self.vehicle
        lat = np.array(v.counters.setpoint_latency_us or [0])
        return {
            "sim_s": sim,
            "wall_s": wall,
            "realtime_factor": sim / wall if wall > 0 else math.inf,
            # how much faster than real time the loop could run: its busy time per sim second
            "headroom": sim / busy if busy > 0 else math.inf,
            "fell_behind": pacer.fell_behind,
            "physics_step_s": dt_s,
            "messages_sent": dict(sorted(v.sent.items())),
            "sent_hz": {k: n / wall for k, n in sorted(v.sent.items())} if wall > 0 else {},
            "messages_received": v.counters.received,
            "bad_frames": v.counters.bad,
            "wrong_target": v.counters.wrong_target,
            "rejected_unsigned": v.counters.rejected_unsigned,
            "commands": dict(sorted(v.counters.commands.items())),
            "setpoint_latency_us": {
                "n": len(v.counters.setpoint_latency_us),
                "p50": float(np.percentile(lat, 50)),
                "p95": float(np.percentile(lat, 95)),
                "max": float(lat.max()),
                "poll_period_us": _US / self.cfg.links.poll_hz,
            },
            "mode": v.mode,
            "armed": v.armed,
        }

    def close(self) -> None:
        self.vehicle.close()


def signing_key(cfg: SitlConfig, source: Path, override: Path | None) -> bytes | None:
    """The signing key from ``--signing-key FILE`` or the config's passphrase file."""
    path = override if override is not None else cfg.signing.passphrase_file
    if path is None:
        return None
    path = Path(path)
    if not path.is_absolute() and override is None:
        path = source.parent / path
    what = "--signing-key" if override is not None else f"{source}: signing.passphrase_file"
    return key_from_file(path, what)


def key_from_file(path: Path, what: str = "--signing-key") -> bytes:
    """The MAVLink 2 signing key of the passphrase in ``path`` (one line of ASCII, as MAVProxy's
    ``signing key``); ``what`` names it in the one-line error."""
    if not path.is_file():
        raise InputError(f"{what}: {path} not found")
    text = path.read_text().strip()
    if not text or not text.isascii():
        raise InputError(f"{path}: the signing passphrase must be one line of ASCII")
    return passphrase_key(text)
