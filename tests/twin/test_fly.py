"""``twin fly`` end to end on a short scenario: the run folder, the summary's keys that other
tools read, the plots and the video; and bad input as one line with exit code 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from flights import SHORT, fly_short, run_twin

from legs.metrics import gait_metrics

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fly")
    out = tmp / "run"
    return fly_short(tmp, out, "--video"), out


def test_fly_writes_the_run_folder(flown) -> None:
    res, out = flown
    assert res.returncode == 0, res.stderr
    for name in (
        "config.yaml",
        "summary.json",
        "flight.csv",
        "physics.npz",
        "flight.mp4",
        "body_path_speed.png",
        "velocity_estimate.png",
        "feet.png",
        "thrust_load.png",
    ):
        assert (out / name).is_file(), name  # fmt: skip
    with (out / "flight.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0][:2] == ["t_s", "segment"]
    assert len(rows) - 1 == pytest.approx(4.5 * 100, abs=1)  # the log rate over the flight
    import imageio.v2 as iio

    frames = iio.get_reader(out / "flight.mp4").count_frames()
    assert frames == pytest.approx(4.5 * 25, abs=2)


def test_the_summary_has_the_keys_other_tools_read(flown) -> None:
    res, out = flown
    summary = json.loads(res.stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["completed"] is True
    assert summary["realtime_factor"] > 0
    assert summary["peak_tether_load_n"] >= summary["flight"]["mean_tether_load_n"] > 0
    legs_keys = set(gait_metrics(np.zeros((4, 2), bool), np.zeros((4, 2, 3)),
                                 np.zeros((4, 2, 3)), 0.001, midstance_trim_s=0.0))  # fmt: skip
    assert [s["name"] for s in summary["segments"]] == ["takeoff", "walk", "stop"]
    for seg in summary["segments"]:
        assert legs_keys <= set(seg)  # the same figures, the same keys as `twin legs eval`
        for key in ("speed_mps", "velocity_rmse_mps", "tracking_error_m", "peak_tether_load_n"):
            assert key in seg
    walk = summary["segments"][1]
    # 2.5 s less the 1 s ramp and the 0.5 s settle
    assert walk["speed_mps"] == 0.5 and walk["window_s"] == pytest.approx(1.0, abs=0.01)
    assert 0 < walk["velocity_rmse_mps"] < 0.2
    # the hip stays with its reference (it lags the ramp by about 0.1 m here)
    assert walk["tracking_error_m"] < 0.25


def test_the_physics_record_matches_the_summary(flown) -> None:
    _, out = flown
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "physics.npz") as z:
        load = np.linalg.norm(z["load_world_n"], axis=1)
        assert len(load) == 4500
        assert load.max() == pytest.approx(summary["peak_tether_load_n"])


def test_the_run_folder_records_the_config_that_flew(flown) -> None:
    """Issue 8: the quadrotor as the plant runs it (the legs in MuJoCo, not a point mass; a
    standing start with the CG the lever above the hip at the ride height), not aero.yaml's."""
    _, out = flown
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["aero"]["payload"]["point_mass"] is False
    assert cfg["aero"]["start"]["spin_up_s"] == 0.0
    ride = cfg["twin"]["coupling"]["ride_height_m"]
    lever = cfg["aero"]["start"]["height_m"] - ride
    assert 0.05 < lever < 0.2  # the airframe's CG above the legs' attachment point
    assert cfg["aero"]["controller"]["position"]["p_z"] == 1.0  # twin.yaml's flight_controller


def test_the_default_flight_ends_standing() -> None:
    """Issue 8's bar on the default flight (seed 0): it completes and ends with both feet down
    at least 95 % of its last second, the ground force steady (measured on seeds 0-3: 100 %,
    1.5-1.7 N, std 0.003 N)."""
    from twin.flights.fly import fly, summarise
    from twin.settings import load_setup

    setup = load_setup()
    twin, rec = fly(setup, seed=0)
    end = summarise(setup, twin, rec, seed=0, compare=False)["end"]
    assert rec.lost is None
    assert end["window_s"] == 1.0
    assert end["both_feet_down_frac"] >= 0.95 and end["both_feet_down"] is True
    assert end["ground_force_mean_n"] > 0 and end["ground_force_std_n"] < 0.2


def test_a_record_is_one_instant(flown) -> None:
    """Position and velocity in a row are of the same instant: MuJoCo moves the hip (the free
    base's origin) by the velocity a step ends with, so the position's forward difference is
    the next row's velocity, to rounding (a row mixing t with t + dt would be a step off)."""
    _, out = flown
    with np.load(out / "physics.npz") as z:
        pos, vel, dt = z["hip_pos_m"], z["hip_vel_mps"], float(z["dt_s"])
    np.testing.assert_allclose(np.diff(pos, axis=0) / dt, vel[1:], atol=1e-9)


def test_bad_input_is_one_line_and_exit_2(tmp_path) -> None:
    bad = dict(SHORT, segments=[dict(SHORT["segments"][0], sped_mps=1.0)])
    scen = tmp_path / "bad.yaml"
    scen.write_text(yaml.safe_dump(bad))
    res = run_twin("fly", "--scenario", str(scen), "--out", str(tmp_path / "r"), cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0
    assert "bad.yaml: segments.0.sped_mps: unknown key" in res.stderr
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("earlier run")
    res = run_twin("fly", "--out", str(tmp_path / "full"), cwd=tmp_path)
    assert res.returncode == 2 and (tmp_path / "full" / "keep.txt").read_text() == "earlier run"


def test_a_body_state_policy_is_one_line_exit_2(tmp_path) -> None:
    """A coupled-env policy that reads the body state (``extended+body``) cannot fly in the
    twin's onboard loop yet: bad input, not a traceback."""
    from legs.export import NumpyPolicy

    pol = NumpyPolicy([np.zeros((4, 17))], [np.zeros(4)], "tanh", {"observation": "extended+body"})
    pol.save(tmp_path / "body.npz")
    cfg = yaml.safe_load((REPO / "configs" / "twin.yaml").read_text())
    base = REPO / "configs"
    cfg["files"] = {k: str(base / v) for k, v in cfg["files"].items() if k != "policy"}
    cfg["files"]["policy"] = str(tmp_path / "body.npz")
    (tmp_path / "twin.yaml").write_text(yaml.safe_dump(cfg))
    res = run_twin("fly", "--config", str(tmp_path / "twin.yaml"), "--out", str(tmp_path / "r"),
                   cwd=tmp_path)  # fmt: skip
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "extended+body" in lines[0] and "body.npz" in lines[0]
