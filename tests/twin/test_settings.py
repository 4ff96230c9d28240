"""The twin's config: one loader for all its files, and one-line errors that name the file and
key when they disagree."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from flights import PAPER_TWIN, write_twin_config

from twin.errors import InputError
from twin.settings import load_setup, with_physics_rate

REPO = Path(__file__).resolve().parents[2]
CONFIGS = REPO / "configs"


def test_the_default_setup_loads_consistently() -> None:
    s = load_setup(PAPER_TWIN)
    assert s.dt_us == 1000
    assert s.ticks(20, "rates.policy_hz") == 50
    assert s.ticks(100, "mocap.rate_hz") == 10
    # the twin's controller flies the height loop at PX4's defaults, the rest as aero.yaml
    assert s.aero.controller.position.p_z == 1.0
    assert s.aero.controller.attitude.p[0] == 10.0
    fast = with_physics_rate(s, 2000)
    assert fast.dt_us == 500 and fast.legs.sim.frame_skip == 100


def test_the_walking_robot_ticks_at_its_autopilots_rate() -> None:
    """configs/twin.yaml: the autopilot, the force model and the IMU every 5th physics step
    (rates.autopilot_hz 200); the loops count ticks."""
    s = load_setup()
    assert (s.substeps, s.dt_us, s.aero.dt_us) == (5, 5000, 1000)
    assert s.ticks(20, "rates.policy_hz") == 10 and s.ticks(100, "mocap.rate_hz") == 2


@pytest.mark.parametrize(
    ("rate_hz", "key"),
    [(300, "rates.autopilot_hz"), (250, "rates.policy_hz")],
)
def test_an_autopilot_rate_off_the_clock_is_one_line(rate_hz, key) -> None:
    """300 Hz is no whole number of 1 ms physics steps; 250 Hz (PX4 SITL's) is, but the
    policy's 50 ms is no whole number of its 4 ms ticks."""
    from twin.robot import Robot
    from twin.settings import with_autopilot_rate

    s = with_autopilot_rate(load_setup(), rate_hz)
    with pytest.raises(InputError, match=key) as err:
        Robot(s)
    assert "\n" not in str(err.value)


def test_a_rate_that_is_not_whole_steps_is_bad_input() -> None:
    with pytest.raises(InputError, match=r"rates\.policy_hz: 30 Hz is not a whole number"):
        load_setup(PAPER_TWIN).ticks(30, "rates.policy_hz")


def test_an_unknown_controller_section_names_the_key(tmp_path) -> None:
    path = write_twin_config(tmp_path, lambda d: d["flight_controller"].update({"altitude": {}}))
    with pytest.raises(InputError, match=r"flight_controller\.altitude: not a section"):
        load_setup(path)


def test_a_bad_controller_gain_is_caught_by_aero_s_own_model(tmp_path) -> None:
    def edit(d):
        d["flight_controller"]["position"]["p_zz"] = 1.0

    path = write_twin_config(tmp_path, edit)
    with pytest.raises(InputError, match=r"controller\.position\.p_zz: unknown key"):
        load_setup(path)


def test_a_missing_policy_file_is_bad_input(tmp_path) -> None:
    path = write_twin_config(tmp_path, lambda d: d["files"].update(policy="nope/walker.npz"))
    with pytest.raises(InputError, match=r"files\.policy: .*nope/walker\.npz not found"):
        load_setup(path)


def test_engines_at_different_steps_are_bad_input(tmp_path) -> None:
    legs = yaml.safe_load((CONFIGS / "legs.yaml").read_text())
    legs["sim"]["physics_dt_s"] = 0.0005
    (tmp_path / "legs.yaml").write_text(yaml.safe_dump(legs))
    legs_path = str(tmp_path / "legs.yaml")
    path = write_twin_config(tmp_path, lambda d: d["files"].update(legs=legs_path))
    with pytest.raises(InputError, match=r"sim\.physics_dt_s: 0\.0005 s differs"):
        load_setup(path)


def test_the_twins_servo_settings_replace_the_legs(tmp_path) -> None:
    # the robot's servos set softer (the ICS stretch): the plant's servos are that gain, the
    # rest of the servo model legs.yaml's
    path = write_twin_config(tmp_path, lambda d: d.update(servo={"kp_nm_per_rad": 10.0}))
    s = load_setup(path)
    base = load_setup(PAPER_TWIN)
    assert s.legs.servo.kp_nm_per_rad == 10.0
    assert s.legs.servo.stall_torque_nm == base.legs.servo.stall_torque_nm
    from twin.cosim.plant import Plant

    plant = Plant(s.aero, s.legs, s.twin.coupling)
    servo = plant.idx.servos
    assert (plant.model.actuator_gainprm[servo, 0] == 10.0).all()
    assert (plant.model.actuator_biasprm[servo, 1] == -10.0).all()


@pytest.mark.parametrize(
    ("servo", "says"),
    [({"kp": 10.0}, r"servo\.kp: not a key"), ({"kp_nm_per_rad": -1.0}, r"kp_nm_per_rad")],
)
def test_bad_servo_settings_are_one_line(tmp_path, servo, says) -> None:
    path = write_twin_config(tmp_path, lambda d: d.update(servo=servo))
    with pytest.raises(InputError, match=says):
        load_setup(path)


def _with_schedule(by_speed):
    def edit(d):
        d["autopilot"]["weight_support"]["by_speed"] = by_speed

    return edit


def test_the_walking_share_follows_its_speed_schedule(tmp_path) -> None:
    """``autopilot.weight_support.by_speed``: through the share at rest and each knot, linear
    between them, the last share beyond; without it, the one share at every speed."""
    plain = load_setup(PAPER_TWIN).twin.autopilot.weight_support
    assert plain.by_speed is None
    assert plain.share_at(0.0) == plain.share_at(1.5) == plain.vehicle_share
    knots = {"speeds_mps": [0.5, 1.0], "shares": [0.7, 0.55]}
    ws = load_setup(write_twin_config(tmp_path, _with_schedule(knots))).twin.autopilot
    ws = ws.weight_support
    at_rest = ws.vehicle_share
    assert ws.share_at(0.0) == at_rest
    assert ws.share_at(0.25) == pytest.approx((at_rest + 0.7) / 2)
    assert ws.share_at(0.5) == pytest.approx(0.7)
    assert ws.share_at(0.75) == pytest.approx(0.625)
    assert ws.share_at(-0.75) == pytest.approx(0.625)  # the setpoint's magnitude
    assert ws.share_at(1.0) == ws.share_at(1.8) == pytest.approx(0.55)


@pytest.mark.parametrize(
    ("by_speed", "says"),
    [
        ({"speeds_mps": [0.5, 1.0], "shares": [0.7]}, r"shares: 1 for 2 speeds_mps"),
        ({"speeds_mps": [1.0, 0.5], "shares": [0.7, 0.6]}, r"must increase strictly"),
        ({"speeds_mps": [0.0], "shares": [0.7]}, r"speeds_mps\.0"),
        ({"speeds_mps": [0.5], "shares": [1.2]}, r"shares\.0"),
    ],
)
def test_a_bad_speed_schedule_is_one_line(tmp_path, by_speed, says) -> None:
    path = write_twin_config(tmp_path, _with_schedule(by_speed))
    with pytest.raises(InputError, match=r"weight_support\.by_speed.*" + says):
        load_setup(path)


def test_the_default_twin_is_the_walking_robot_with_the_coupled_policy() -> None:
    """configs/twin.yaml, the default, is twin_paper.yaml (the robot the paper-trained walker
    flies) with the coupled policy, soft servos, the walking mode and the measured loop, and
    differs from it nowhere else."""
    paper = load_setup(PAPER_TWIN)
    walking = load_setup()
    assert walking.policy_path.name == "walker_coupled.npz"
    assert paper.policy_path.name == "walker.npz"
    assert walking.legs.servo.kp_nm_per_rad == 10.0
    assert walking.legs.servo.hip_kp_nm_per_rad == 12.5
    assert walking.twin.autopilot.walk_mode == "weight_support"
    support = walking.twin.autopilot.weight_support
    assert support.vehicle_share == 0.75
    assert support.by_speed.speeds_mps == [0.5, 1.0] and support.by_speed.shares == [0.75, 0.55]
    assert support.height_offset_m == -0.003
    assert walking.twin.policy.joint_angles == "measured"
    assert walking.twin.policy.targets == "ramp"
    back = walking.twin.model_copy(
        update={
            "files": walking.twin.files.model_copy(update={"policy": paper.twin.files.policy}),
            "servo": paper.twin.servo,
            "autopilot": walking.twin.autopilot.model_copy(
                update={
                    "walk_mode": "hold",
                    "weight_support": paper.twin.autopilot.weight_support,
                }
            ),
            "policy": walking.twin.policy.model_copy(
                update={"joint_angles": "shadow", "targets": "hold"}
            ),
            # the walking robot's ticks at 200 Hz, the paper walker's in lockstep
            "rates": paper.twin.rates,
        }
    )
    assert walking.twin.rates.autopilot_hz == 200 and paper.twin.rates.autopilot_hz is None
    assert back == paper.twin
    assert walking.aero == paper.aero and walking.estimation == paper.estimation
