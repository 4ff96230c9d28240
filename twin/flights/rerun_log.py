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
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from twin.errors import InputError

if TYPE_CHECKING:
    import mujoco
    import rerun as rr

    from twin.flights.view_config import RerunConfig
    from twin.robot import Robot

TIMELINE = "sim_time"
FEET = ("L", "R")  # legs.model.SIDES: geoms foot_L, foot_R
INSTALL_HINT = "pip install -e '.[view]' (rerun-sdk, the pin in pyproject.toml)"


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


def _quat_conj_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """conj(a) * b for (w, x, y, z) quaternions: b's rotation in a's frame."""
    aw, ax, ay, az = a[0], -a[1], -a[2], -a[3]
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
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
        self._log_shapes()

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
        time range (a stream that runs for hours keeps no path of its own)."""
        if not url.startswith(("rerun://", "rerun+http://", "rerun+https://")):
            raise InputError(
                f"--rerun: {url!r} is not a Rerun connect URL (rerun+http://HOST:PORT/proxy)"
            )
        stream = cls._stream(cfg)
        stream.connect_grpc(url)
        return cls(stream, model, cfg, keep_paths=False, **kw)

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

    # --- logging ------------------------------------------------------------------------
    def set_time(self, t_s: float) -> None:
        self.stream.set_time(TIMELINE, duration=t_s)

    def log_scene(self, t_s: float, data: mujoco.MjData) -> None:
        """The bodies' poses, the feet and the floor's contacts with their forces at ``t_s``
        (``data`` after a step: its positions and contacts computed)."""
        import mujoco

        rr, s, m = self.rr, self.stream, self.model
        self.set_time(t_s)
        for b, path in self._paths.items():
            if b == self._root:
                pos, quat = data.xpos[b], data.xquat[b]
            else:
                p = int(m.body_parentid[b])
                rot_p = data.xmat[p].reshape(3, 3)
                pos = rot_p.T @ (data.xpos[b] - data.xpos[p])
                quat = _quat_conj_mul(data.xquat[p], data.xquat[b])
            s.log(path, rr.Transform3D(translation=pos, quaternion=rr.Quaternion(xyzw=_xyzw(quat))))
        feet = data.geom_xpos[self._feet]
        for i, side in enumerate(FEET):
            s.log(f"world/feet/{side}", rr.Points3D([feet[i]], radii=0.004))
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
        if points:
            s.log("world/contacts", rr.Points3D(points, radii=0.006, colors=[(230, 60, 40)]))
            s.log(
                "world/ground_forces",
                rr.Arrows3D(
                    origins=points, vectors=np.array(forces) * self._arrow_m_per_n,
                    colors=[(230, 60, 40)],
                ),
            )  # fmt: skip
        else:
            s.log("world/contacts", rr.Clear(recursive=False))
            s.log("world/ground_forces", rr.Clear(recursive=False))
        self.frames += 1

    def log_robot(self, robot: Robot, *, scalars: bool = True) -> None:
        """The twin's robot now: :meth:`log_scene` of its plant, the tether load at the hip,
        and with ``scalars`` its time series (:func:`robot_scalars`)."""
        state = robot.state
        t_s = robot.time_us * 1e-6
        self.log_scene(t_s, robot.plant.data)
        if state is None:
            return
        from aero.frames import rotate

        load = rotate(state.quat, state.tether_force_flu_n)
        self.stream.log(
            "world/tether_load",
            self.rr.Arrows3D(
                origins=[state.hip_position_m], vectors=[load * self._arrow_m_per_n],
                colors=[(60, 120, 230)],
            ),
        )  # fmt: skip
        if scalars:
            self.log_scalars(t_s, robot_scalars(robot))

    def log_scalars(self, t_s: float, values: Mapping[str, float]) -> None:
        """One sample of each named series (``plots/<name>``) at ``t_s``."""
        self.set_time(t_s)
        for name, v in values.items():
            self.stream.log(f"plots/{name}", self.rr.Scalars(v))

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

    def close(self) -> None:
        """The feet's paths (a file recording's), then flush and end the stream."""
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
