"""twin.flights.video: the GL backend choice, an MP4 of a small scene read back, the one-line error.

MuJoCo reads MUJOCO_GL once, at import, and this process has imported it already, so whatever
renders runs in a fresh interpreter with the environment of a machine without a display.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from twin.errors import InputError
from twin.flights import video
from twin.flights.view_config import load_view

ROOT = Path(__file__).resolve().parents[3]
N_FRAMES = 10
VIDEO = load_view().video  # configs/view.yaml

# A red box on the base, in group 2 as the airframe's drawing is, falling onto a grey floor.
SCENE = """
<mujoco>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 0.1" rgba="0.5 0.5 0.5 1"/>
    <body name="base" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.2 0.2 0.2" rgba="1 0 0 1" group="2"/>
    </body>
  </worldbody>
</mujoco>
"""

RENDER = """
import json, sys
from pathlib import Path
from twin.flights.video import prepare_offscreen_gl, VideoWriter, VideoError
from twin.flights.view_config import load_view
backend = prepare_offscreen_gl()
import mujoco
m = mujoco.MjModel.from_xml_string(sys.argv[1])
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
try:
    with VideoWriter(m, d, Path(sys.argv[2]), load_view().video) as w:
        for _ in range(int(sys.argv[3])):
            w.capture()
            for _ in range(40):  # 40 ms of 1 ms steps: one frame at 25 fps
                mujoco.mj_step(m, d)
except VideoError as exc:
    print(json.dumps({"backend": backend, "error": str(exc), "input_error": True}))
    sys.exit(0)
print(json.dumps({"backend": backend, "frames": w.frames, "z": float(d.qpos[2])}))
"""


def _no_display_env(**extra: str) -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("DISPLAY", "MUJOCO_GL", "PYOPENGL_PLATFORM")
    }
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env.update(extra)
    return env


def _render(tmp_path: Path, n: int, **env: str) -> tuple[dict, Path]:
    out = tmp_path / "walk.mp4"
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(RENDER), SCENE, str(out), str(n)],
        cwd=ROOT,
        env=_no_display_env(**env),
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), out


def test_writes_an_mp4_with_every_frame_and_the_scene_drawn(tmp_path):
    result, out = _render(tmp_path, N_FRAMES)
    assert "error" not in result, result.get("error")
    assert result["backend"] in ("osmesa", "egl")
    assert result["frames"] == N_FRAMES
    assert result["z"] < 0.5  # the box fell while the frames were taken
    assert out.stat().st_size > 5_000

    reader = imageio.get_reader(out, format="FFMPEG")
    try:
        assert reader.get_meta_data()["fps"] == pytest.approx(VIDEO.fps)
        frames = [np.asarray(f) for f in reader]
    finally:
        reader.close()
    assert len(frames) == N_FRAMES
    for f in frames:
        assert f.shape == (VIDEO.height_px, VIDEO.width_px * len(VIDEO.views), 3)
        assert f.std() > 10  # not one colour: floor, sky and box
        r, g, b = (f[..., i].astype(int) for i in range(3))
        red = (r > 60) & (r > 3 * np.maximum(g, b))
        assert red.sum() > 200  # the group-2 box is drawn, as the airframe must be
    # the camera follows the base, so the floor moves under it while it falls
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1


def test_no_usable_gl_is_one_line_that_says_what_to_install(tmp_path):
    # GLFW without a display: what mujoco does when nothing chose an offscreen backend
    result, out = _render(tmp_path, 1, MUJOCO_GL="glfw")
    assert result["backend"] == "glfw"
    message = result["error"]
    assert "\n" not in message
    assert message.startswith("video: ")
    assert "libosmesa6" in message and "prepare_offscreen_gl" in message
    assert not out.exists()
    assert issubclass(video.VideoError, InputError)


@pytest.fixture
def no_display(monkeypatch):
    for name in ("DISPLAY", "MUJOCO_GL", "PYOPENGL_PLATFORM"):
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


def _installed(monkeypatch, *libraries: str) -> None:
    def find_library(name: str) -> str | None:
        return f"lib{name}.so" if name in libraries else None

    monkeypatch.setattr(video.ctypes.util, "find_library", find_library)


def test_without_display_the_first_installed_offscreen_backend_is_chosen(no_display):
    _installed(no_display, "OSMesa", "EGL")
    assert video.prepare_offscreen_gl() == "osmesa"
    assert os.environ["MUJOCO_GL"] == "osmesa"
    assert os.environ["PYOPENGL_PLATFORM"] == "osmesa"
    assert video.prepare_offscreen_gl() == "osmesa"  # a second call changes nothing


def test_egl_when_osmesa_is_missing(no_display):
    _installed(no_display, "EGL")
    assert video.prepare_offscreen_gl() == "egl"
    assert os.environ["MUJOCO_GL"] == "egl"


def test_a_missing_library_is_never_chosen(no_display):
    # MUJOCO_GL=osmesa without libOSMesa breaks `import mujoco` itself, for every command
    _installed(no_display)
    assert video.prepare_offscreen_gl() == "glfw"
    assert "MUJOCO_GL" not in os.environ
    assert "PYOPENGL_PLATFORM" not in os.environ


def test_an_explicit_choice_or_a_display_is_kept(no_display):
    _installed(no_display, "OSMesa")
    no_display.setenv("DISPLAY", ":0")
    assert video.prepare_offscreen_gl() == "glfw"
    assert "MUJOCO_GL" not in os.environ
    no_display.setenv("MUJOCO_GL", "EGL")
    assert video.prepare_offscreen_gl() == "egl"
    assert os.environ["MUJOCO_GL"] == "EGL"
