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


# The twin's robot through its start and a little walking, from the configured side view and
# a second one from behind: each frame's segmentation (which geom drew each pixel) against
# where the camera puts the robot.
FRAMING = """
import json, sys
from pathlib import Path
import numpy as np
from twin.flights.video import prepare_offscreen_gl, VideoWriter, robot_extent
prepare_offscreen_gl()
import imageio.v2 as imageio
import mujoco
from twin.flights.view_config import CameraView, load_view
from twin.robot import Robot
from twin.settings import load_setup

cfg = load_view().video
views = [cfg.views[0], CameraView(name="behind", azimuth_deg=0.0, elevation_deg=-15.0)]
cfg = cfg.model_copy(update={"views": views})
setup = load_setup()
robot = Robot(setup, seed=0)
m, d = robot.plant.model, robot.plant.data
step = robot.follow(setup.reference(robot.dt_s))
base = m.body("base").id
out = []
with VideoWriter(m, d, Path(sys.argv[1]), cfg) as w:
    for k in range(int(sys.argv[2])):
        step(k)
        if k % 150:
            continue
        lo, hi = robot_extent(m, d, base)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        frame = {"rgb": [], "views": []}
        for i, seg in enumerate(w.render(segmentation=True)):
            geom = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
            robot_px = (geom >= 0) & (m.geom_bodyid[np.clip(geom, 0, None)] != 0)
            rows, cols = np.flatnonzero(robot_px.any(1)), np.flatnonzero(robot_px.any(0))
            airframe = m.geom("airframe_body").id
            body = geom == airframe
            box = w.project(i, corners)
            frame["views"].append({
                "pixels": [int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max())],
                "area_frac": float(robot_px.mean()),
                "projected": [*box.min(0).tolist(), *box.max(0).tolist()],
                "aim": w.project(i, w.aim_point())[0].tolist(),
                "airframe_px": np.argwhere(body).mean(0)[::-1].tolist(),
                "airframe_projected": w.project(i, d.geom_xpos[airframe])[0].tolist(),
            })
        frame["rgb"] = np.concatenate(w.render(), axis=1)
        w.capture("t 0.00 s   stand\\nspeed set +0.00 m/s   estimated +0.00 m/s")
        out.append(frame)
imageio.imwrite(sys.argv[1] + ".png", out[0].pop("rgb"))
for f in out[1:]:
    f.pop("rgb")
print(json.dumps({"frames": out, "height_m": w.robot_height_m,
                  "fraction": cfg.robot_height_fraction, "size": [cfg.width_px, cfg.height_px]}))
"""


def test_the_robot_is_framed_where_the_camera_says(tmp_path):
    out = tmp_path / "robot.mp4"
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(FRAMING), str(out), "451"],
        cwd=ROOT,
        env=_no_display_env(),
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    w, h = result["size"]
    assert len(result["frames"]) == 4  # ticks 0, 150, 300, 450: 2.25 s at 200 Hz
    for frame in result["frames"]:
        for i, v in enumerate(frame["views"]):
            # every camera looks at the robot's aim point: the middle of its picture
            assert v["aim"] == pytest.approx([w / 2, h / 2], abs=0.5)
            # MuJoCo's own pixels of the robot inside its box as the camera projects it
            # (the box is generous for slanted capsules), and filling most of its height
            x0, y0, x1, y1 = v["pixels"]
            px0, py0, px1, py1 = v["projected"]
            assert px0 - 2 <= x0 and x1 <= px1 + 2 and py0 - 2 <= y0 and y1 <= py1 + 2, v
            assert (y1 - y0) > 0.8 * (py1 - py0), v
            # the airframe's box drawn where the camera puts its centre
            assert v["airframe_px"] == pytest.approx(v["airframe_projected"], abs=3.0)
            if i == 0:  # the side view: the standing robot's height a third of the picture's
                assert (y1 - y0 + 1) / h == pytest.approx(result["fraction"], rel=0.15), v
                assert 0.003 < v["area_frac"] < 0.05  # thin legs and a flat airframe
    reader = imageio.get_reader(out, format="FFMPEG")
    try:
        first = np.asarray(reader.get_data(0))
        assert reader.count_frames() == 4
    finally:
        reader.close()
    assert first.shape == (h, 2 * w, 3)  # the two views side by side
    raw = imageio.imread(str(out) + ".png").astype(int)
    diff = np.abs(first.astype(int) - raw).mean(axis=2)
    # the overlay darkens its corner of the first view, and the video is the render elsewhere
    assert diff[:30, :150].mean() > 30 and diff[h // 2 :, w:].mean() < 8


def test_a_bad_view_config_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "view.yaml"
    text = (ROOT / "configs" / "view.yaml").read_text().replace("  fps: 25", "  fsp: 25")
    bad.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "twin", "fly", "--video", "--view-config", str(bad),
         "--out", str(tmp_path / "run")],
        cwd=tmp_path, env=_no_display_env(), capture_output=True, text=True,
    )  # fmt: skip
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert str(bad) in lines[0] and "video.fsp: unknown key (did you mean 'fps'?)" in lines[0]
    assert not (tmp_path / "run").exists()
