"""The scripted reference gait (twin/envs/reference.py): its inverse kinematics against the
MuJoCo legs, the zero posture while standing, the stance foot held where it landed, and
``twin legs eval --env coupled --policy reference``."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from flights import run_twin

from legs.motion import ConstantMotion
from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.envs.reference import ReferenceGait
from twin.envs.training import load_training


@pytest.fixture(scope="module")
def training():
    return load_training()


def _gait(training) -> ReferenceGait:
    return ReferenceGait(training.legs, training.coupled.reference_gait)


def test_inverse_kinematics_puts_the_models_foot_there(training) -> None:
    gait = _gait(training)
    env = PseudoLocomotionCoupledEnv(config=training.coupled, setup=training.setup)
    plant = env.plant
    for x, z in [(0.0, -0.45), (0.12, -0.46), (-0.2, -0.40), (0.05, -0.30)]:
        q = np.array(gait.ik(x, z) * 2)  # both legs
        plant.reset(q)
        s = plant.data.sensordata
        hip = s[plant.idx.hip_pos]
        feet = s[plant.idx.foot_pos].reshape(2, 3)
        # level, heading x: the foot's offset from the hip in the sagittal plane is (x, z)
        np.testing.assert_allclose(feet[:, 0] - hip[0], x, atol=1e-6)
        np.testing.assert_allclose(feet[:, 2] - hip[2], z, atol=1e-6)
    # the zero posture is the foot under the hip, its reach below it 2 L cos(lean)
    link, lean = training.legs.model.link_length_m, training.legs.model.zero_posture_lean_rad
    np.testing.assert_allclose(gait.ik(0.0, -2 * link * np.cos(lean)), (0.0, 0.0), atol=1e-9)


def test_standing_holds_the_zero_posture_walking_the_stance_foot_stays(training) -> None:
    gait = _gait(training)
    env = PseudoLocomotionCoupledEnv(
        config=training.coupled, setup=training.setup, body_motion=ConstantMotion(0.5, 0.5, 0.05)
    )
    obs, _ = env.reset(seed=0)
    gait.attach(env)
    zero = env.obs.targets_to_action(np.zeros(4))
    np.testing.assert_allclose(gait.act(obs), zero)  # the setpoint is still 0
    planted: dict[int, list[float]] = {0: [], 1: []}
    for _ in range(60):
        obs, *_ = env.step(gait.act(obs))
        for leg in (0, 1):
            if gait._planted[leg] is not None:
                planted[leg].append(gait._planted[leg])
            elif planted[leg]:
                # a stance ended: its target stood at one point in the world
                assert max(planted[leg]) == min(planted[leg])
                planted[leg] = []
    assert env.v_setpoint_mps == pytest.approx(0.5)


def test_eval_runs_the_reference_gait(tmp_path) -> None:
    out = tmp_path / "e"
    res = run_twin(
        "legs", "eval", "--env", "coupled", "--policy", "reference", "--speeds", "0.5",
        "--episodes", "1", "--json", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["policy_meta"]["policy"] == "reference gait"
    (row,) = s["speeds"]
    assert row["speed_mps"] == 0.5 and "fell_at_x_m" in row
    assert np.isfinite(s["return_mean"])


def test_without_a_period_the_gait_follows_the_envs_similarity_clock(training) -> None:
    legs = training.setup.legs
    gc = legs.env.gait_clock.model_copy(update={"cadence": "similarity", "frequency_hz": None})
    legs = legs.model_copy(update={"env": legs.env.model_copy(update={"gait_clock": gc})})
    setup = replace(training.setup, legs=legs)
    coupled = training.coupled.model_copy(
        update={"env": training.coupled.env.model_copy(update={"clock": True})}
    )
    cfg = training.coupled.reference_gait.model_copy(update={"period_s": None, "press_m": 0.0})
    gait = ReferenceGait(legs, cfg)
    assert gait.observation == "extended+body+clock"  # the env it drives observes the clock
    env = PseudoLocomotionCoupledEnv(
        config=coupled,
        setup=setup,
        body_motion=ConstantMotion(0.5, 0.5, 0.05),
        observation=gait.observation,
        record_substeps=True,
    )
    obs, _ = env.reset(seed=0)
    gait.attach(env)
    for _ in range(40):
        action = gait.act(obs)
        # its phase is the clock's the policy observes (sine and cosine, the last two values)
        turn = 2 * np.pi * gait._phase
        np.testing.assert_allclose(obs[-2:], [np.sin(turn), np.cos(turn)], atol=1e-6)
        obs, _, fell, _, info = env.step(action)
        assert not fell
        yaw = info["substeps"]["yaw_rad"]  # each tick's heading (the eval's heading error)
        assert len(yaw) == len(info["substeps"]["pitch_rad"])
        assert np.abs(yaw).max() < np.radians(training.coupled.env.fall_heading_deg)
    assert np.abs(yaw).max() > 0.0  # the gait's yaw moment turns the body a little
    assert env.clock_now()[1] == pytest.approx(env.obs.similarity_cadence_hz(0.5))  # 1.1 Hz
