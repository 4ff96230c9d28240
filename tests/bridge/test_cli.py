"""`twin sitl` as a user runs it: bad input is one line and exit code 2 before any work; a short
unpaced run leaves its run folder (resolved config, time series, tlog, summary); so does
`twin sitl --physics-for ardupilot` served with ArduPilot's packets from the test."""

from __future__ import annotations

import json
import socket
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

TWIN = str(Path(sys.executable).parent / "twin")


def _twin(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([TWIN, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--personality", "inav"], "--personality"),
        (["--mavlink", "udpout:nohost"], "--mavlink"),
        (["--signing-key", "missing.key"], "--signing-key"),
        (["--duration", "-1"], "--duration"),
        (["--speedup", "0"], "--speedup"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, names, tmp_path):
    r = _twin("sitl", *args, "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and names in lines[0], r.stderr


@pytest.mark.wallclock
def test_speedup_paces_faster_than_the_wall_clock(tmp_path):
    r = _twin(
        "sitl", "--duration", "2", "--speedup", "2", "--mavlink", "udpout:127.0.0.1:9",
        "--out", str(tmp_path / "run"), "--json", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    # paced: the wall time is the simulated time over the speed-up, never less
    assert s["sim_s"] == pytest.approx(2.0) and s["wall_s"] >= 1.0


def test_a_short_run_leaves_its_run_folder(tmp_path):
    out = tmp_path / "run"
    r = _twin(
        "sitl", "--duration", "1", "--no-realtime", "--mavlink", "udpout:127.0.0.1:9",
        "--out", str(out), "--json", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["sim_s"] == pytest.approx(1.0) and not summary["armed"]
    assert summary["messages_sent"]["HEARTBEAT"] == 1
    assert summary["messages_sent"]["ATTITUDE"] == 50
    assert (out / "config.yaml").is_file()
    rows = (out / "sitl.csv").read_text().splitlines()
    assert len(rows) == 1 + 100  # header and 1 s at 100 Hz
    log = mavutil.mavlink_connection(str(out / "flight.tlog"))
    n = 0
    while log.recv_msg() is not None:
        n += 1
    assert n == sum(summary["messages_sent"].values())


# --- twin sitl --physics-for ardupilot ---------------------------------------------------------


def _free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--physics-for", "px4"], "--physics-for"),
        (["--physics-for", "ardupilot", "--mavlink", "udpout:127.0.0.1:9"], "--mavlink"),
        (["--physics-for", "ardupilot", "--personality", "px4"], "--personality"),
        (["--physics-for", "ardupilot", "--no-realtime"], "--no-realtime"),
        (["--physics-for", "ardupilot", "--json-port", "70000"], "--json-port"),
        (["--physics-for", "ardupilot", "--duration", "0"], "--duration"),
        (["--json-port", "9002"], "--json-port"),
        (["--physics-for", "ardupilot", "--config", "missing.yaml"], "missing.yaml"),
    ],
)
def test_physics_for_bad_input_is_one_line_exit_2(args, names, tmp_path):
    r = _twin("sitl", *args, "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and names in lines[0], r.stderr
    assert not (tmp_path / "run").exists()


def test_physics_for_a_bad_config_key_and_a_port_in_use(tmp_path):
    shipped = Path(__file__).resolve().parents[2] / "configs" / "ardupilot.yaml"
    bad = tmp_path / "ardupilot.yaml"
    bad.write_text(shipped.read_text().replace("pwm_min_us: 1000", "pwm_min_us: -5"))
    r = _twin("sitl", "--physics-for", "ardupilot", "--config", str(bad), cwd=tmp_path)
    assert r.returncode == 2 and "motors.pwm_min_us" in r.stderr and str(bad) in r.stderr
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    try:
        port = str(busy.getsockname()[1])
        r = _twin(
            "sitl", "--physics-for", "ardupilot", "--json-host", "127.0.0.1", "--json-port",
            port, "--out", str(tmp_path / "run"), cwd=tmp_path,
        )  # fmt: skip
    finally:
        busy.close()
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "--json-port" in lines[0], r.stderr


def _serve_ardupilot(tmp_path: Path, *, rate_hz: int, frames: int, duration: str):
    """``twin sitl --physics-for ardupilot`` in a subprocess, ArduPilot's packets from here
    (one at a time, the next when the reply came, as SITL's lockstep)."""
    port = _free_udp_port()
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [TWIN, "sitl", "--physics-for", "ardupilot", "--json-host", "127.0.0.1",
         "--json-port", str(port), "--duration", duration, "--out", str(out), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )  # fmt: skip
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(0.2)
    replies, k = [], 0
    try:
        while proc.poll() is None and k < frames:
            sock.sendto(
                struct.pack("<HHI16H", 18458, rate_hz, k, *([1000] * 16)), ("127.0.0.1", port)
            )
            try:
                replies.append(sock.recv(65536))
                k += 1
            except TimeoutError:
                pass  # still starting: ArduPilot re-sends the frame too
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        sock.close()
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, stdout, stderr, replies, out


def test_physics_for_ardupilot_serves_a_run_and_leaves_its_folder(tmp_path):
    code, stdout, stderr, replies, out = _serve_ardupilot(
        tmp_path, rate_hz=1000, frames=1000, duration="0.2"
    )
    assert code == 0, stderr
    summary = json.loads(stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["sim_s"] == pytest.approx(0.2) and summary["frames"] == 200
    assert summary["packets"] == summary["frames"] + summary["repeated_frames"]
    assert summary["frame_rate_hz"] == 1000 and summary["held_at_end"]
    assert json.loads(replies[-1])["timestamp"] == pytest.approx(0.2)
    rows = (out / "ardupilot.csv").read_text().splitlines()
    assert rows[0].startswith("t_s,frame_count,motor1_pwm_us") and len(rows) == 1 + 20  # 100 Hz
    assert "ardupilot" in (out / "config.yaml").read_text()
    assert "sim_vehicle.py -v ArduCopter -f JSON --add-param-file=" in stderr


def test_physics_for_ardupilot_at_sitl_default_rate_is_one_line_exit_2(tmp_path):
    code, _, stderr, replies, out = _serve_ardupilot(tmp_path, rate_hz=1200, frames=1, duration="1")
    lines = [ln for ln in stderr.splitlines() if ln.startswith("error: ")]
    assert code == 2 and not replies and len(lines) == 1, stderr
    assert "1200 Hz" in lines[0] and "SIM_RATE_HZ" in lines[0]
    # what the run had written stays: its resolved config and the series' header
    assert (out / "config.yaml").is_file() and (out / "ardupilot.csv").is_file()


def test_bench_ardupilot_smoke(tmp_path):
    out = tmp_path / "run"
    r = _twin("bench", "ardupilot", "--frames", "300", "--out", str(out), "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s == json.loads((out / "summary.json").read_text())
    assert s["frames"] == 300 and s["sim_s"] == pytest.approx(0.3)
    assert s["off_rig"] and 0.0 < s["climbed_m"] < 0.3  # lifting off towards 0.3 m
    assert {"physics_us_per_frame", "served_us_per_frame", "protocol_ratio"} <= set(s)
    r = _twin("bench", "ardupilot", "--frames", "1", cwd=tmp_path)
    assert r.returncode == 2 and "--frames" in r.stderr
