"""configs/aero.yaml: the shipped file validates, and bad input is one line naming the file,
the key and the reason (twin.config's InputError, exit code 2 on the command line)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from aero import AeroFile
from twin.config import load
from twin.errors import InputError

from .conftest import CONFIG_PATH


def _write(tmp_path: Path, mutate) -> Path:
    data = yaml.safe_load(CONFIG_PATH.read_text())
    mutate(data)
    p = tmp_path / "aero.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_shipped_config_loads() -> None:
    cfg = load(CONFIG_PATH, AeroFile)
    assert cfg.vehicle.physics_rate_hz == 1000


@pytest.mark.parametrize(
    ("mutate", "key", "reason"),
    [
        (lambda d: d["vehicle"].update(rate_hz=1000), "vehicle.rate_hz", "unknown key"),
        (
            lambda d: d["vehicle"].update(physics_rate_hz="fast"),
            "vehicle.physics_rate_hz",
            "integer",
        ),
        (
            lambda d: d["vehicle"]["payload"].update(mass_kg=-1.0),
            "vehicle.payload.mass_kg",
            "greater than or equal to 0",
        ),
        (
            lambda d: d["vehicle"]["wind"]["turbulence"].update(kind="storm"),
            "vehicle.wind.turbulence.kind",
            "milspec",
        ),
        (
            lambda d: d["vehicle"]["controller"]["rate"].update(p=[1.0, -1.0, 1.0]),
            "vehicle.controller.rate.p.1",
            "greater than 0",
        ),
        (lambda d: d["check"].pop("load_step_n"), "check.load_step_n", "required"),
        (
            lambda d: d["check"]["published"].update(top_speed_mps=0.0),
            "check.published.top_speed_mps",
            "greater than 0",
        ),
        (
            lambda d: d["vehicle"].update(physics_rate_hz=333),
            "vehicle.physics_rate_hz",
            "not a whole number of microseconds",
        ),
        (
            lambda d: d["vehicle"].update(log_rate_hz=300),
            "vehicle.log_rate_hz",
            "must divide physics_rate_hz",
        ),
        (
            lambda d: d["vehicle"]["payload"].update(point_mass="maybe"),
            "vehicle.payload.point_mass",
            "boolean",
        ),
    ],
)
def test_bad_values_name_file_key_and_reason(tmp_path: Path, mutate, key: str, reason: str) -> None:
    p = _write(tmp_path, mutate)
    with pytest.raises(InputError) as exc:
        load(p, AeroFile)
    msg = str(exc.value)
    assert "\n" not in msg
    assert str(p) in msg and key in msg and reason in msg


def test_command_line_exit_code_2(tmp_path: Path) -> None:
    p = _write(tmp_path, lambda d: d["vehicle"]["battery"].update(initial_soc=1.5))
    r = subprocess.run(
        [str(Path(sys.executable).parent / "twin"), "aero", "check", "--config", str(p)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "vehicle.battery.initial_soc" in lines[0]


def test_log_rate_is_the_configured_one_at_any_physics_rate(vehicle) -> None:
    """The checks log at log_rate_hz whatever the physics rate (DESIGN.md: log 100 Hz)."""
    from aero.checks import Flight
    from aero.controller import Mode, Setpoint

    for rate in (1000, 500):
        cfg = vehicle.model_copy(update={"physics_rate_hz": rate})
        fl = Flight.start(cfg)
        assert fl.quad.dt * 1e6 == pytest.approx(1e6 / rate)
        fl.fly(0.5, Setpoint(Mode.POSITION, position_ned_m=fl.fc.position_hold))
        t = fl.arrays()["t"]
        assert len(t) == round(0.5 * vehicle.log_rate_hz)
        np.testing.assert_allclose(np.diff(t), 1.0 / vehicle.log_rate_hz, atol=1e-9)
