"""`twin sitl` as a user runs it: bad input is one line and exit code 2 before any work; a short
unpaced run leaves its run folder (resolved config, time series, tlog, summary)."""

from __future__ import annotations

import json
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
