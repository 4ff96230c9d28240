"""What the flight tests share (``tests/support`` is on pytest's ``pythonpath``): a short
scenario and the ``twin`` command run from this checkout."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# the twin with the paper-trained walker in the paper's loop (configs/twin.yaml, the default
# twin, is this robot with the coupled policy): what the tests of the twin's parts fly
PAPER_TWIN = REPO / "configs" / "twin_paper.yaml"

SHORT = {
    "name": "short",
    "description": "take off, walk 2.5 s at 0.5 m/s, stop",
    "accel_mps2": 0.5,
    "climb_mps": 0.05,
    "settle_s": 0.5,
    "segments": [
        {"name": "takeoff", "duration_s": 1.0, "speed_mps": 0.0, "legs": "stand"},
        {"name": "walk", "duration_s": 2.5, "speed_mps": 0.5},
        {"name": "stop", "duration_s": 1.0, "speed_mps": 0.0, "legs": "stand"},
    ],
}

# the walking bars' three segments, short: what `twin legs check --scenario` flies in the tests
CHECK = {
    "name": "check",
    "description": "take off, walk at the bars' three speeds, stop",
    "accel_mps2": 0.5,
    "climb_mps": 0.05,
    "settle_s": 0.5,
    "segments": [
        {"name": "takeoff", "duration_s": 1.0, "speed_mps": 0.0, "legs": "stand"},
        {"name": "walk_0.50", "duration_s": 2.0, "speed_mps": 0.5},
        {"name": "walk_0.75", "duration_s": 1.5, "speed_mps": 0.75},
        {"name": "walk_1.00", "duration_s": 1.5, "speed_mps": 1.0},
        {"name": "stop", "duration_s": 2.0, "speed_mps": 0.0, "legs": "stand"},
    ],
}


def write_twin_config(tmp: Path, edit, name: str = "twin_paper.yaml") -> Path:
    """``configs/<name>`` written to ``tmp`` with its files' paths made absolute, after
    ``edit(data)`` changed it in place."""
    import yaml

    from twin.config import read_yaml

    configs = REPO / "configs"
    data = read_yaml(configs / name)  # its base merged in
    data["files"] = {
        k: (str(configs / v) if k != "policy" else v) for k, v in data["files"].items()
    }
    data["bars"]["range"]["scenario"] = str(configs / data["bars"]["range"]["scenario"])
    edit(data)
    path = tmp / "twin.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_twin(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m twin ARGS`` with this checkout first on the path."""
    env = os.environ | {"PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "twin", *args], capture_output=True, text=True, cwd=cwd, env=env
    )


def fly_short(tmp: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    """``twin fly`` of :data:`SHORT` (written to ``tmp``) into ``out``, with ``--json`` and
    without the legs-eval comparison."""
    import yaml

    scen = tmp / "short.yaml"
    scen.write_text(yaml.safe_dump(SHORT))
    args = ("fly", "--scenario", str(scen), "--out", str(out), "--json", *extra, "--no-compare")
    return run_twin(*args, cwd=tmp)
