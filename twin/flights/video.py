"""MP4 video of a MuJoCo scene, rendered offscreen: `twin fly --video`.

MuJoCo picks its OpenGL backend once, when ``mujoco`` is first imported (``MUJOCO_GL``, read in
``mujoco/rendering/classic/gl_context.py``), so on a machine without a display
:func:`prepare_offscreen_gl` must run before anything imports mujoco.  This module therefore
imports mujoco only inside its functions.
"""

from __future__ import annotations

import ctypes.util
import math
import os
import warnings
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

import numpy as np

from twin.errors import InputError

if TYPE_CHECKING:
    import mujoco

    from twin.flights.view_config import CameraView, VideoConfig

# MuJoCo's default shadow map, 4096 px square, is most of a software-rendered frame's cost
# (OSMesa, 640 x 480: 80 ms with it, 50 ms at 1024 px, which looks the same at this size).
SHADOW_MAP_PX = 1024

_QUALITY = 6  # imageio's 0..10 scale; libx264 CRF = int((1 - q / 10) * 51) = 20
_INSTALL_HINT = (
    "offscreen rendering needs OSMesa (apt-get install libosmesa6) or EGL, "
    "chosen by MUJOCO_GL=osmesa or egl"
)

# Backends that render without a display, in order of preference, with the library each needs.
# OSMesa first: it is the one CI installs, and it never depends on a GPU driver.
_OFFSCREEN_BACKENDS = (("osmesa", "OSMesa"), ("egl", "EGL"))


class VideoError(InputError):
    """The video cannot be made on this machine (no usable OpenGL); the message is one line.

    An :class:`~twin.errors.InputError`, so that the command line prints it and exits with 2:
    asking for ``--video`` where nothing can render is a request this machine cannot honour.
    """


def prepare_offscreen_gl() -> str:
    """Choose MuJoCo's OpenGL backend for offscreen rendering; returns the one in force.

    Call it before anything imports mujoco: mujoco reads ``MUJOCO_GL`` at import and never
    again.  An explicit ``MUJOCO_GL`` is kept, and with a ``DISPLAY`` mujoco's default (GLFW)
    works.  Otherwise the first installed of OSMesa and EGL is chosen (``MUJOCO_GL`` and
    ``PYOPENGL_PLATFORM``).  A backend whose library is missing is never chosen, because with
    ``MUJOCO_GL=osmesa`` and no libOSMesa ``import mujoco`` itself fails; with neither installed
    nothing is set and :class:`VideoWriter` says what to install.  Safe to call from every
    command: it only sets environment variables, and does nothing on a second call.
    """
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        return chosen
    if os.environ.get("DISPLAY"):
        return "glfw"
    for backend, library in _OFFSCREEN_BACKENDS:
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    return "glfw"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A Renderer, or a :class:`VideoError` that says why there cannot be one."""
    import mujoco

    context_cls = getattr(mujoco, "GLContext", None)
    backend = getattr(context_cls, "__module__", "").removeprefix("mujoco.")
    if backend == "glfw" and not os.environ.get("DISPLAY"):
        # GLFW would fail with a FatalError after a screenful of warnings; say why instead.
        raise VideoError(
            "video: no DISPLAY and MuJoCo's GL backend is GLFW (MUJOCO_GL is read when mujoco "
            "is first imported: call twin.flights.video.prepare_offscreen_gl() before that); "
            + _INSTALL_HINT
        )
    # A bigger picture than the model's offscreen framebuffer (default 640 x 480) needs a
    # bigger one.  Drawing settings of the model, read when the GL context is made: no physics.
    g = model.vis.global_
    g.offwidth = max(int(g.offwidth), width)
    g.offheight = max(int(g.offheight), height)
    model.vis.quality.shadowsize = min(int(model.vis.quality.shadowsize), SHADOW_MAP_PX)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return mujoco.Renderer(model, height=height, width=width)
    except (mujoco.FatalError, ImportError, RuntimeError, OSError, AttributeError) as exc:
        gl = os.environ.get("MUJOCO_GL", "") or "unset"
        raise VideoError(
            f"video: MuJoCo offscreen rendering failed (MUJOCO_GL={gl}): {_one_line(exc)}; "
            + _INSTALL_HINT
        ) from exc


def robot_extent(
    model: mujoco.MjModel, data: mujoco.MjData, body_id: int
) -> tuple[np.ndarray, np.ndarray]:
    """The world-frame bounding box (low corner, high corner) of every geom in ``body_id``'s
    subtree at ``data``'s pose, from each geom's own box (``geom_aabb``) turned into the world:
    exact for boxes, a little generous for capsules and cylinders at a slant."""
    import mujoco

    d = mujoco.MjData(model)  # a copy for the kinematics: the caller's data is not touched
    d.qpos[:] = data.qpos
    d.mocap_pos[:] = data.mocap_pos
    d.mocap_quat[:] = data.mocap_quat
    mujoco.mj_kinematics(model, d)
    subtree = [b for b in range(model.nbody) if _in_subtree(model, b, body_id)]
    geoms = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] in subtree and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE
    ]
    if not geoms:
        raise ValueError(f"video: body {model.body(body_id).name!r} has no geoms to frame")
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in geoms:
        rot = d.geom_xmat[g].reshape(3, 3)
        centre = d.geom_xpos[g] + rot @ model.geom_aabb[g, :3]
        half = np.abs(rot) @ model.geom_aabb[g, 3:]
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    return lo, hi


def _in_subtree(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body != ancestor:
        if body == 0:  # the world: reached without passing the ancestor
            return False
        body = int(model.body_parentid[body])
    return True


def framing_distance_m(height_m: float, fraction: float, fovy_deg: float) -> float:
    """How far a camera with a vertical field of view ``fovy_deg`` stands so that an object
    ``height_m`` tall, facing it, fills ``fraction`` of the picture's height (pinhole)."""
    return height_m / (2.0 * fraction * math.tan(math.radians(fovy_deg) / 2.0))


class VideoWriter:
    """Renders a MuJoCo scene from cameras that follow one body and writes an MP4 (H.264).

    Each view is MuJoCo's free camera aimed at a fixed point of the followed body's subtree
    (the centre of its bounding box at the start, carried along with the body), from the
    view's azimuth and elevation, at the distance where the subtree's height fills the
    configured fraction of the picture (:func:`framing_distance_m`).  Views stand side by
    side; the overlay's text, if given, goes at the top left of the first.

    Each :meth:`capture` draws the current ``data`` and sends the frame to ffmpeg at once, so a
    run stopped early leaves the frames so far (ffmpeg finalises the file on :meth:`close`, or
    when its input ends).  The caller decides when to capture: once per ``1 / fps`` of
    simulated time, a whole number of physics steps (check it with ``Setup.ticks``).  Use it as
    a context manager, or call :meth:`close` in a ``finally``.

    Not for a viewer on screen (``mujoco.viewer``).  :meth:`render` and :meth:`project` give
    the pictures and the cameras' projection without writing (tests, stills).

    Args:
        model, data: the scene to draw; groups 0 to 2 are drawn (MuJoCo's default), so the
            airframe's visual geoms in group 2 appear.  Two drawing settings of the model
            change: ``vis.global_.offwidth`` and ``offheight`` are raised to the picture size
            if smaller, ``vis.quality.shadowsize`` is lowered to ``SHADOW_MAP_PX``.
        path: the MP4 file to write; its folder must exist.
        cfg: the video's settings (``configs/view.yaml``, ``video``): fps, each view's size,
            the views and the robot's share of the picture's height.
        track_body: the body the cameras follow, with its subtree framed.

    Raises:
        VideoError: no OpenGL that can render offscreen (one line: what to install or set).
        ValueError: an unknown ``track_body`` or one without geoms.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        path: Path,
        cfg: VideoConfig,
        *,
        track_body: str = "base",
    ):
        import imageio.v2 as imageio
        import mujoco

        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, track_body)
        if body_id < 0:
            raise ValueError(f"video: the model has no body named {track_body!r} to follow")
        self.path = Path(path)
        self.cfg = cfg
        self.fps = cfg.fps
        self.width = cfg.width_px * len(cfg.views)  # the whole picture
        self.height = cfg.height_px
        self.frames = 0
        self._model, self._data, self._body = model, data, body_id

        lo, hi = robot_extent(model, data, body_id)
        self.robot_height_m = float(hi[2] - lo[2])
        # the aim point rides with the body: where the box's centre was at the start
        self._aim_offset = (lo + hi) / 2.0 - data.xpos[body_id]
        fovy = float(model.vis.global_.fovy)
        self._cameras = [self._camera(v, fovy) for v in cfg.views]

        # The renderer first: no GL, no empty MP4 left behind.
        self._renderer: mujoco.Renderer | None = _make_renderer(model, cfg.width_px, cfg.height_px)
        self._font = None
        try:
            self._writer = imageio.get_writer(
                self.path,
                format="FFMPEG",
                mode="I",
                fps=cfg.fps,
                codec="libx264",
                quality=_QUALITY,
                pixelformat="yuv420p",
                macro_block_size=2,  # even sizes are all yuv420p needs; 16 would rescale
                ffmpeg_log_level="error",
            )
        except BaseException:
            self._renderer.close()
            self._renderer = None
            raise

    def _camera(self, view: CameraView, fovy_deg: float) -> mujoco.MjvCamera:
        import mujoco

        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        fraction = view.robot_height_fraction or self.cfg.robot_height_fraction
        cam.distance = framing_distance_m(self.robot_height_m, fraction, fovy_deg)
        cam.azimuth = view.azimuth_deg
        cam.elevation = view.elevation_deg
        return cam

    @property
    def views(self) -> list[str]:
        return [v.name for v in self.cfg.views]

    def aim_point(self) -> np.ndarray:
        """The world point every camera looks at now (the frame's centre in each view)."""
        return self._data.xpos[self._body] + self._aim_offset

    def _draw(self, i: int) -> mujoco.Renderer:
        if self._renderer is None:
            raise RuntimeError("video: drawing after close()")
        cam = self._cameras[i]
        cam.lookat[:] = self.aim_point()
        self._renderer.update_scene(self._data, camera=cam)
        return self._renderer

    def render(self, *, segmentation: bool = False) -> list[np.ndarray]:
        """Each view's picture of ``data`` as it is now: RGB (h, w, 3) uint8, or with
        ``segmentation`` MuJoCo's (h, w, 2) object id and type of every pixel (-1: none)."""
        out = []
        for i in range(len(self._cameras)):
            r = self._draw(i)
            if segmentation:
                r.enable_segmentation_rendering()
                try:
                    out.append(r.render().copy())
                finally:
                    r.disable_segmentation_rendering()
            else:
                out.append(r.render().copy())
        return out

    def project(self, view: int, points_world: np.ndarray) -> np.ndarray:
        """Pixel coordinates (column, row from the top left, (n, 2)) of world points in view
        ``view`` as its camera is now: MuJoCo's own OpenGL cameras of the scene (position,
        forward, up, near-plane frustum), averaged over the two eyes (``vis.global_.ipd``
        apart) as a mono ``mjr_render`` does, the picture's aspect fixing the frustum's
        width."""
        import mujoco

        r = self._draw(view)
        gl = mujoco.mjv_averageCamera(r.scene.camera[0], r.scene.camera[1])
        pos, fwd, up = np.array(gl.pos), np.array(gl.forward), np.array(gl.up)
        right = np.cross(fwd, up)
        rel = np.atleast_2d(points_world) - pos
        z = rel @ fwd
        x_near = (rel @ right) / z * gl.frustum_near
        y_near = (rel @ up) / z * gl.frustum_near
        w, h = self.cfg.width_px, self.cfg.height_px
        top, bottom = gl.frustum_top, gl.frustum_bottom
        half_w = 0.5 * w / h * (top - bottom)
        col = (x_near - (gl.frustum_center - half_w)) / (2.0 * half_w) * w
        row = (top - y_near) / (top - bottom) * h
        return np.stack([col, row], axis=1)

    def capture(self, text: str | None = None) -> None:
        """Draw ``data`` as it is now, with ``text`` in the overlay (if the config has one),
        and append the frame to the video."""
        frame = np.concatenate(self.render(), axis=1)
        if text and self.cfg.overlay:
            frame = self._overlay(frame, text)
        self._writer.append_data(frame)
        self.frames += 1

    def _overlay(self, frame: np.ndarray, text: str) -> np.ndarray:
        from PIL import Image, ImageDraw, ImageFont

        if self._font is None:
            self._font = ImageFont.load_default(size=self.cfg.overlay_px)
        img = Image.fromarray(frame)
        draw = ImageDraw.Draw(img, "RGBA")
        pad = self.cfg.overlay_px // 2
        box = draw.multiline_textbbox((pad, pad), text, font=self._font)
        # a dark box under light text: readable on the sky and on the floor alike
        draw.rectangle((box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad), (0, 0, 0, 150))
        draw.multiline_text((pad, pad), text, font=self._font, fill=(255, 255, 255, 255))
        return np.asarray(img)

    def close(self) -> None:
        """Finish the MP4 and free the GL context; a second call does nothing."""
        if self._renderer is None:
            return
        renderer, self._renderer = self._renderer, None
        try:
            self._writer.close()
        finally:
            # Explicitly, while the interpreter is whole: OSMesa's context freed at exit by
            # Renderer.__del__ prints a ctypes traceback.
            renderer.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def overlay_text(t_s: float, segment: str, speed_set_mps: float, speed_est_mps: float) -> str:
    """The video's overlay: simulated time, the scenario's segment, the forward speed set and
    the one the onboard estimator gives."""
    return (
        f"t {t_s:6.2f} s   {segment}\n"
        f"speed set {speed_set_mps:+.2f} m/s   estimated {speed_est_mps:+.2f} m/s"
    )
