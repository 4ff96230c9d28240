"""Recorded data for tuning the velocity estimator, by what it is: a twin run folder, an
OptiTrack Motive CSV export, a MAVLink telemetry log (tlog), or a plain CSV of time and
position.  Each loads into one :class:`Recording`: the mocap frames, the truth where there is
one, the accelerometer where there is one.  Bad input raises ``InputError`` naming the file and
what is wrong.
"""

from __future__ import annotations

import csv
import json
import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from aero.frames import (
    euler_to_quat,
    flu_to_frd,
    frd_to_flu,
    ned_to_world,
    quat_ned_to_world,
    quat_world_to_ned,
    quat_yaw,
    world_to_ned,
    yaw_many,
    yaw_ned_to_world,
)
from twin.errors import InputError
from twin.motive import read_motive_csv
from twin.onboard.imu import IMU_STREAM, ImuConfig, ImuModel, ImuSample
from twin.onboard.mocap import MocapConfig, MocapFrame, simulate

_US_PER_S = 1_000_000


@dataclass
class Recording:
    """Mocap frames (capture order) with, where known, the true body path (``truth_*``, at
    ``truth_times_us``) and the accelerometer.  ``latency_us``: the stream's latency (frames
    arrive that long after capture; 0 for a recorded take, whose frames are all known)."""

    kind: str
    path: Path
    frames: list[MocapFrame]
    truth_times_us: np.ndarray | None = None
    truth_position_m: np.ndarray | None = None
    truth_velocity_mps: np.ndarray | None = None
    imu: list[ImuSample] = field(default_factory=list)
    mocap: MocapConfig | None = None  # the mocap model that made the frames (twin runs)
    # the step in which the body's velocity changed: a twin run's physics step, 0 for a real
    # body (the IMU-aided filter's estimator.imu.motion_step_s)
    motion_step_s: float = 0.0

    @property
    def has_truth(self) -> bool:
        return self.truth_times_us is not None

    @property
    def duration_s(self) -> float:
        if not self.frames:
            return 0.0
        return (self.frames[-1].capture_time_us - self.frames[0].capture_time_us) / _US_PER_S


def load(source: Path) -> Recording:
    """Load ``source`` by what it is: a folder with ``flight.csv`` and ``config.yaml`` (a twin
    run), a ``.tlog``, or a ``.csv`` (Motive's export if its first cell says ``Format
    Version``, else plain ``time,x,y,z``)."""
    source = Path(source)
    if not source.exists():
        raise InputError(f"{source}: not found")
    if source.is_dir():
        return load_twin_run(source)
    suffix = source.suffix.lower()
    if suffix == ".tlog":
        return load_tlog(source)
    if suffix == ".csv":
        with source.open(newline="") as f:
            first = f.readline()
        if first.startswith("Format Version"):
            return load_motive_csv(source)
        return load_plain_csv(source)
    raise InputError(
        f"{source}: not a source I know (a twin run folder, a Motive .csv, a .tlog, or a plain"
        " .csv of time,x,y,z)"
    )


# -- a twin run ----------------------------------------------------------------------------------
def load_twin_run(folder: Path) -> Recording:
    """A ``twin fly`` run folder.  With the CG's path in ``physics.npz`` (runs since issue 11):
    the truth is the CG at every physics step, the mocap stream and the accelerometer readings
    are the run's mocap and IMU models (its ``config.yaml``) applied to it with the run's seed,
    which gives the very stream the flight's estimator saw.  Older runs: the hip's path of
    ``flight.csv`` at the log rate is the truth and the stream (the hip differs from the CG by
    the airframe's rotation about it), no accelerometer."""
    flight, config = folder / "flight.csv", folder / "config.yaml"
    for p in (flight, config):
        if not p.is_file():
            raise InputError(f"{folder}: not a twin run folder ({p.name} not found)")
    try:
        cfg = yaml.safe_load(config.read_text())
        mocap = MocapConfig.model_validate(cfg["estimation"]["mocap"])
        imu_cfg = (
            ImuConfig.model_validate(cfg["estimation"]["imu"])
            if "imu" in cfg["estimation"]
            else None
        )
    except Exception as exc:  # noqa: BLE001 - any failure here is a bad run folder
        raise InputError(f"{config}: estimation: cannot read ({exc})") from None
    seed = 0
    summary = folder / "summary.json"
    if summary.is_file():
        seed = int(json.loads(summary.read_text()).get("seed", 0))
    physics = folder / "physics.npz"
    if physics.is_file():
        with np.load(physics) as z:
            arrays = {k: z[k] for k in z.files}
        if "cg_pos_m" in arrays:
            n = len(arrays["cg_pos_m"])
            dt_us = round(float(arrays["dt_s"]) * _US_PER_S)
            times_us = np.arange(n, dtype=np.int64) * dt_us
            pos, vel, quat = arrays["cg_pos_m"], arrays["cg_vel_mps"], arrays["cg_quat"]
            frames = simulate(times_us, pos, yaw_many(quat), mocap, np.random.default_rng(seed))
            imu: list[ImuSample] = []
            if imu_cfg is not None:
                model = ImuModel(imu_cfg, np.random.default_rng((seed, IMU_STREAM)))
                acc = arrays["accel_flu_mps2"]
                imu = [model.read(int(times_us[k]), acc[k], quat[k]) for k in range(n - 1)]
            return Recording(
                "twin run", folder, frames, times_us, pos, vel, imu, mocap,
                motion_step_s=float(arrays["dt_s"]),
            )  # fmt: skip
    cols = _read_columns(flight, ["t_s", "hip_x_m", "hip_y_m", "hip_z_m", "vel_x_mps",
                                  "vel_y_mps", "vel_z_mps", "yaw_rad"])  # fmt: skip
    times_us = np.round(cols["t_s"] * _US_PER_S).astype(np.int64)
    pos = np.stack([cols["hip_x_m"], cols["hip_y_m"], cols["hip_z_m"]], axis=1)
    vel = np.stack([cols["vel_x_mps"], cols["vel_y_mps"], cols["vel_z_mps"]], axis=1)
    frames = simulate(times_us, pos, cols["yaw_rad"], mocap, np.random.default_rng(seed))
    return Recording("twin run (hip path)", folder, frames, times_us, pos, vel, mocap=mocap)


def _read_columns(path: Path, names: list[str]) -> dict[str, np.ndarray]:
    with path.open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise InputError(f"{path}: empty")
        missing = [n for n in names if n not in header]
        if missing:
            raise InputError(f"{path}: columns {', '.join(missing)} not found")
        idx = [header.index(n) for n in names]
        rows = [[float(r[i]) for i in idx] for r in reader if r]
    if not rows:
        raise InputError(f"{path}: no data rows")
    data = np.array(rows)
    return {n: data[:, k] for k, n in enumerate(names)}


# -- OptiTrack Motive CSV ------------------------------------------------------------------------
def load_motive_csv(path: Path, body: str | None = None) -> Recording:
    """A Motive CSV export (:func:`twin.motive.read_motive_csv`); ``body``: the rigid body's
    name (default: the first)."""
    return Recording("Motive CSV", path, read_motive_csv(path, body))


# -- plain CSV -------------------------------------------------------------------------------------
def load_plain_csv(path: Path) -> Recording:
    """A CSV of ``time,x,y,z`` (s and m, the twin's world frame; a header row is optional);
    an empty or NaN position is a frame where the body was not tracked."""
    frames = []
    last = np.zeros(3)
    with path.open(newline="") as f:
        for n, r in enumerate(csv.reader(f)):
            if not r:
                continue
            if len(r) < 4:
                raise InputError(f"{path}: line {n + 1}: need time,x,y,z (got {len(r)} columns)")
            try:
                t = float(r[0])
            except ValueError:
                if n == 0:
                    continue  # the header
                raise InputError(f"{path}: line {n + 1}: time {r[0]!r} is not a number") from None
            try:
                p = np.array([float(c) if c.strip() else math.nan for c in r[1:4]])
            except ValueError:
                raise InputError(f"{path}: line {n + 1}: position is not numbers") from None
            valid = bool(np.isfinite(p).all())
            if valid:
                last = p
            t_us = round(t * _US_PER_S)
            if frames and t_us <= frames[-1].capture_time_us:
                raise InputError(f"{path}: line {n + 1}: time does not increase")
            frames.append(MocapFrame(t_us, t_us, last.copy(), 0.0, valid, False))
    if len(frames) < 3:
        raise InputError(f"{path}: fewer than 3 frames")
    yaws = _heading_from_path(frames)
    frames = [MocapFrame(f.capture_time_us, f.arrival_time_us, f.position_m, y, f.valid, False)
              for f, y in zip(frames, yaws, strict=True)]  # fmt: skip
    return Recording("plain CSV", path, frames)


def _heading_from_path(frames: list[MocapFrame]) -> list[float]:
    """No attitude in a plain CSV: the heading is the path's overall direction over the
    ground (forward velocity is along it)."""
    p = np.array([f.position_m for f in frames if f.valid])
    d = p[-1] - p[0] if len(p) > 1 else np.zeros(3)
    yaw = math.atan2(d[1], d[0]) if np.hypot(d[0], d[1]) > 0 else 0.0
    return [yaw] * len(frames)


# -- MAVLink tlog ----------------------------------------------------------------------------------
def load_tlog(path: Path) -> Recording:
    """A MAVLink telemetry log (MAVProxy/QGroundControl ``.tlog``: each message after its
    8-byte big-endian receive time in us), read with pymavlink: mocap from ``ATT_POS_MOCAP``
    (or ``VISION_POSITION_ESTIMATE``), NED, to the twin's world; the accelerometer from
    ``HIGHRES_IMU`` (or ``SCALED_IMU``, mG), FRD to FLU, with the latest ``ATTITUDE`` or
    ``ATTITUDE_QUATERNION`` (FRD to NED, to FLU to world).
    Frames are timed by their ``time_usec``; their arrival by the log's receive time."""
    from pymavlink import mavutil

    try:
        mlog = mavutil.mavlink_connection(str(path), dialect="common")
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"{path}: cannot open as a tlog ({exc})") from None
    frames: list[MocapFrame] = []
    imu: list[ImuSample] = []
    quat_ned: tuple[float, float, float, float] | None = None
    t0_us: int | None = None
    types = ["ATT_POS_MOCAP", "VISION_POSITION_ESTIMATE", "HIGHRES_IMU", "SCALED_IMU",
             "ATTITUDE_QUATERNION", "ATTITUDE"]  # fmt: skip
    while True:
        msg = mlog.recv_match(type=types)
        if msg is None:
            break
        kind = msg.get_type()
        rx_us = round(getattr(msg, "_timestamp", 0.0) * _US_PER_S)
        if kind in ("ATT_POS_MOCAP", "VISION_POSITION_ESTIMATE"):
            t_us = int(msg.time_usec)
            t0_us = t_us if t0_us is None else t0_us
            pos = ned_to_world((msg.x, msg.y, msg.z))
            if kind == "ATT_POS_MOCAP":
                qw, qx, qy, qz = quat_ned_to_world(tuple(msg.q))
                yaw = quat_yaw(qw, qx, qy, qz)
            else:
                yaw = yaw_ned_to_world(float(msg.yaw))
            if frames and t_us <= frames[-1].capture_time_us:
                continue
            frames.append(MocapFrame(t_us, max(rx_us, t_us), np.asarray(pos), yaw, True, False))
        elif kind == "ATTITUDE_QUATERNION":
            quat_ned = (msg.q1, msg.q2, msg.q3, msg.q4)
        elif kind == "ATTITUDE":
            quat_ned = euler_to_quat(msg.roll, msg.pitch, msg.yaw)  # FRD to NED
        elif quat_ned is not None:
            scale = 1.0 if kind == "HIGHRES_IMU" else 9.80665e-3  # SCALED_IMU: mG
            t_us = int(msg.time_usec) if kind == "HIGHRES_IMU" else int(msg.time_boot_ms) * 1000
            f_flu = frd_to_flu(np.array([msg.xacc, msg.yacc, msg.zacc], dtype=float) * scale)
            imu.append(ImuSample(t_us, f_flu, np.array(quat_ned_to_world(quat_ned))))
    if len(frames) < 3:
        raise InputError(f"{path}: fewer than 3 ATT_POS_MOCAP / VISION_POSITION_ESTIMATE messages")
    return Recording("MAVLink tlog", path, frames, imu=imu)


def write_tlog(path: Path, frames: list[MocapFrame], imu: list[ImuSample] = ()) -> None:
    """Write mocap frames as ``ATT_POS_MOCAP`` messages in a tlog, each after its arrival
    time (the attitude is the heading alone), and accelerometer readings as
    ``ATTITUDE_QUATERNION`` + ``HIGHRES_IMU`` pairs before them (tests, samples)."""
    from pymavlink.dialects.v20 import common as mavlink2

    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    with Path(path).open("wb") as f:
        for s in imu:
            q = [float(v) for v in quat_world_to_ned(tuple(s.quat))]
            att = mav.attitude_quaternion_encode(s.time_us // 1000, *q, 0.0, 0.0, 0.0)
            f.write(struct.pack(">Q", s.time_us) + att.pack(mav))
            ax, ay, az = (float(v) for v in flu_to_frd(s.specific_force_flu_mps2))
            msg = mav.highres_imu_encode(s.time_us, ax, ay, az, *([0.0] * 10), 0)
            f.write(struct.pack(">Q", s.time_us) + msg.pack(mav))
        for fr in frames:
            n, e, d = (float(v) for v in world_to_ned(fr.position_m))
            q_world = euler_to_quat(0.0, 0.0, fr.yaw_rad)
            q = [float(v) for v in quat_world_to_ned(q_world)]
            msg = mav.att_pos_mocap_encode(fr.capture_time_us, q, n, e, d)
            f.write(struct.pack(">Q", fr.arrival_time_us) + msg.pack(mav))
