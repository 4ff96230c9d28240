"""`twin bridge` as a user runs it: bad input is one line and exit code 2 with no run folder; a
recorded Motive take replayed as if live to a microcontroller relay on a pty leaves its run
folder; SIGUSR1 stops the servo output."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sim_hardware import LineRelay

TWIN = str(Path(sys.executable).parent / "twin")
TAKE = str(Path(__file__).resolve().parents[1] / "data" / "motive_sample_take.csv")


def _twin(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([TWIN, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def _hardware(path: Path, old: str, new: str) -> Path:
    """configs/hardware.yaml with one setting changed, written to ``path``."""
    text = (Path(__file__).resolve().parents[2] / "configs" / "hardware.yaml").read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--mocap", "missing.csv"], "--mocap"),
        (["--mocap", "http://motive"], "--mocap"),
        (["--mocap", "natnet://"], "--mocap"),
        (["--mocap", "natnet://host?multicast=1"], "--mocap"),
        (["--mocap", TAKE, "--servos", "ics:/dev/does-not-exist"], "--servos"),
        (["--mocap", TAKE, "--servos", "dynamixel:/dev/ttyUSB0"], "--servos"),
        (["--mocap", TAKE, "--vehicle", "udpout:nohost"], "--vehicle"),
        (["--mocap", TAKE, "--duration", "0"], "--duration"),
        (["--mocap", TAKE, "--config", "bad.yaml"], "servos.rate_hz"),
        (["--mocap", TAKE, "--signing-key", "missing.key"], "--signing-key"),
        # the default walker (configs/twin.yaml) reads the autopilot and the servos' replies
        (["--mocap", TAKE, "--twin-config", "TWIN_YAML", "--servos", "ics:x"], "--vehicle"),
        (
            ["--mocap", TAKE, "--twin-config", "TWIN_YAML", "--vehicle", "udpin:0.0.0.0:0"],
            "--servos",
        ),  # fmt: skip
        (
            [
                "--mocap",
                TAKE,
                "--twin-config",
                "TWIN_YAML",
                "--vehicle",
                "udpin:0.0.0.0:0",
                "--servos",
                "line:/dev/null",
            ],
            "--servos",
        ),  # fmt: skip
    ],
)
def test_bad_input_is_one_line_exit_2(args, names, tmp_path):
    _hardware(tmp_path / "bad.yaml", "rate_hz: 100 ", "rate_hz: -100 ")
    twin_yaml = str(Path(__file__).resolve().parents[2] / "configs" / "twin.yaml")
    args = [twin_yaml if a == "TWIN_YAML" else a for a in args]
    r = _twin("bridge", *args, "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and names in lines[0], r.stderr
    assert not (tmp_path / "run").exists() and not (tmp_path / "runs").exists()


def test_bench_bridge_prints_the_chains_figures(tmp_path):
    """`twin bench bridge`: the default walker through the whole chain, the same figures as
    the chain's test (tests/twin/hardware/test_chain_walker.py), in summary.json."""
    out = tmp_path / "run"
    r = _twin("bench", "bridge", "--personality", "px4", "--out", str(out), "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s == json.loads((out / "summary.json").read_text()) and s["passed"]
    (f,) = s["flights"]
    assert f["personality"] == "px4" and f["vehicle"]["mode"] == "OFFBOARD"
    assert f["walk"]["both_feet_off_frac"] <= s["bars"]["both_feet_off_frac"]
    assert f["latency_ms"]["max"] <= f["latency_ms"]["budget"]


@pytest.mark.wallclock
def test_a_take_to_a_relay_then_the_kill_signal(tmp_path):
    out = tmp_path / "run"
    # the relay is a thread of this process, not a servo: on a busy machine it may answer later
    # than a servo's 5 ms (hardware.yaml), and no fault is what the test is about
    cfg = _hardware(tmp_path / "hw.yaml", "reply_timeout_s: 0.005 ", "reply_timeout_s: 0.1 ")
    with LineRelay() as relay:
        proc = subprocess.Popen(
            [
                TWIN,
                "bridge",
                "--mocap",
                TAKE,
                "--servos",
                f"line:{relay.name}",
                "--duration",
                "3",
                "--config",
                str(cfg),
                "--out",
                str(out),
                "--json",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=tmp_path,
        )
        try:
            end = time.monotonic() + 60
            while len(relay.lines) < 100 and time.monotonic() < end and proc.poll() is None:
                time.sleep(0.02)
            assert len(relay.lines) >= 100, proc.stderr.read() if proc.poll() is not None else ""
            proc.send_signal(signal.SIGUSR1)
            time.sleep(0.3)
            at_kill = len(relay.lines)
            stdout, stderr = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        after = len(relay.lines)
    assert proc.returncode == 0, stderr
    summary = json.loads(stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["killed"] and summary["mode_s"]["killed"] > 0.5
    assert summary["servos"]["protocol"] == "line" and summary["servos"]["faults"] == 0
    assert after == at_kill  # not one line after the kill
    assert summary["mocap"]["valid"] > 100 and summary["mode_s"]["walk"] > 0.5
    assert (out / "config.yaml").is_file()
    rows = (out / "bridge.csv").read_text().splitlines()
    assert rows[0].startswith("t_s,mode,why") and any(",killed," in r for r in rows[1:])
    assert "legs killed" in stderr
