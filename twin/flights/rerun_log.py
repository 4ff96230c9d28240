"""A Rerun recording of the robot (``--rerun``): a file for ``twin fly`` and ``twin legs eval``,
a live stream to a viewer for ``twin sitl`` and ``twin bridge``.

One recording per run, on one timeline of simulated time (``sim_time``), with entity paths
that mirror the robot::

    world/robot/base                      the hip, its pose in the world
    world/robot/base/thigh_L/shin_L       each body's pose relative to its parent ...
    world/robot/base/airframe/geoms/...   ... and its geoms (static, in the body's frame)
    world/feet/{L,R}                      the foot points; world/feet/{L,R}/path their paths
    world/contacts                        the floor's contact points, world/ground_forces the
                                          forces on them (arrows)
    world/tether_load                     the legs' load on the airframe, at the hip (arrow)
    plots/...                             time series: the forward velocity (estimate and
                                          truth), pitch, height, loads, thrusts

The SDK (``rerun-sdk``, about 190 MB with its viewer) is the optional extra ``view``:
:func:`require_rerun` says what to install where it is missing.
"""

from __future__ import annotations

import math
import time
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from twin.errors import InputError

if TYPE_CHECKING:
    import mujoco
    import rerun as rr

    from twin.flights.view_config import RerunConfig, ViewConfig
    from twin.hardware.bridge import Bridge, Tick
    from twin.robot import Robot

TIMELINE = "sim_time"
FEET = ("L", "R")  # legs.model.SIDES: geoms foot_L, foot_R
INSTALL_HINT = "pip install -e '.[view]' (rerun-sdk, the pin in pyproject.toml)"


def check_live_url(url: str) -> None:
    """A Rerun connect URL, or a one-line :class:`InputError` (before any work is done)."""
    if not url.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise InputError(
            f"--rerun: {url!r} is not a Rerun connect URL (rerun+http://HOST:PORT/proxy)"
        )


def live_view(url: str, view_config: Path | None) -> ViewConfig:
    """What a live stream needs before any work: the view config, a Rerun connect URL and the
    SDK, each a one-line :class:`InputError` when wrong or missing."""
    from twin.flights.view_config import load_view

    view = load_view(view_config)
    check_live_url(url)
    require_rerun()
    return view


def require_rerun() -> Any:
    """The ``rerun`` module, or a one-line :class:`InputError` that says what to install."""
    try:
        import rerun
    except ImportError as exc:
        raise InputError(
            f"--rerun: needs the Rerun SDK, not installed ({exc}): {INSTALL_HINT}"
        ) from None
    return rerun


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's (w, x, y, z) as Rerun's (x, y, z, w)."""
    return np.asarray(q_wxyz)[..., [1, 2, 3, 0]]


def _quat_mul_many(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b for (n, 4) quaternions, w first."""
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=1,
    )


class RobotRecording:
    """A Rerun recording stream of a MuJoCo robot: its bodies (the subtree of ``root_body``)
    as 3-D transforms with their geoms as shapes, the feet, the floor's contacts and forces,
    and time series.  Build it with :meth:`to_file` or :meth:`live`, log with :meth:`log_scene`
    (any MuJoCo model with the legs' foot geoms), :meth:`log_robot` (the twin's robot) or
    :meth:`log_scalars`, and :meth:`close` it.

    ``weight_n``: the robot's weight; a force of that size is drawn ``weight_arrow_m`` long.
    """

    def __init__(
        self,
        stream: rr.RecordingStream,
        model: mujoco.MjModel,
        cfg: RerunConfig,
        *,
        weight_n: float,
        root_body: str = "base",
        keep_paths: bool = True,
        threaded: bool = False,
    ):
        import mujoco

        self.rr = require_rerun()
        self.stream = stream
        self.model = model
        self.cfg = cfg
        self._arrow_m_per_n = cfg.weight_arrow_m / weight_n
        root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root_body)
        if root < 0:
            raise ValueError(f"rerun: the model has no body named {root_body!r}")
        # each body of the subtree with its entity path, parents before children
        self._paths: dict[int, str] = {}
        for b in range(model.nbody):
            chain = []
            k = b
            while k != root and k != 0:
                chain.append(model.body(k).name)
                k = int(model.body_parentid[k])
            if k == root:
                self._paths[b] = "/".join(["world/robot", root_body, *reversed(chain)])
        self._root = root
        self.root_id = root
        self._bodies = np.array(list(self._paths), dtype=int)
        # each body's parent's row in those (the root's: itself, its pose is the world's)
        row = {b: i for i, b in enumerate(self._bodies)}
        self._parent_rows = np.array(
            [
                i if b == root else row[int(model.body_parentid[b])]
                for i, b in enumerate(self._bodies)
            ]
        )
        self._floor = {
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == 0 and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
        }
        self._feet = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"foot_{s}") for s in FEET]
        if min(self._feet) < 0:
            raise ValueError("rerun: the model has no foot_L and foot_R geoms")
        self._keep_paths = keep_paths
        self._foot_path: list[np.ndarray] = []
        self._force6 = np.zeros(6)
        self.frames = 0
        self._cols: dict[str, _Column] = {}
        # the scene's samples since the last flush, raw: the poses are turned into the
        # transforms at the flush, all at once
        self._scene_t: list[float] = []
        self._xpos: list[np.ndarray] = []
        self._xquat: list[np.ndarray] = []
        self._flushed_s = -math.inf
        self._sender = _Sender(self._send) if threaded else None
        self._log_shapes()
        self._log_styles()

    # --- making one ---------------------------------------------------------------------
    @classmethod
    def _stream(cls, cfg: RerunConfig) -> rr.RecordingStream:
        rr = require_rerun()
        # a recording id of its own: the SDK's default is one per process (and inherited)
        return rr.RecordingStream(cfg.application_id, recording_id=uuid.uuid4())

    @classmethod
    def to_file(cls, path: Path, model: mujoco.MjModel, cfg: RerunConfig, **kw) -> RobotRecording:
        """A recording written to ``path`` (``.rrd``) as it goes."""
        stream = cls._stream(cfg)
        stream.save(str(path))
        return cls(stream, model, cfg, **kw)

    @classmethod
    def live(cls, url: str, model: mujoco.MjModel, cfg: RerunConfig, **kw) -> RobotRecording:
        """A recording streamed to the Rerun viewer (or relay) at ``url`` (its connect URL,
        ``rerun+http://HOST:PORT/proxy``); the feet's paths are left to the viewer's visible
        time range (a stream that runs for hours keeps no path of its own).  The SDK sends
        from its own thread and drops nothing: a viewer that is not there yet gets what was
        buffered when it comes."""
        check_live_url(url)
        stream = cls._stream(cfg)
        stream.connect_grpc(url)
        return cls(stream, model, cfg, keep_paths=False, threaded=True, **kw)

    def _log_shapes(self) -> None:
        """Every geom of the robot's bodies, static, in its body's frame (MuJoCo's sizes:
        half-sizes, radius and half-length)."""
        import mujoco

        rr, m, T = self.rr, self.model, mujoco.mjtGeom
        solid = rr.components.FillMode.Solid
        for g in range(m.ngeom):
            body = int(m.geom_bodyid[g])
            if body not in self._paths:
                continue
            path = f"{self._paths[body]}/geoms/{m.geom(g).name or f'geom_{g}'}"
            pos, quat, size = m.geom_pos[g], m.geom_quat[g], m.geom_size[g]
            q = rr.Quaternion(xyzw=_xyzw(quat))
            color = (np.clip(m.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
            kind = int(m.geom_type[g])  # an int: numpy's ints and MuJoCo's enums do not mix in `in`
            if kind == T.mjGEOM_BOX:
                shape = rr.Boxes3D(
                    half_sizes=[size], centers=[pos], quaternions=[q], colors=[color],
                    fill_mode=solid,
                )  # fmt: skip
            elif kind == T.mjGEOM_CAPSULE:
                # Rerun's capsule runs from its origin along +z: start at one cap's centre
                rot = np.empty(9)
                mujoco.mju_quat2Mat(rot, quat)
                start = pos - rot.reshape(3, 3)[:, 2] * size[1]
                shape = rr.Capsules3D(
                    lengths=[2 * size[1]], radii=[size[0]], translations=[start],
                    quaternions=[q], colors=[color],
                )  # fmt: skip
            elif kind == T.mjGEOM_CYLINDER:
                shape = rr.Cylinders3D(
                    lengths=[2 * size[1]], radii=[size[0]], centers=[pos], quaternions=[q],
                    colors=[color], fill_mode=solid,
                )  # fmt: skip
            elif kind in (int(T.mjGEOM_SPHERE), int(T.mjGEOM_ELLIPSOID)):
                half = [size[0]] * 3 if kind == T.mjGEOM_SPHERE else size
                shape = rr.Ellipsoids3D(
                    half_sizes=[half], centers=[pos], quaternions=[q], colors=[color],
                    fill_mode=solid,
                )  # fmt: skip
            else:  # meshes, planes: the twin's robot has none
                continue
            self.stream.log(path, shape, static=True)

    def _log_styles(self) -> None:
        """The sizes and colours of what moves, once (static): the samples carry only
        positions and vectors."""
        rr, s = self.rr, self.stream
        red, blue = [(230, 60, 40)], [(60, 120, 230)]
        for side in FEET:
            s.log(f"world/feet/{side}", rr.Points3D.from_fields(radii=0.004), static=True)
        s.log("world/contacts", rr.Points3D.from_fields(radii=0.006, colors=red), static=True)
        s.log("world/ground_forces", rr.Arrows3D.from_fields(colors=red), static=True)
        s.log("world/tether_load", rr.Arrows3D.from_fields(colors=blue), static=True)

    # --- logging ------------------------------------------------------------------------
    def set_time(self, t_s: float) -> None:
        self.stream.set_time(TIMELINE, duration=t_s)

    def _row(self, path: str, kind: str, t_s: float, *values: Any) -> None:
        col = self._cols.get(path)
        if col is None:
            col = self._cols[path] = _Column(kind)
        col.add(t_s, values)

    def log_scene(self, t_s: float, data: mujoco.MjData) -> None:
        """The bodies' poses, the feet and the floor's contacts with their forces at ``t_s``
        (``data`` after a step: its positions and contacts computed)."""
        import mujoco

        m = self.model
        self._scene_t.append(t_s)
        self._xpos.append(data.xpos[self._bodies].copy())
        self._xquat.append(data.xquat[self._bodies].copy())
        feet = data.geom_xpos[self._feet]
        for i, side in enumerate(FEET):
            self._row(f"world/feet/{side}", "points", t_s, feet[i : i + 1].copy())
        if self._keep_paths:
            self._foot_path.append(feet.copy())
        points, forces = [], []
        for i in range(data.ncon):
            c = data.contact[i]
            if c.geom1 in self._floor or c.geom2 in self._floor:
                mujoco.mj_contactForce(m, data, i, self._force6)
                # the contact frame's first row is the normal, from geom1 to geom2: the force
                # on geom2 is +normal, the robot's when the floor is geom1
                world = c.frame.reshape(3, 3).T @ self._force6[:3]
                points.append(c.pos.copy())
                forces.append(world if c.geom1 in self._floor else -world)
        pts = np.array(points).reshape(-1, 3)
        self._row("world/contacts", "points", t_s, pts)
        vec = np.array(forces).reshape(-1, 3) * self._arrow_m_per_n
        self._row("world/ground_forces", "arrows", t_s, pts, vec)
        self.frames += 1
        self._maybe_flush(t_s)

    def log_robot(self, robot: Robot, *, scalars: bool = True) -> None:
        """The twin's robot now: :meth:`log_scene` of its plant, the tether load at the hip,
        and with ``scalars`` its time series (:func:`robot_scalars`)."""
        state = robot.state
        t_s = robot.time_us * 1e-6
        if state is not None:
            from aero.frames import rotate

            load = rotate(state.quat, state.tether_force_flu_n) * self._arrow_m_per_n
            hip = state.hip_position_m.reshape(1, 3).copy()
            self._row("world/tether_load", "arrows", t_s, hip, load.reshape(1, 3))
            if scalars:
                self.log_scalars(t_s, robot_scalars(robot))
        self.log_scene(t_s, robot.plant.data)

    def log_scalars(self, t_s: float, values: Mapping[str, float]) -> None:
        """One sample of each named series (``plots/<name>``) at ``t_s``."""
        for name, v in values.items():
            self._row(f"plots/{name}", "scalar", t_s, v)

    def log_event(self, t_s: float, text: str) -> None:
        """A line in the recording's event log (``events``) at ``t_s``."""
        self.set_time(t_s)
        self.stream.log("events", self.rr.TextLog(text))

    def send_series(self, t_s: np.ndarray, series: Mapping[str, np.ndarray]) -> None:
        """Whole time series at once (``plots/<name>``, a sample per ``t_s``): a recorded
        flight's, in columns rather than a call per sample."""
        rr = self.rr
        times = rr.TimeColumn(TIMELINE, duration=np.asarray(t_s, dtype=float))
        for name, values in series.items():
            self.stream.send_columns(
                f"plots/{name}", indexes=[times], columns=rr.Scalars.columns(scalars=values)
            )

    def _maybe_flush(self, t_s: float) -> None:
        if t_s - self._flushed_s >= self.cfg.batch_s:
            self.flush()
            self._flushed_s = t_s

    def flush(self) -> None:
        """Send what was logged since the last flush: one column call per entity (a call per
        sample costs about 35 us of Python each, twenty-odd per frame).  A live recording
        hands the batch to its sender thread and returns at once; a file's sends it here."""
        batch = _Batch(self._cols, self._scene_t, self._xpos, self._xquat)
        self._cols, self._scene_t, self._xpos, self._xquat = {}, [], [], []
        if self._sender is not None:
            self._sender.put(batch)
        else:
            self._send(batch)

    def _send(self, batch: _Batch) -> None:
        rr = self.rr
        if batch.scene_t:
            self._send_transforms(batch)
        shared: dict[tuple[float, ...], list] = {}  # most entities have the scene's times
        for path, col in batch.cols.items():
            key = tuple(col.t)
            times = shared.get(key)
            if times is None:
                times = shared[key] = [rr.TimeColumn(TIMELINE, duration=np.array(col.t))]
            if col.kind == "scalar":
                cols = rr.Scalars.columns(scalars=np.array(col.a, dtype=float))
            else:  # a batch per row, of any length (no contact: none)
                lengths = [len(a) for a in col.a]
                first = np.concatenate(col.a)
                if col.kind == "points":
                    cols = rr.Points3D.columns(positions=first).partition(lengths)
                else:
                    cols = rr.Arrows3D.columns(
                        origins=first, vectors=np.concatenate(col.b)
                    ).partition(lengths)
            self.stream.send_columns(path, indexes=times, columns=cols)

    def _send_transforms(self, batch: _Batch) -> None:
        """Each body's pose relative to its parent (the root's in the world), for every
        sample of the batch."""
        from aero.frames import rotate_many

        rr = self.rr
        pos = np.stack(batch.xpos)  # (n, bodies, 3)
        quat = np.stack(batch.xquat)  # (n, bodies, 4), w first
        n, nb = quat.shape[:2]
        parent_pos, parent_quat = pos[:, self._parent_rows], quat[:, self._parent_rows]
        inv = parent_quat * np.array([1.0, -1.0, -1.0, -1.0])
        rel_pos = rotate_many(inv.reshape(-1, 4), (pos - parent_pos).reshape(-1, 3))
        rel_quat = _quat_mul_many(inv.reshape(-1, 4), quat.reshape(-1, 4))
        rel_pos, rel_quat = rel_pos.reshape(n, nb, 3), rel_quat.reshape(n, nb, 4)
        root = self._parent_rows == np.arange(nb)
        rel_pos[:, root], rel_quat[:, root] = pos[:, root], quat[:, root]
        times = [rr.TimeColumn(TIMELINE, duration=np.array(batch.scene_t))]
        for i, b in enumerate(self._bodies):
            cols = rr.Transform3D.columns(
                translation=rel_pos[:, i], quaternion=_xyzw(rel_quat[:, i])
            )
            self.stream.send_columns(self._paths[int(b)], indexes=times, columns=cols)

    @property
    def sender_cpu_s(self) -> float:
        """A live recording's sender thread's CPU seconds so far (0 for a file's)."""
        return self._sender.cpu_s if self._sender is not None else 0.0

    def close(self) -> None:
        """What is left, the feet's paths (a file recording's), then flush and end the
        stream."""
        self.flush()
        if self._sender is not None:
            self._sender.stop()
        if self._keep_paths and self._foot_path:
            path = np.stack(self._foot_path)  # (n, 2, 3)
            for i, side in enumerate(FEET):
                self.stream.log(
                    f"world/feet/{side}/path", self.rr.LineStrips3D([path[:, i]], radii=0.0015),
                    static=True,
                )  # fmt: skip
            self._foot_path = []
        self.stream.flush()
        self.stream.disconnect()


@dataclass
class _Batch:
    """What was logged between two flushes: the entities' samples and the scene's raw poses."""

    cols: dict[str, _Column]
    scene_t: list[float]
    xpos: list[np.ndarray]
    xquat: list[np.ndarray]


class _Sender:
    """A live recording's thread that turns each batch into columns and sends it, so that
    the loop that logs only copies its samples (the columns' Python, about 1.2 ms a batch,
    runs in the loop's idle time; the SDK sends from threads of its own)."""

    def __init__(self, send: Callable[[_Batch], None]):
        import queue
        import threading

        self._send = send
        self._queue: queue.Queue[_Batch | None] = queue.Queue()
        self.cpu_s = 0.0  # this thread's CPU time: what the stream costs the machine
        self._thread = threading.Thread(target=self._run, name="rerun-sender", daemon=True)
        self._thread.start()

    def put(self, batch: _Batch) -> None:
        self._queue.put(batch)

    def _run(self) -> None:
        while (batch := self._queue.get()) is not None:
            start = time.thread_time()
            self._send(batch)
            self.cpu_s += time.thread_time() - start

    def stop(self) -> None:
        """Send what is queued, then end the thread."""
        self._queue.put(None)
        self._thread.join()


class _Column:
    """One entity's samples since the last flush: the times and one or two values each."""

    __slots__ = ("kind", "t", "a", "b")

    def __init__(self, kind: str):
        self.kind = kind
        self.t: list[float] = []
        self.a: list[Any] = []
        self.b: list[Any] = []

    def add(self, t_s: float, values: tuple) -> None:
        self.t.append(t_s)
        self.a.append(values[0])
        if len(values) > 1:
            self.b.append(values[1])


def robot_scalars(robot: Robot) -> dict[str, float]:
    """The robot's time series at this instant: the forward velocity, the onboard estimate
    against the truth; pitch; the hip's height; the tether load; the ground's force on each
    foot; JSBSim's thrust and each rotor's static thrust at its speed."""
    from aero.frames import quat_to_euler
    from aero.readings import forward_speed

    state = robot.state
    if state is None:
        return {}
    v = state.velocity_mps
    _, pitch, yaw = quat_to_euler(state.quat)
    out = {
        "velocity/true_mps": float(forward_speed(v[0], v[1], yaw)),
        "velocity/estimate_mps": float(robot.v_forward_est),
        "pitch_deg": math.degrees(pitch),
        "height/hip_m": float(state.hip_position_m[2]),
        "tether_load_n": float(np.linalg.norm(state.tether_force_flu_n)),
        "thrust_n": float(state.airframe_wrench_flu[2]),
    }
    for i, side in enumerate(FEET):
        out[f"ground_force_n/{side}"] = float(state.foot_forces_n[i])
    out |= rotor_thrusts(robot, state.rotor_rpm)
    return out


def rotor_thrusts(robot: Robot, rpm: np.ndarray) -> dict[str, float]:
    """Each rotor's static thrust at its speed (``k_thrust w^2``, the model's C_T at rest:
    aero.quadrotor.VehicleParams), by rotor (0..3 as ``aero.Quadrotor.set_esc``)."""
    k = robot.plant.quad.params.k_thrust
    w = np.asarray(rpm, dtype=float) * (2 * math.pi / 60)
    return {f"rotors/{i}/thrust_n": float(k * wi * wi) for i, wi in enumerate(w)}


class LiveStream:
    """A live recording for a loop paced to the wall clock (``twin sitl``, ``twin bridge``):
    at most ``rate_hz`` samples per simulated second, each timed, so that its cost to the loop
    can be told (:attr:`busy_s`, the seconds spent logging)."""

    def __init__(self, recording: RobotRecording, rate_hz: float):
        self.recording = recording
        self.period_us = round(1e6 / rate_hz)
        self.busy_s = 0.0
        self._next_us = 0
        self._mode: str | None = None

    def _due(self, time_us: int) -> bool:
        if time_us < self._next_us:
            return False
        # the next sample a period on, or now if the loop fell further behind than that
        self._next_us = max(self._next_us + self.period_us, time_us)
        return True

    def robot(self, robot: Robot) -> None:
        """``twin sitl``'s step callback: the robot, when a sample is due."""
        if self._due(robot.time_us):
            start = time.perf_counter()
            self.recording.log_robot(robot)
            self.busy_s += time.perf_counter() - start

    def bridge_tick(self, bridge: Bridge, tick: Tick) -> None:
        """``twin bridge``'s tick callback: the legs as the onboard loop's own model (the
        shadow, paper III.B) has them, the estimate, the servo targets and the mocap's age,
        and each change of mode as an event."""
        if not self._due(tick.time_us):
            return
        from legs.model import JOINTS

        start = time.perf_counter()
        t_s = tick.time_us * 1e-6
        rec = self.recording
        rec.log_scene(t_s, bridge.onboard.shadow.data)
        age = tick.mocap_age_s if math.isfinite(tick.mocap_age_s) else math.nan  # none yet
        values = {"velocity/estimate_mps": tick.v_forward_est_mps, "mocap_age_s": age}
        values |= {
            f"servos/{j}_rad": float(v) for j, v in zip(JOINTS, tick.targets_rad, strict=True)
        }
        rec.log_scalars(t_s, values)
        if tick.mode != self._mode:
            rec.log_event(t_s, f"legs {tick.mode}" + (f" ({tick.why})" if tick.why else ""))
            self._mode = tick.mode
        self.busy_s += time.perf_counter() - start

    @property
    def frames(self) -> int:
        return self.recording.frames

    def summary(self, url: str, loop_busy_s: float) -> dict[str, Any]:
        """What the run reports of its stream: where, how often, and its cost to the loop,
        the seconds spent logging in it over the loop's own busy seconds (``loop_busy_s``, the
        logging included); and the sender thread's CPU seconds beside the loop (call it after
        :meth:`close`)."""
        own = loop_busy_s - self.busy_s
        sender = self.recording.sender_cpu_s
        return {
            "url": url,
            "rate_hz": 1e6 / self.period_us,
            "frames": self.frames,
            "stream_s": self.busy_s,
            "cost_frac": self.busy_s / own if own > 0 else math.inf,
            "sender_cpu_s": sender,
            "sender_cpu_frac": sender / own if own > 0 else math.inf,
        }

    def close(self) -> None:
        self.recording.close()


def bridge_recording(url: str, bridge: Bridge, cfg: RerunConfig) -> RobotRecording:
    """``twin bridge``'s live recording: the onboard loop's own model of the legs (the
    shadow), its forces drawn against that model's weight."""
    import mujoco

    from aero.quadrotor import G0_MPS2

    model = bridge.onboard.shadow.model
    weight_n = mujoco.mj_getTotalmass(model) * G0_MPS2
    return RobotRecording.live(url, model, cfg, weight_n=weight_n)
