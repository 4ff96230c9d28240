"""The `twin` command line as a user runs it: the groups it lists, and `--seed` checked by every
command before any work (no run folder, one line, exit code 2)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

TWIN = str(Path(sys.executable).parent / "twin")  # the console script of this venv
CLI_DIR = Path(__file__).resolve().parents[3] / "twin" / "cli"

SEEDED = [
    ["legs", "train"],
    ["legs", "eval"],
    ["aero", "check"],
    ["fly"],
    ["bench"],
    ["bench", "legs"],
    ["bench", "aero"],
    ["bench", "sitl"],
    ["bench", "train"],
    ["sitl"],
    ["bridge"],
]


def _twin(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([TWIN, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def _one_error_line(r: subprocess.CompletedProcess[str]) -> str:
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines[0]


@pytest.mark.parametrize("command", SEEDED, ids=" ".join)
@pytest.mark.parametrize("seed", ["-1", "2147483648"])  # JSBSim's randomseed is a C int
def test_a_bad_seed_is_one_line_exit_2_and_no_run_folder(
    command: list[str], seed: str, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    r = _twin(*command, "--seed", seed, "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    line = _one_error_line(r)
    assert "--seed" in line and seed in line
    assert r.stdout == ""
    assert list(tmp_path.iterdir()) == []  # neither --out nor a runs/ folder


def test_the_bench_group_checks_its_seed_before_a_part(tmp_path: Path) -> None:
    r = _twin("bench", "--seed", "-3", "legs", "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert r.returncode == 2
    assert "--seed" in _one_error_line(r)
    assert list(tmp_path.iterdir()) == []


def test_help_lists_the_groups() -> None:
    r = _twin("--help")
    assert r.returncode == 0, r.stderr
    for name in ("fly", "legs", "aero", "bench"):
        assert f" {name} " in r.stdout
    r = _twin("bench", "--help")
    assert r.returncode == 0, r.stderr
    assert " aero " in r.stdout and " legs " in r.stdout and "--seconds" in r.stdout
    r = _twin("legs", "--help")
    assert " train " in r.stdout and " eval " in r.stdout and " export " in r.stdout
    assert " check " in _twin("aero", "--help").stdout


def test_the_cli_loads_no_engine_before_main() -> None:
    # main() must choose mujoco's GL backend before mujoco is imported, and --help stays fast
    code = (
        "import sys, twin.cli; "
        "print(sorted(m for m in ('mujoco', 'jsbsim', 'torch', 'stable_baselines3', "
        "'matplotlib') if m in sys.modules))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def test_command_modules_do_not_import_the_package_that_composes_them() -> None:
    for path in CLI_DIR.glob("*.py"):
        if path.name == "__init__.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "twin.cli":
                pytest.fail(f"{path.name} imports from twin.cli: an import circle")
            if isinstance(node, ast.Import) and any(a.name == "twin.cli" for a in node.names):
                pytest.fail(f"{path.name} imports twin.cli: an import circle")
