"""MP4 video of a MuJoCo scene, rendered offscreen: `twin fly --video`.

MuJoCo picks its OpenGL backend once, when ``mujoco`` is first imported (``MUJOCO_GL``, read in
``mujoco/rendering/classic/gl_context.py``), so on a machine without a display
:func:`prepare_offscreen_gl` must run before anything imports mujoco.  This module therefore
imports mujoco only inside its functions.
"""

from __future__ import annotations

import ctypes.util
import os
import warnings
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from twin.errors import InputError

if TYPE_CHECKING:
    import mujoco

DEFAULT_WIDTH_PX = 640  # MuJoCo's default offscreen framebuffer is 640 x 480
DEFAULT_HEIGHT_PX = 480
DEFAULT_FPS = 25  # 40 ms a frame: a whole number of the twin's 1 ms physics steps

# The view: from the robot's right side, a little ahead, slightly above, following the base.
CAMERA_DISTANCE_M = 1.8
CAMERA_AZIMUTH_DEG = 110.0  # 90 looks along +y (world y left), i.e. a pure side view
CAMERA_ELEVATION_DEG = -15.0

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


class VideoWriter:
    """Renders a MuJoCo scene from a camera that follows one body and writes an MP4 (H.264).

    Each :meth:`capture` draws the current ``data`` and sends the frame to ffmpeg at once, so a
    run stopped early leaves the frames so far (ffmpeg finalises the file on :meth:`close`, or
    when its input ends).  The caller decides when to capture: once per ``1 / fps`` of
    simulated time, a whole number of physics steps (check it with ``Setup.ticks``).  Use it as
    a context manager, or call :meth:`close` in a ``finally``.

    Not for a viewer on screen (``mujoco.viewer``), nor for images kept in memory (use
    ``mujoco.Renderer`` directly).

    Args:
        model, data: the scene to draw; groups 0 to 2 are drawn (MuJoCo's default), so the
            airframe's visual geoms in group 2 appear.  Two drawing settings of the model
            change: ``vis.global_.offwidth`` and ``offheight`` are raised to the picture size
            if smaller, ``vis.quality.shadowsize`` is lowered to ``SHADOW_MAP_PX``.
        path: the MP4 file to write; its folder must exist.
        fps: frames per second of the video, equal to the capture rate in simulated time.
        width, height: the picture in pixels, both even (H.264's 4:2:0 chroma).
        track_body: the body the camera follows (a tracking free camera on its subtree's
            centre of mass: ``CAMERA_DISTANCE_M`` away, ``CAMERA_AZIMUTH_DEG``,
            ``CAMERA_ELEVATION_DEG``).

    Raises:
        VideoError: no OpenGL that can render offscreen (one line: what to install or set).
        ValueError: an unknown ``track_body``, an odd size or a non-positive fps.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        path: Path,
        *,
        fps: int = DEFAULT_FPS,
        width: int = DEFAULT_WIDTH_PX,
        height: int = DEFAULT_HEIGHT_PX,
        track_body: str = "base",
    ):
        import imageio.v2 as imageio
        import mujoco

        if fps <= 0:
            raise ValueError(f"video: fps must be positive, got {fps}")
        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise ValueError(f"video: width and height must be positive and even: {width}x{height}")
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, track_body)
        if body_id < 0:
            raise ValueError(f"video: the model has no body named {track_body!r} to follow")
        self.path = Path(path)
        self.fps = fps
        self.width = width
        self.height = height
        self.frames = 0
        self._data = data

        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self._camera.trackbodyid = body_id
        self._camera.distance = CAMERA_DISTANCE_M
        self._camera.azimuth = CAMERA_AZIMUTH_DEG
        self._camera.elevation = CAMERA_ELEVATION_DEG

        # The renderer first: no GL, no empty MP4 left behind.
        self._renderer: mujoco.Renderer | None = _make_renderer(model, width, height)
        try:
            self._writer = imageio.get_writer(
                self.path,
                format="FFMPEG",
                mode="I",
                fps=fps,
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

    def capture(self) -> None:
        """Draw ``data`` as it is now and append the frame to the video."""
        if self._renderer is None:
            raise RuntimeError("video: capture() after close()")
        self._renderer.update_scene(self._data, camera=self._camera)
        self._writer.append_data(self._renderer.render())
        self.frames += 1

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
