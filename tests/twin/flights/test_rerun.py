"""The Rerun recordings (twin.flights.rerun_log), read back with Rerun's own reader
(``rerun.chunk.RrdReader``): ``twin fly --video --rerun`` writes both files, with the robot's
entity paths and a sample per frame or per logged tick; the bodies' transforms compose to
MuJoCo's poses; ``twin legs eval --rerun``; the live streams of ``twin sitl`` and ``twin
bridge`` reach a receiver; without the SDK, ``--rerun`` is one line that says what to install."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from flights import REPO, SHORT, run_twin

from twin.settings import load_setup

rr = pytest.importorskip("rerun", reason="the view extra: pip install -e '.[view]'")

TAKE = str(REPO / "tests" / "data" / "motive_sample_take.csv")
# SHORT's start, cut to 0.5 s standing and 1 s walking: a few frames of everything, quickly
SCENARIO = SHORT | {
    "name": "glimpse",
    "segments": [
        SHORT["segments"][0] | {"duration_s": 0.5},
        SHORT["segments"][1] | {"duration_s": 1.0},
    ],
}
BODIES = ["base", "base/airframe", "base/thigh_L", "base/thigh_L/shin_L", "base/thigh_R",
          "base/thigh_R/shin_R"]  # fmt: skip
SERIES = ["velocity/set_mps", "velocity/true_mps", "velocity/estimate_mps", "pitch_deg",
          "height/hip_m", "height/set_m", "tether_load_n", "thrust_n", "ground_force_n/L",
          "ground_force_n/R"] + [f"rotors/{i}/thrust_n" for i in range(4)]  # fmt: skip


def _contents(path: Path, store=None) -> tuple[dict[str, int], set[str]]:
    """Rows on the simulated-time timeline by entity path, and the static entities."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a live stream's file has no footer: read it whole
        reader = rr.chunk.RrdReader(path)
        chunks = list(reader.stream(store=store))
    rows: dict[str, int] = {}
    static: set[str] = set()
    for ch in chunks:
        if ch.is_static:
            static.add(ch.entity_path)
        else:
            assert "sim_time" in ch.timeline_names, ch.entity_path
            rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    return rows, static


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rerun")
    scen = tmp / "glimpse.yaml"
    scen.write_text(yaml.safe_dump(SCENARIO))
    out = tmp / "run"
    res = run_twin(
        "fly", "--scenario", str(scen), "--out", str(out), "--json", "--no-compare",
        "--video", "--rerun", cwd=tmp,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout), out


def test_fly_writes_the_video_and_the_recording_with_the_robots_entities(flown) -> None:
    summary, out = flown
    assert (out / "flight.mp4").is_file() and summary["video_frames"] > 0
    rows, static = _contents(out / "flight.rrd")
    view = yaml.safe_load((REPO / "configs" / "view.yaml").read_text())
    tick_s = 1.0 / load_setup().twin.rates.autopilot_hz  # the default twin's, its bases merged
    ticks = round(1.5 / tick_s)
    frames = math.ceil(ticks / round(1.0 / view["rerun"]["file_hz"] / tick_s))
    assert summary["rerun_frames"] == frames
    moving = {f"/world/robot/{b}" for b in BODIES} | {
        "/world/feet/L", "/world/feet/R", "/world/contacts", "/world/ground_forces",
        "/world/tether_load",
    }  # fmt: skip
    assert set(rows) == moving | {f"/plots/{s}" for s in SERIES} | {"/events"}
    for path in moving:  # a frame after each step of the flight's frame rate, from the first
        assert rows[path] == frames, path
    for s in SERIES:
        if s.startswith("rotors/"):  # with the frames: not in the flight's record
            assert rows[f"/plots/{s}"] == frames, s
        elif s == "velocity/estimate_mps":  # at the policy's steps (20 Hz, configs/twin*.yaml)
            assert rows[f"/plots/{s}"] == round(1.5 * 20), s
        else:  # at the log rate (100 Hz)
            assert rows[f"/plots/{s}"] == round(1.5 * 100), s
    assert rows["/events"] == len(SCENARIO["segments"])
    # every geom of the robot as a static shape under its body, the feet's paths at the end
    geoms = {p for p in static if "/geoms/" in p}
    assert len(geoms) == 18 and all(p.rsplit("/geoms/", 1)[0] in moving for p in geoms)
    assert {"/world/feet/L/path", "/world/feet/R/path"} <= static


def test_the_transforms_compose_to_mujocos_poses(tmp_path) -> None:
    from aero.frames import rotate
    from twin.flights.rerun_log import RobotRecording
    from twin.flights.view_config import load_view
    from twin.robot import Robot
    from twin.settings import load_setup

    setup = load_setup()
    robot = Robot(setup, seed=0)
    path = tmp_path / "r.rrd"
    rec = RobotRecording.to_file(path, robot.plant.model, load_view().rerun, weight_n=9.8)
    step = robot.follow(setup.reference(robot.dt_s))
    for k in range(120):  # the legs moved off their start
        step(k)
    rec.log_robot(robot)
    rec.close()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chunks = list(rr.chunk.RrdReader(path).stream())
    pose = {}
    for ch in chunks:
        if ch.entity_path.startswith("/world/robot/") and not ch.is_static:
            cols = ch.to_record_batch().to_pydict()
            t = next(v for k, v in cols.items() if k.endswith(":translation"))[0][0]
            q = next(v for k, v in cols.items() if k.endswith(":quaternion"))[0][0]
            pose[ch.entity_path] = (np.array(t), np.array([q[3], q[0], q[1], q[2]]))
    data, model = robot.plant.data, robot.plant.model
    for body in BODIES:
        pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        parts = body.split("/")
        for i in range(1, len(parts) + 1):  # the chain from the world down
            t, q = pose["/world/robot/" + "/".join(parts[:i])]
            pos = pos + rotate(quat, t)
            quat = _mul(quat, q)
        b = model.body(parts[-1]).id
        np.testing.assert_allclose(pos, data.xpos[b], atol=1e-6)
        assert min(np.abs(quat - data.xquat[b]).max(), np.abs(quat + data.xquat[b]).max()) < 1e-6


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def test_legs_eval_records_each_walk_of_the_paper_env(tmp_path) -> None:
    out = tmp_path / "run"
    res = run_twin(
        "legs", "eval", "--speeds", "0.5", "--episodes", "1", "--rerun", "--out", str(out),
        "--json", cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["rerun"] == [str(out / "eval_0.5mps.rrd")]
    rows, static = _contents(out / "eval_0.5mps.rrd")
    steps = rows["/world/robot/base"]
    assert steps > 100  # the walk across the eval window, a sample per policy step
    expected = {f"/world/robot/{b}" for b in BODIES if "airframe" not in b} | {
        "/world/feet/L", "/world/feet/R", "/world/contacts", "/world/ground_forces",
        "/plots/velocity/true_mps", "/plots/pitch_deg", "/plots/height/hip_m",
    }  # fmt: skip
    assert set(rows) == expected and all(n == steps for n in rows.values())
    assert {"/world/feet/L/path", "/world/feet/R/path"} <= static


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.wallclock
def test_sitl_and_bridge_stream_live_to_a_receiver(tmp_path) -> None:
    # Rerun's own CLI as the viewer's end, headless: it saves what it receives
    port = _free_port()
    saved = tmp_path / "live.rrd"
    cli = Path(sys.executable).with_name("rerun")
    # a session of its own: the console script starts the viewer's binary as its child, and
    # the whole group is stopped at the end (terminating the script alone leaves the binary)
    server = subprocess.Popen(
        [str(cli), "--port", str(port), "--save", str(saved)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        end = time.monotonic() + 30
        while time.monotonic() < end:  # until it listens
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        sitl = run_twin(
            "sitl", "--duration", "1", "--no-realtime", "--mavlink", "udpout:127.0.0.1:9",
            "--rerun", url, "--out", str(tmp_path / "sitl"), "--json", cwd=tmp_path,
        )  # fmt: skip
        assert sitl.returncode == 0, sitl.stderr
        bridge = run_twin(
            "bridge", "--mocap", TAKE, "--duration", "1", "--rerun", url,
            "--out", str(tmp_path / "bridge"), "--json", cwd=tmp_path,
        )  # fmt: skip
        assert bridge.returncode == 0, bridge.stderr
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
    s_sitl, s_bridge = json.loads(sitl.stdout)["rerun"], json.loads(bridge.stdout)["rerun"]
    hz = yaml.safe_load((REPO / "configs" / "view.yaml").read_text())["rerun"]["live_hz"]
    # a sample every 1 / hz of simulated time, from the first step to the last, both in
    assert s_sitl["rate_hz"] == hz and s_sitl["frames"] == round(1.0 * hz) + 1
    assert s_bridge["frames"] > 0 and 0 < s_sitl["cost_frac"] < 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        stores = rr.chunk.RrdReader(saved).recordings()
    assert len(stores) == 2  # one recording each
    got = [_contents(saved, store)[0] for store in stores]
    by_kind = {("/world/tether_load" in g): g for g in got}  # the sitl robot has a tether
    live_sitl, live_bridge = by_kind[True], by_kind[False]
    assert live_sitl["/world/robot/base/airframe"] == s_sitl["frames"]
    assert live_sitl["/plots/velocity/estimate_mps"] == s_sitl["frames"]
    assert live_bridge["/world/robot/base/thigh_L/shin_L"] == s_bridge["frames"]
    assert live_bridge["/plots/servos/knee_L_rad"] == s_bridge["frames"]


@pytest.mark.parametrize(
    "args",
    [
        ["fly", "--rerun"],
        ["legs", "eval", "--rerun"],
        ["sitl", "--rerun", "rerun+http://127.0.0.1:9876/proxy", "--duration", "1"],
        ["bridge", "--mocap", TAKE, "--rerun", "rerun+http://127.0.0.1:9876/proxy"],
    ],
)
def test_without_the_sdk_rerun_is_one_line_that_says_what_to_install(args, tmp_path) -> None:
    # a `rerun` that cannot be imported, as on a base install without the extra
    stub = tmp_path / "stub" / "rerun"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text("raise ImportError('No module named rerun')\n")
    env_path = f"{tmp_path / 'stub'}:{REPO}"
    res = subprocess.run(
        [sys.executable, "-m", "twin", *args, "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PATH": "/usr/bin:/bin", "PYTHONPATH": env_path, "HOME": str(tmp_path)},
    )
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert "--rerun" in lines[0] and "pip install -e '.[view]'" in lines[0]
    assert not (tmp_path / "run").exists()


def test_a_live_url_that_is_not_rerun_s_is_one_line(tmp_path) -> None:
    res = run_twin("sitl", "--rerun", "http://127.0.0.1:9876", "--out", str(tmp_path / "r"),
                   cwd=tmp_path)  # fmt: skip
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1 and "rerun+http://" in lines[0], res.stderr
    assert not (tmp_path / "r").exists()
