"""``twin fly`` end to end on a short scenario: the run folder, the summary's keys that other
tools read, the plots and the video; and bad input as one line with exit code 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from flights import PAPER_TWIN, SHORT, fly_short, run_twin

from legs.config import LegsConfig
from legs.env import observation_name, observation_parts
from legs.export import NumpyPolicy
from legs.metrics import gait_metrics
from twin.config import load

REPO = Path(__file__).resolve().parents[3]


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
    # the walking body's figures (issue 9): the shipped policy pitches the airframe by degrees
    pitch, hip = walk["airframe_pitch_deg"], walk["hip_height_error_m"]
    assert 0.0 < pitch["std"] < pitch["max_abs"] < 45.0 and 0.0 < hip["p95"] < 0.2


def test_the_physics_record_matches_the_summary(flown) -> None:
    _, out = flown
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "physics.npz") as z:
        load = np.linalg.norm(z["load_world_n"], axis=1)
        assert len(load) == round(4.5 / float(z["dt_s"]))  # every tick of the 4.5 s flight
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

    setup = load_setup(PAPER_TWIN)
    twin, rec = fly(setup, seed=0)
    end = summarise(setup, twin, rec, seed=0, compare=False)["end"]
    assert rec.lost is None
    assert end["window_s"] == 1.0
    assert end["both_feet_down_frac"] >= 0.95 and end["both_feet_down"] is True
    assert end["ground_force_mean_n"] > 0 and end["ground_force_std_n"] < 0.2


def test_a_record_is_one_instant(tmp_path) -> None:
    """Position and velocity in a row are of the same instant: MuJoCo moves the hip (the free
    base's origin) by the velocity a step ends with, so in lockstep (a tick of one physics
    step) the position's forward difference is the next row's velocity, to rounding (a row
    mixing t with t + dt would be a step off)."""
    import yaml

    from twin.flights.fly import fly
    from twin.settings import load_setup, with_autopilot_rate

    scen = tmp_path / "short.yaml"
    scen.write_text(yaml.safe_dump(SHORT))
    setup = with_autopilot_rate(load_setup(scenario=scen), None)
    _, rec = fly(setup, seed=0)
    pos, vel, dt = rec.hip_pos_m, rec.hip_vel_mps, rec.dt_s
    assert dt == setup.aero.dt_us * 1e-6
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


def _body_policy_config(tmp_path, loop: str):
    """configs/twin_paper.yaml with a policy that observes the body state (``extended+body``, as the
    coupled env trains) whose hip targets follow the body's pitch (the observation's 16th
    value), in the ``loop`` policy loop."""
    from legs.export import NumpyPolicy

    w = np.zeros((4, 19))
    w[0, 15] = w[2, 15] = 5.0  # both hips: 5 x pitch (rad), in normalised action (clipped)
    pol = NumpyPolicy([w], [np.zeros(4)], "tanh", {"observation": "extended+body"})
    pol.save(tmp_path / "body.npz")
    from twin.config import read_yaml

    cfg = read_yaml(PAPER_TWIN)  # its base merged in
    base = REPO / "configs"
    cfg["files"] = {k: str(base / v) for k, v in cfg["files"].items() if k != "policy"}
    cfg["files"]["policy"] = str(tmp_path / "body.npz")
    cfg["policy"]["joint_angles"] = loop
    (tmp_path / "twin.yaml").write_text(yaml.safe_dump(cfg))
    return tmp_path / "twin.yaml"


def test_a_body_state_policy_in_the_shadow_loop_is_one_line_exit_2(tmp_path) -> None:
    """A coupled-env policy reads the body state, which the shadow's body (the paper's, that
    cannot move) does not have: bad input in one line, not a traceback."""
    config = _body_policy_config(tmp_path, "shadow")
    res = run_twin("fly", "--config", str(config), "--out", str(tmp_path / "r"), cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "extended+body" in lines[0] and "measured" in lines[0]
    assert "twin.yaml: policy.joint_angles" in lines[0]


def test_a_body_state_policy_flies_in_the_measured_loop_on_the_autopilots_readings() -> None:
    """In the measured loop the onboard loop gives a ``+body`` policy the body state from the
    autopilot's readings (twin.onboard.loop.body_state, as the coupled env): the policy above
    moves its hips with the airframe's pitch, exactly as that function computes it."""
    import tempfile

    from twin.onboard.loop import body_state
    from twin.robot import Robot
    from twin.scenario import reference
    from twin.settings import load_setup

    with tempfile.TemporaryDirectory() as tmp:
        setup = load_setup(_body_policy_config(Path(tmp), "measured"))
        twin = Robot(setup, seed=0)
    ref = reference(setup.scenario, setup.twin.coupling.ride_height_m, twin.dt_s)
    step = twin.follow(ref)
    start = int(np.flatnonzero(~ref.stand)[0])
    hips, want = [], []
    for k in range(start + 2000):
        if k >= start and k % twin.policy_ticks == 0:
            r = twin.plant.readings().copy()
        step(k)
        if k >= start and k % twin.policy_ticks == 0:
            body = body_state(r, twin.lever_m, setup.twin.coupling.ride_height_m, twin.fc.yaw_hold)
            want.append(
                float(
                    twin.onboard.obs.action_to_targets(
                        np.clip(5.0 * body[2], -1.0, 1.0) * np.ones(4)
                    )[0]
                )
            )
            hips.append(float(twin.onboard._targets[0]))
    np.testing.assert_allclose(hips, want, atol=1e-6)  # the observation is float32
    assert np.ptp(hips) > 0.01  # the airframe pitched and the hips followed


def _flying(edit):
    """A ``Robot`` on ``_body_policy_config`` in the measured loop after ``edit(cfg)`` changed
    its YAML (inside the config's folder), with the default scenario's reference: the twin, the
    function that steps it, and the first walking step."""
    import tempfile

    from twin.robot import Robot
    from twin.scenario import reference
    from twin.settings import load_setup

    with tempfile.TemporaryDirectory() as tmp:
        path = _body_policy_config(Path(tmp), "measured")
        cfg = yaml.safe_load(path.read_text())
        edit(cfg)
        path.write_text(yaml.safe_dump(cfg))
        twin = Robot(load_setup(path), seed=0)
    ref = reference(twin.setup.scenario, twin.setup.twin.coupling.ride_height_m, twin.dt_s)
    return twin, twin.follow(ref), int(np.flatnonzero(~ref.stand)[0])


def test_a_policy_that_stands_runs_through_the_stand_on_the_estimate() -> None:
    """``policy.stand: policy``: standing, the legs are the policy's, fed the estimator's
    speed as walking (the coupled env's standing phases); ``zero_pose`` holds them still."""
    knees = {}
    for stand in ("policy", "zero_pose"):

        def edit(cfg, stand=stand):
            w = np.zeros((4, 19))
            w[1, 0] = w[3, 0] = 50.0  # both knees: 50 x the observed speed (m/s), clipped
            NumpyPolicy([w], [np.zeros(4)], "tanh", {"observation": "extended+body"}).save(
                cfg["files"]["policy"]
            )
            cfg["policy"]["stand"] = stand

        twin, step, start = _flying(edit)
        got, want = [], []
        for k in range(start):
            step(k)
            if k % twin.policy_ticks == 0:
                obs = twin.onboard.obs  # the observation clips the speed to its range
                v = np.clip(np.float32(twin.onboard.v_forward_est), obs.low[0], obs.high[0])
                want.append(obs.action_to_targets(np.clip(50.0 * v, -1, 1))[1])
                got.append(float(twin.onboard._targets[1]))
        knees[stand] = (np.array(got), np.array(want))
    got, want = knees["policy"]
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert np.ptp(got) > 0.01  # the estimate's noise moves them: the policy runs
    np.testing.assert_array_equal(knees["zero_pose"][0], 0.0)


def _clock_policy(path, frequency_hz: float) -> None:
    """A ``+clock`` policy whose hip targets follow the clock's sine (its 20th value)."""
    w = np.zeros((4, 21))
    w[0, 19] = w[2, 19] = 0.5  # both hips: half the sine, in normalised action
    meta = {
        "observation": "extended+body+clock",
        "gait_clock": {"frequency_hz": frequency_hz, "duty": 0.6},
    }
    NumpyPolicy([w], [np.zeros(4)], "tanh", meta).save(path)


def test_a_clock_policy_reads_the_clock_counted_in_policy_steps() -> None:
    """The onboard loop counts the gait clock in policy steps from its reset (the coupled env
    from its reset): the hips follow the sine of legs.yaml's clock, walking or standing."""
    gc = None
    legs_clock = load(REPO / "configs" / "legs.yaml", LegsConfig).env.gait_clock

    def edit(cfg):
        nonlocal gc
        _clock_policy(cfg["files"]["policy"], legs_clock.frequency_hz)
        cfg["policy"]["stand"] = "policy"

    twin, step, start = _flying(edit)
    gc = twin.setup.legs.env.gait_clock
    got, want = [], []
    for k in range(start + 400):
        step(k)
        if k % twin.policy_ticks == 0:
            n = k // twin.policy_ticks
            turn = 2 * np.pi * gc.frequency_hz * n * twin.setup.legs.sim.policy_dt_s
            want.append(twin.onboard.obs.action_to_targets(np.full(4, 0.5 * np.sin(turn)))[0])
            got.append(float(twin.onboard._targets[0]))
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_a_policy_on_another_clock_is_one_line_exit_2(tmp_path) -> None:
    config = _body_policy_config(tmp_path, "measured")
    _clock_policy(tmp_path / "body.npz", 3.0)  # not legs.yaml's clock
    res = run_twin("fly", "--config", str(config), "--out", str(tmp_path / "r"), cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "gait clock" in lines[0] and "env.gait_clock" in lines[0]


@pytest.mark.parametrize(("key", "value"), [("stand", "policy"), ("targets", "ramp")])
def test_measured_loop_options_in_the_shadow_loop_are_one_line_exit_2(tmp_path, key, value):
    config = _body_policy_config(tmp_path, "measured")
    cfg = yaml.safe_load(config.read_text())
    cfg["policy"] |= {"joint_angles": "shadow", key: value}
    cfg["files"]["policy"] = str(REPO / "legs" / "policies" / "walker.npz")
    config.write_text(yaml.safe_dump(cfg))
    res = run_twin("fly", "--config", str(config), "--out", str(tmp_path / "r"), cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and f"policy.{key}" in lines[0] and "measured" in lines[0]


def test_ramped_targets_slew_from_the_servos_last_to_the_policys_new() -> None:
    """``policy.targets: ramp`` in the twin's onboard loop: within each policy period the
    servos' targets go in equal steps from where they were to the policy's new targets, as the
    coupled env trains (tests/twin/envs/test_envs.py)."""
    twin, step, start = _flying(lambda cfg: cfg["policy"].update(targets="ramp"))
    n = twin.policy_ticks
    servos, goals = [], []
    for k in range(start + 40 * n):
        step(k)
        servos.append(twin.servos.copy())
        goals.append(twin.onboard._targets.copy())
    servos, goals = np.array(servos), np.array(goals)
    f = (np.arange(1, n + 1) / n)[:, None]
    moved = 0.0
    for p in range(start + n - start % n, len(servos) - n, n):
        was, goal = servos[p - 1], goals[p]
        np.testing.assert_allclose(servos[p : p + n], was + f * (goal - was), atol=1e-12)
        moved = max(moved, float(np.abs(goal - was).max()))
    assert moved > 0.01  # the policy's targets moved, and the servos ramped to them


def test_body_state_from_readings() -> None:
    """Hip height above the ride height (the CG the lever above the hip, tilted by roll and
    pitch), vertical speed up, pitch and pitch rate, from NED readings."""
    from twin.onboard.loop import body_state

    r = np.zeros(14)
    r[2], r[5], r[6], r[7], r[10] = -0.60, -0.2, 0.1, -0.3, 0.5  # down, v_d, roll, pitch, q
    r[8], r[11] = 3.0, -0.7  # yaw (NED), r
    got = body_state(r, 0.1, 0.47, -3.0)  # 6 rad apart: 6 - 2 pi the heading error
    want = [0.60 - 0.1 * np.cos(0.1) * np.cos(-0.3) - 0.47, 0.2, -0.3, 0.5, 6.0 - 2 * np.pi, -0.7]
    np.testing.assert_allclose(got, want, atol=1e-15)


def _without_clock(policy: NumpyPolicy) -> NumpyPolicy:
    """``policy`` with the gait clock's inputs (the last two) cut, its mirror with them."""
    base, body, clock = observation_parts(policy.observation)
    if not clock:
        return policy
    meta = policy.meta | {"observation": observation_name(base, body, False)}
    meta.pop("gait_clock", None)
    if "mirror" in meta:
        m = meta["mirror"]
        meta["mirror"] = m | {"obs_perm": m["obs_perm"][:-2], "obs_sign": m["obs_sign"][:-2]}
    weights = [policy.weights[0][:, :-2], *policy.weights[1:]]
    return NumpyPolicy(weights, policy.biases, policy.activation, meta)


@pytest.mark.parametrize("noise_rad", [0.0, None])
def test_the_servos_readout_noise_breaks_a_symmetric_policys_mirror_image(noise_rad) -> None:
    """The committed coupled policy is mirror-symmetric by construction: from the stand's exact
    zero posture, with exact joint readings, its legs move as one through the walk (both feet
    off most of the time, issue 9).  The robot's servos report their positions with noise
    (twin.yaml ``servo.position_noise_rad``, the default), and that breaks the mirror image:
    the legs part within the first walking seconds.  (A gait clock is itself a left-right
    difference, the mirror moving it on by half a cycle: a ``+clock`` policy is taken without
    its clock inputs, which keeps it symmetric.)"""
    coupled = _without_clock(NumpyPolicy.load(REPO / "legs" / "policies" / "walker_coupled.npz"))

    def edit(cfg):
        coupled.save(cfg["files"]["policy"])
        if noise_rad is not None:
            cfg["servo"] = {"position_noise_rad": noise_rad}

    twin, step, start = _flying(edit)
    assert twin.setup.legs.servo.position_noise_rad == (5.9e-4 if noise_rad is None else 0.0)
    hips = []
    for k in range(start + round(2.0 / twin.dt_s)):
        step(k)
        if k >= start:
            hips.append(twin.plant.legs.joint_angles()[[0, 2]].copy())
    hips = np.array(hips)
    left_less_right = np.abs(hips[:, 0] - hips[:, 1])
    assert np.ptp(hips[:, 0]) > 0.1  # the policy swings the hips in both cases
    if noise_rad == 0.0:
        assert left_less_right.max() < 1e-9  # as one, to the physics' rounding
    else:
        assert left_less_right.max() > 0.1


def test_feet_are_drawn_along_the_path_walked_after_a_turn() -> None:
    """``feet.png`` draws each foot against its place along the reference's path: a leg
    walked along y after a 90 degree turn spreads over the metre walked, not edge-on at one
    x; a foot standing still stays put, one ahead of the hip stays that far ahead."""
    from types import SimpleNamespace

    from twin.flights.plots import along_path_m

    dt, v, n = 0.01, 0.5, 200  # two legs of 1 m, the second after a turn to the left
    s = np.arange(2 * n) * dt * v
    first = s < 1.0
    pos = np.zeros((2 * n, 3))
    pos[first, 0] = s[first]
    pos[~first, 0], pos[~first, 1] = 1.0, s[~first] - 1.0
    yaw = np.where(first, 0.0, np.pi / 2)
    ref = SimpleNamespace(dt_s=dt, speed_mps=np.full(2 * n, v), yaw_rad=yaw, position_m=pos)
    heading = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    feet = np.zeros((2 * n, 2, 3))
    feet[:, 0] = pos + 0.1 * heading  # 10 cm ahead of the reference point, always
    feet[:, 1] = pos[n + 50]  # standing where the reference is a quarter into the second leg
    along = along_path_m(SimpleNamespace(ref=ref, foot_pos_m=feet))
    np.testing.assert_allclose(along[:, 0], s + 0.1, atol=1e-9)
    second = along[n:, 0]
    assert second.max() - second.min() == pytest.approx(1.0 - dt * v)  # not 0: edge-on
    np.testing.assert_allclose(along[n:, 1], s[n + 50], atol=1e-9)  # still, on the y leg
