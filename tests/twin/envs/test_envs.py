"""``PseudoLocomotionCoupled-v0``: the Gymnasium API, the reward's terms, determinism under a
seed, the observation, and domain randomisation (off unless asked, always off in evaluation)."""

from __future__ import annotations

import dataclasses
import json
import math

import gymnasium as gym
import numpy as np
import pytest
from flights import PAPER_TWIN
from gymnasium.utils.env_checker import check_env

import twin.envs
from aero.readings import YAW, Readings
from legs.env import BODY_STATE
from twin.envs.config import load_coupled
from twin.envs.coupled import EXTRA_TERMS, PseudoLocomotionCoupledEnv
from twin.settings import load_setup

ALG1 = ("alive", "foot_speed", "no_support")


@pytest.fixture(scope="module")
def setup():
    return load_setup(PAPER_TWIN)


@pytest.fixture(scope="module")
def coupled():
    return load_coupled()[0]


def _env(setup, coupled, **kw) -> PseudoLocomotionCoupledEnv:
    return PseudoLocomotionCoupledEnv(config=coupled, setup=setup, **kw)


def test_registered_with_the_papers_episode_length() -> None:
    spec = gym.spec(twin.envs.ENV_ID)
    assert spec.max_episode_steps == 500
    assert spec.entry_point == "twin.envs.coupled:PseudoLocomotionCoupledEnv"


def test_gymnasiums_env_checker_passes(setup, coupled) -> None:
    # check_env resets and steps under seeds and compares: it catches a NaN in info or a
    # reset that does not reseed everything random (the mocap, Algorithm 2, the draws)
    check_env(_env(setup, coupled), skip_render_check=True)


def test_reward_is_the_sum_of_the_terms_in_info_and_the_score_algorithm_1s(setup, coupled):
    weights = {
        "hip_torque": 0.1, "ground_force": 0.2, "action_rate": 0.05, "pitch_rate": 0.01,
        "pitch": 1.0, "flight": 2.0, "feet_off": 0.5,
    }  # fmt: skip
    cfg = coupled.model_copy(
        update={"reward_terms": coupled.reward_terms.model_copy(update=weights)}
    )
    env = _env(setup, cfg)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    total = 0.0
    for _ in range(12):
        _, reward, terminated, _, info = env.step(rng.uniform(-0.3, 0.3, 4))
        terms = [info[k] for k in ALG1 + EXTRA_TERMS]
        assert reward == pytest.approx(sum(terms), abs=1e-12)
        assert info["score"] == pytest.approx(sum(info[k] for k in ALG1), abs=1e-12)
        total += info["score"]
        assert info["episode_score"] == pytest.approx(total, abs=1e-9)
        if terminated:
            break
    # the optional terms bite when weighted (the hips work, the airframe turns)
    assert info["hip_torque"] < 0 and info["pitch_rate"] < 0 and info["action_rate"] < 0
    assert info["pitch"] == pytest.approx(-(math.radians(info["pitch_deg"]) ** 2), rel=1e-9)
    assert info["pitch"] < 0
    assert info["flight"] == pytest.approx(-2.0 * info["flight_cost"], abs=1e-12)
    assert info["feet_off"] == pytest.approx(-0.5 * info["feet_off_cost"], abs=1e-12)


def test_flight_and_feet_off_terms_are_shares_of_the_step_off_the_ground(setup, coupled):
    env = _env(setup, coupled, record_substeps=True)
    env.reset(seed=2)
    rng = np.random.default_rng(4)
    shares, feet = [], []
    for _ in range(40):
        _, _, terminated, _, info = env.step(rng.uniform(-1.0, 1.0, 4))
        contact = info["substeps"]["contact"]
        off = ~contact.any(axis=1)
        assert info["flight_cost"] == pytest.approx(float(np.mean(off)), abs=1e-12)
        # each foot counts: one foot up half the step and the other down is a quarter
        assert info["feet_off_cost"] == pytest.approx(float(np.mean(~contact)), abs=1e-12)
        assert info["feet_off_cost"] >= info["flight_cost"] - 1e-12
        shares.append(info["flight_cost"])
        feet.append(info["feet_off_cost"])
        if terminated:
            break
    # thrashing legs leave the ground for part of some steps, and stand through others
    assert max(shares) > 0.0 and min(shares) < 1.0
    # and some steps have one foot up while the other stands
    assert any(f > s for f, s in zip(feet, shares, strict=True))


def test_clock_term_is_the_share_of_contacts_off_the_gait_clocks_pattern(setup, coupled):
    cfg = coupled.model_copy(
        update={"reward_terms": coupled.reward_terms.model_copy(update={"clock": 1.0})}
    )
    env = _env(setup, cfg, clock=True, record_substeps=True)
    gc = setup.legs.env.gait_clock
    dt, tick_dt = env.dt, env.plant.dt_s  # a policy step, a tick of the robot
    obs, _ = env.reset(seed=2)
    assert env.obs.kind == "extended+body+clock" and obs.shape == (21,)
    np.testing.assert_allclose(obs[-2:], [0.0, 1.0], atol=1e-7)  # the clock starts at reset
    rng = np.random.default_rng(5)
    costs = []
    for k in range(30):
        obs, _, terminated, _, info = env.step(rng.uniform(-0.5, 0.5, 4))
        turn = 2 * np.pi * gc.frequency_hz * (k + 1) * dt
        np.testing.assert_allclose(obs[-2:], [np.sin(turn), np.cos(turn)], atol=1e-6)
        # the step's ticks, the left foot down the first duty of each cycle and the
        # right half a cycle later
        phase = gc.frequency_hz * (k * dt + tick_dt * np.arange(env.frame_skip))
        wanted = np.c_[phase % 1.0 < gc.duty, (phase - 0.5) % 1.0 < gc.duty]
        moving = info["v_setpoint_mps"] >= setup.legs.env.reward.epsilon
        want = float(np.mean(info["substeps"]["contact"] != wanted)) if moving else 0.0
        assert info["clock_cost"] == pytest.approx(want, abs=1e-12)
        assert info["clock"] == pytest.approx(-info["clock_cost"], abs=1e-12)
        costs.append(info["clock_cost"])
        if terminated:
            break
    assert max(costs) > 0.0 and min(costs) < 1.0


def test_a_scheduled_duty_sets_the_clock_term_s_pattern_at_the_walking_command(
    setup, coupled
) -> None:
    """``gait_clock.duty_by_speed``: the clock term's pattern has the duty of the step's
    walking command (Algorithm 1's v_body, the setpoint the step ends at)."""
    sched = {"speeds_mps": [0.0, 0.3], "duties": [0.75, 0.5]}
    gc = setup.legs.env.gait_clock.model_copy(update={"duty_by_speed": None})
    gc = type(gc).model_validate(gc.model_dump() | {"duty_by_speed": sched})
    legs = setup.legs.model_copy(
        update={"env": setup.legs.env.model_copy(update={"gait_clock": gc})}
    )
    cfg = coupled.model_copy(
        update={"reward_terms": coupled.reward_terms.model_copy(update={"clock": 1.0})}
    )
    env = _env(dataclasses.replace(setup, legs=legs), cfg, clock=True, record_substeps=True)
    dt, tick_dt = env.dt, env.plant.dt_s
    env.reset(seed=2)
    rng = np.random.default_rng(5)
    duties = []
    for k in range(30):
        _, _, terminated, _, info = env.step(rng.uniform(-0.5, 0.5, 4))
        v = info["substeps"]["v_setpoint_mps"][-1]  # the setpoint at the step's last tick
        duty = float(np.interp(v, sched["speeds_mps"], sched["duties"]))
        phase = gc.frequency_hz * (k * dt + tick_dt * np.arange(env.frame_skip))
        wanted = np.c_[phase % 1.0 < duty, (phase - 0.5) % 1.0 < duty]
        moving = v >= setup.legs.env.reward.epsilon
        want = float(np.mean(info["substeps"]["contact"] != wanted)) if moving else 0.0
        assert info["clock_cost"] == pytest.approx(want, abs=1e-12)
        duties.append(duty)
        if terminated:
            break
    # the command ramped through the schedule: the pattern's duty changed with it
    assert max(duties) - min(duties) > 0.05


def test_a_similarity_clock_term_follows_the_observed_clock(setup, coupled) -> None:
    """``cadence: similarity``: the clock runs at the cadence of the walking command (the
    setpoint's speed at each policy tick), and the clock term's pattern on the phase and
    frequency the policy observed at the step."""
    gc = setup.legs.env.gait_clock.model_copy(
        update={"cadence": "similarity", "frequency_hz": None}
    )
    legs = setup.legs.model_copy(
        update={"env": setup.legs.env.model_copy(update={"gait_clock": gc})}
    )
    similar = dataclasses.replace(setup, legs=legs)
    cfg = coupled.model_copy(
        update={"reward_terms": coupled.reward_terms.model_copy(update={"clock": 1.0})}
    )
    with pytest.raises(ValueError, match="needs the clock in the observation"):
        _env(similar, cfg, clock=False)
    env = _env(similar, cfg, clock=True, record_substeps=True)
    tick_dt = env.plant.dt_s
    env.reset(seed=2)
    rng = np.random.default_rng(5)
    seen = []
    for k in range(40):
        phase0, hz = env.obs.clock_at(k)  # what the step's observation held
        assert hz == env.obs.similarity_cadence_hz(env.v_setpoint_mps)
        obs, _, terminated, _, info = env.step(rng.uniform(-0.5, 0.5, 4))
        phase = phase0 + hz * tick_dt * np.arange(env.frame_skip)
        wanted = np.c_[phase % 1.0 < gc.duty, (phase - 0.5) % 1.0 < gc.duty]
        moving = info["v_setpoint_mps"] >= setup.legs.env.reward.epsilon
        want = float(np.mean(info["substeps"]["contact"] != wanted)) if moving else 0.0
        assert info["clock_cost"] == pytest.approx(want, abs=1e-12)
        turn = 2 * np.pi * env.obs.clock_at(k + 1)[0]
        np.testing.assert_allclose(obs[-2:], [np.sin(turn), np.cos(turn)], atol=1e-6)
        seen.append(hz)
        if terminated:
            break
    # the command ramps from rest at reset: the clock starts slow and quickens with it
    assert 0.0 < seen[0] < 0.5 * max(seen)


def test_the_swing_height_term_is_the_swing_feet_s_shortfall_below_the_clock_s_swing(
    setup, coupled
) -> None:
    height = 0.04
    cfg = coupled.model_copy(
        update={
            "reward_terms": coupled.reward_terms.model_copy(update={"swing_height": 1.0}),
            "env": coupled.env.model_copy(update={"swing_height_m": height}),
        }
    )
    with pytest.raises(ValueError, match="swing_height needs env.swing_height_m"):
        _env(setup, coupled.model_copy(update={"reward_terms": cfg.reward_terms}))
    env = _env(setup, cfg, clock=True, record_substeps=True)
    gc = setup.legs.env.gait_clock
    dt, tick_dt = env.dt, env.plant.dt_s
    ground = setup.legs.model.foot_radius_m
    env.reset(seed=3)
    rng = np.random.default_rng(8)
    costs = []
    for k in range(30):
        _, reward, terminated, _, info = env.step(rng.uniform(-0.6, 0.6, 4))
        phase = gc.frequency_hz * (k * dt + tick_dt * np.arange(env.frame_skip))
        z = info["substeps"]["foot_pos_m"][:, :, 2] - ground
        short = []
        for f in range(2):
            p = (phase - 0.5 * f) % 1.0
            swing = p >= gc.duty
            want = height * np.sin(np.pi * (p - gc.duty) / (1 - gc.duty))
            short += list(np.maximum(want - z[:, f], 0.0)[swing])
        moving = info["v_setpoint_mps"] >= setup.legs.env.reward.epsilon
        expected = float(np.mean(short)) / height if moving and short else 0.0
        assert info["swing_height_cost"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        assert info["swing_height"] == -info["swing_height_cost"]
        costs.append(info["swing_height_cost"])
        if terminated:
            break
    # thrashing legs barely lift the feet: most of the swing's height is missing
    assert 0.5 < max(costs) <= 1.0


def test_turns_walk_the_setpoint_round_at_the_commanded_yaw_rate(setup, coupled) -> None:
    from twin.envs.config import TurnsConfig

    turns = TurnsConfig(prob=1.0, max_yaw_rate_dps=20.0, max_speed_mps=1.0, yaw_accel_dps2=40.0)
    env = _env(
        setup, coupled.model_copy(update={"env": coupled.env.model_copy(update={"turns": turns})})
    )
    env.reset(seed=4)
    dt = env.plant.dt_s
    r_max, dr_max = np.radians(20.0), np.radians(40.0) * dt
    rng = np.random.default_rng(2)
    yaws, rates, speeds = [], [], []
    for _ in range(60):
        psi, r_before = env._heading, env._r_ref
        action = rng.uniform(-0.3, 0.3, 4)
        begin = env._step_begin(action)
        setpoints = begin[1]
        # each tick's yaw: the heading turned by the ramped rate, NED (clockwise)
        yaw = np.array([sp[3] for sp in setpoints])
        obs = env.robot.policy_step(begin[0], setpoints, *env._step_buffers())
        _, _, terminated, _, _ = env._step_end(begin[0], obs, begin[2], begin[3])
        assert abs(env._r_cmd) <= r_max
        assert np.all(np.abs(np.diff(np.r_[-psi, yaw])) <= (r_max + 1e-12) * dt)
        assert abs(env._r_ref - r_before) <= dr_max * env.frame_skip + 1e-12
        # the velocity setpoint along the heading (north-east, NED)
        (n, e, _), (vn, ve, _), _, y = setpoints[-1]
        v = np.hypot(vn, ve)
        if v > 0:
            np.testing.assert_allclose([vn / v, ve / v], [np.cos(y), np.sin(y)], atol=1e-12)
        yaws.append(y)
        rates.append(env._r_cmd)
        speeds.append(env._v_cmd)
        if terminated:
            break
    rates, speeds = np.array(rates), np.array(speeds)
    assert np.any(rates != 0.0)  # it turned
    assert np.all(rates[speeds > 1.0] == 0.0)  # only up to the turns' speed
    assert np.ptp(yaws) > np.radians(5.0)
    # the robot's heading followed the setpoint's
    assert abs(((env._readings.yaw_rad - yaws[-1] + np.pi) % (2 * np.pi)) - np.pi) < np.radians(
        15.0
    )


def test_a_clock_term_needs_the_legs_gait_clock(setup, coupled) -> None:
    legs = setup.legs.model_copy(
        update={"env": setup.legs.env.model_copy(update={"gait_clock": None})}
    )
    bare = dataclasses.replace(setup, legs=legs)
    cfg = coupled.model_copy(
        update={"reward_terms": coupled.reward_terms.model_copy(update={"clock": 1.0})}
    )
    with pytest.raises(ValueError, match="reward_terms.clock needs the legs' env.gait_clock"):
        _env(bare, cfg)


def test_the_periodic_term_scores_a_swing_foots_force_and_a_stance_foots_speed() -> None:
    from twin.envs.coupled import periodic_cost

    # two rows; the clock at 0.1 (left down, right up) then 0.7 (left up, right down)
    touch = np.array([[3.0, 1.0], [0.0, 2.0]])
    speed = np.array([[0.2, 0.0], [0.9, 0.05]])
    cost = periodic_cost(touch, speed, np.array([0.1, 0.7]), 0.6, 4.0, 0.5, 0)
    # row 0: left stance 0.2 / 0.5, right swing 1 / 4; row 1: left swing 0, right stance 0.1
    assert cost == pytest.approx((0.4 + 0.25 + 0.0 + 0.1) / 4)
    assert periodic_cost(touch, speed, np.array([0.1, 0.7]), 0.6, 4.0, 0.5, 1) == pytest.approx(
        0.05
    )
    # each share at most 1: a swing foot pressing hard, a stance foot dragged fast
    assert periodic_cost(np.array([[9.0, 9.0]]), np.array([[5.0, 5.0]]), np.array([0.1]),
                         0.6, 4.0, 0.5, 0) == 1.0  # fmt: skip


def test_optional_terms_are_off_by_default(setup, coupled) -> None:
    env = _env(setup, coupled)
    obs, _ = env.reset(seed=1)
    held = obs[9:13]  # the extended observation's previous action: the reset's posture
    _, reward, _, _, info = env.step(np.full(4, 0.2))
    assert all(info[k] == 0.0 for k in EXTRA_TERMS)
    assert reward == pytest.approx(info["score"], abs=1e-12)
    # what each would cost is in info whatever its weight: the hips and the airframe move
    assert info["hip_torque_cost"] > 0 and info["pitch_rate_cost"] > 0 and info["pitch_cost"] > 0
    assert info["action_rate_cost"] == pytest.approx(np.sum(np.square(0.2 - held)), rel=1e-5)
    r = env._readings  # the heading off the setpoint's, squared
    off = (r.yaw_rad - env.sp.yaw_rad + np.pi) % (2 * np.pi) - np.pi
    assert info["heading_cost"] == pytest.approx(off**2) and info["heading_cost"] > 0
    weighted = coupled.model_copy(
        update={"reward_terms": coupled.reward_terms.model_copy(update={"heading": 10.0})}
    )
    env = _env(setup, weighted)
    env.reset(seed=1)
    _, reward, _, _, info = env.step(np.full(4, 0.2))
    assert info["heading"] == pytest.approx(-10.0 * info["heading_cost"])
    assert reward == pytest.approx(info["score"] + info["heading"], abs=1e-12)


def test_same_seed_same_episode(setup, coupled) -> None:
    runs = []
    for _ in range(2):
        env = _env(setup, coupled)
        obs, _ = env.reset(seed=7)
        rows = [obs]
        rng = np.random.default_rng(1)
        for _ in range(8):
            obs, r, *_ = env.step(rng.uniform(-0.5, 0.5, 4))
            rows.append(np.append(obs, r))
        runs.append(np.concatenate(rows))
    np.testing.assert_array_equal(runs[0], runs[1])
    # and another seed gives another episode (Algorithm 2, the mocap's noise)
    env = _env(setup, coupled)
    other, _ = env.reset(seed=8)
    assert not np.array_equal(other, runs[0][: len(other)])


def test_observation_layouts_and_the_velocity_it_sees(setup, coupled) -> None:
    env = _env(setup, coupled)
    assert env.observation_space.shape == (13 + len(BODY_STATE),)
    paper = _env(setup, coupled, observation="paper", body_state=False, velocity_source="truth")
    assert paper.observation_space.shape == (5,)
    obs, info = paper.reset(seed=0)
    assert obs[0] == pytest.approx(max(info["v_true_mps"], 0.0), abs=1e-6)
    # walking at the setpoint, the estimate follows the truth (mocap + Kalman in the loop)
    obs, info = env.reset(seed=2)
    errs = []
    for _ in range(60):
        obs, _, terminated, _, info = env.step(env.obs.targets_to_action(np.zeros(4)))
        errs.append(info["v_observed_mps"] - info["v_true_mps"])
        if terminated:
            break
    assert obs[0] == pytest.approx(np.clip(info["v_observed_mps"], 0, 1.8), abs=1e-6)
    assert 0 < np.sqrt(np.mean(np.square(errs))) < 0.05
    # the body state: hip height error, vertical speed, pitch, pitch rate, in bounds
    body = obs[-len(BODY_STATE) :]
    assert body[0] == pytest.approx(info["hip_height_error_m"], abs=1e-6)
    assert body[2] == pytest.approx(np.radians(info["pitch_deg"]), abs=1e-6)
    assert env.observation_space.contains(obs)


def test_randomisation_is_off_unless_asked_and_off_in_evaluation(setup, coupled) -> None:
    env = _env(setup, coupled)
    nominal = env.plant.model.actuator_gainprm[:4, 0].copy()
    env.reset(seed=0)
    assert all(v == 1.0 for k, v in env.randomiser.last.items() if k.endswith("_scale"))
    assert env.mocap.cfg == setup.estimation.mocap
    on = coupled.model_copy(
        update={"randomisation": coupled.randomisation.model_copy(update={"enabled": True})}
    )
    train = _env(setup, on)
    train.reset(seed=0)
    drawn = train.randomiser.last
    assert all(v != 1.0 for k, v in drawn.items() if k.endswith("_scale"))
    assert drawn["wind_speed_mps"] > 0
    kp = train.plant.model.actuator_gainprm[:4, 0]
    np.testing.assert_allclose(kp, nominal * drawn["servo_kp_scale"])
    assert train.mocap.cfg.latency_s == drawn["mocap_latency_s"]
    assert train.mocap.cfg.latency_s * 1000 == round(train.mocap.cfg.latency_s * 1000)
    # the wind and gusts reach JSBSim: the episode's vehicle flies in them
    wind = train.plant.quad.config.wind
    assert np.hypot(*wind.steady_ned_mps[:2]) == pytest.approx(drawn["wind_speed_mps"])
    assert wind.turbulence.kind == "milspec"
    assert wind.turbulence.wind_at_6m_mps == drawn["turbulence_wind_at_6m_mps"] > 0
    train.reset(seed=1)  # draws do not compound: each is a scale of the nominal model
    np.testing.assert_allclose(
        train.plant.model.actuator_gainprm[:4, 0], nominal * train.randomiser.last["servo_kp_scale"]
    )
    # evaluation asks for none, whatever the config says
    ev = _env(setup, on, randomise=False)
    ev.reset(seed=0)
    np.testing.assert_array_equal(ev.plant.model.actuator_gainprm[:4, 0], nominal)
    assert ev.mocap.cfg == setup.estimation.mocap
    assert ev.plant.quad.config.wind == ev.plant.aero_config.wind  # aero.yaml's still air


def test_evaluation_runs_without_randomisation_and_measures_the_window(setup, coupled) -> None:
    from dataclasses import replace

    from legs.export import NumpyPolicy
    from twin.envs.evaluate import run_constant_speed
    from twin.envs.training import load_training

    tr = load_training()
    on = coupled.model_copy(
        update={"randomisation": coupled.randomisation.model_copy(update={"enabled": True})}
    )
    tr = replace(tr, coupled=on)
    # a policy that holds the zero posture whatever it sees
    hold = float((0.0 - 0.25) / 1.25)
    pol = NumpyPolicy(
        [np.zeros((4, 19))], [np.full(4, hold)], "tanh", {"observation": "extended+body"}
    )
    row = run_constant_speed(pol, tr, 0.5, seed=0)
    assert row["fell_at_x_m"] is None
    # the paper's window, x 5 to 10 m, at 0.5 m/s: 10 s of physics steps
    assert row["duration_s"] == pytest.approx(10.0, abs=0.1)
    assert row["both_feet_off_frac"] == row["airborne_frac"]
    # feet held in the zero posture are dragged and bounce: the figures say so
    assert row["stance_foot_speed_median_mps"] > 0.02 and row["airborne_frac"] > 0.5
    assert row["velocity_rmse_mps"] < 0.03  # the estimator in the loop, issue 4's bar
    assert row["hip_height_error_m"]["p95"] < 0.02
    assert 0 < row["thrust_margin_min"] < 1
    # held in one posture the hips work only against the dragged feet, never at stall long
    assert 0 < row["hip_torque_nm"]["mean_abs"] < 0.5 * tr.legs.servo.stall_torque_nm
    assert row["hip_torque_nm"]["stall_frac"] < 0.05
    # and the same again (no randomisation drawn, the same seed)
    again = run_constant_speed(pol, tr, 0.5, seed=0)
    assert json.dumps(again) == json.dumps(row)  # NaN where undefined (no steps), as there


def test_a_body_state_policy_runs_in_the_paper_env_on_its_zero_body_state_only() -> None:
    from legs.env import Observation, PseudoLocomotionEnv

    env = PseudoLocomotionEnv(observation="extended+body")
    assert env.observation_space.shape == (13 + len(BODY_STATE),)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(np.zeros(4))
    np.testing.assert_array_equal(obs[-len(BODY_STATE) :], 0.0)  # level, at the ride height
    # a loop that does not measure the body state cannot feed such a policy made-up values
    obs_def = Observation(env.cfg, "extended+body", env.legs)
    with pytest.raises(ValueError, match="body state"):
        obs_def.build(0.5, np.zeros(4))


def test_a_heading_off_the_walking_direction_is_a_fall(setup, coupled) -> None:
    """The rotors cannot hold the heading against a careless gait's yaw moment: past
    ``fall_heading_deg`` (45 in configs/train_coupled.yaml) of heading error the episode ends,
    either way round and across +-180 deg; the body state carries the same heading error."""
    env = _env(setup, coupled)
    obs, _ = env.reset(seed=0)
    r = Readings(env.plant.readings().copy())
    assert obs[-2] == pytest.approx(r.yaw_rad, abs=1e-6)  # heading error, NED
    limit = np.radians(coupled.env.fall_heading_deg)
    assert coupled.env.fall_heading_deg == 45.0
    for yaw, fell in ((0.9 * limit, False), (1.1 * limit, True), (-1.1 * limit, True),
                      (2 * np.pi - 0.9 * limit, False)):  # fmt: skip
        r.array[YAW] = yaw
        assert env._fallen(r) is fell


def test_the_plant_mirrors_as_the_symmetric_policy_assumes(setup, coupled) -> None:
    """legs.symmetry's mirror on the coupled plant: the mirrored actions from the same start give
    the mirrored observations, to within what the airframe's own asymmetry (the rotors' spin,
    the settled start) leaves; a wrong sign or swap would be off by the whole excursion."""
    from legs.symmetry import mirror_for

    m = mirror_for("extended+body")
    acts = np.clip(np.random.default_rng(0).normal(0.0, 0.25, (40, 4)), -1.0, 1.0)
    runs = []
    for mirrored in (False, True):
        env = _env(setup, coupled, observation="extended", body_state=True)
        obs, _ = env.reset(seed=5)
        seen = [obs]
        for a in acts:
            obs, _, fell, _, _ = env.step(m.act(a) if mirrored else a)
            assert not fell
            seen.append(obs)
        runs.append(np.array(seen))
    excursion = np.abs(runs[0] - runs[0][0]).max(axis=0)
    off = np.abs(m.obs(runs[0]) - runs[1]).max(axis=0)
    assert excursion.min() > 0.05  # every joint and body value moved
    np.testing.assert_array_less(off, 0.15 * excursion)


def test_ramped_targets_slew_to_each_step_s_over_its_period(setup, coupled) -> None:
    """``policy.targets: ramp``: each physics step's servo targets lie on the line from the last
    policy step's to the new, reached at the step's end; ``hold`` holds the new from the first."""
    import dataclasses

    seen = {}
    for mode in ("hold", "ramp"):
        pol = setup.twin.policy.model_copy(update={"targets": mode})
        s = dataclasses.replace(setup, twin=setup.twin.model_copy(update={"policy": pol}))
        env = _env(s, coupled)
        env.reset(seed=0)
        got = []

        def recording(duties, targets, got=got, force_model=env.plant.force_model):
            got.append(np.array(targets))
            return force_model(duties, targets)

        env.plant.force_model = recording  # every tick's targets go in there
        a1, a2 = np.array([0.5, -0.5, 0.2, 0.1]), np.array([-0.5, 0.5, 0.0, -0.3])
        env.step(a1)
        env.step(a2)
        seen[mode] = (np.array(got), env.obs.action_to_targets(a1), env.obs.action_to_targets(a2))
    n = _env(setup, coupled).frame_skip
    got, t1, t2 = seen["hold"]
    np.testing.assert_allclose(got[:n], np.tile(t1, (n, 1)))
    np.testing.assert_allclose(got[n:], np.tile(t2, (n, 1)))
    got, t1, t2 = seen["ramp"]
    f = (np.arange(1, n + 1) / n)[:, None]
    np.testing.assert_allclose(got[n:], t1 + f * (t2 - t1))
    np.testing.assert_allclose(got[n - 1], t1)
    assert np.all(np.abs(np.diff(got[n:], axis=0)) <= np.abs(t2 - t1) / n + 1e-12)


def test_below_the_clock_s_stand_speed_its_terms_ask_for_both_feet_down(setup, coupled) -> None:
    """``gait_clock.stand_below_mps``: below it the clock term's pattern is a stand (each tick
    a foot off pays), and the swing term asks for no swing."""
    gc = setup.legs.env.gait_clock
    gc = type(gc).model_validate(gc.model_dump() | {"stand_below_mps": 10.0})
    legs = setup.legs.model_copy(
        update={"env": setup.legs.env.model_copy(update={"gait_clock": gc})}
    )
    w = coupled.reward_terms.model_copy(update={"clock": 1.0, "swing_height": 1.0})
    cfg = coupled.model_copy(
        update={
            "reward_terms": w,
            "env": coupled.env.model_copy(update={"swing_height_m": 0.03}),
        }
    )
    env = _env(dataclasses.replace(setup, legs=legs), cfg, clock=True, record_substeps=True)
    env.reset(seed=2)
    rng = np.random.default_rng(5)
    paid = []
    for _ in range(30):
        _, _, terminated, _, info = env.step(rng.uniform(-0.5, 0.5, 4))
        v = info["substeps"]["v_setpoint_mps"][-1]
        off = float(np.mean(~info["substeps"]["contact"]))
        moving = v >= setup.legs.env.reward.epsilon
        assert info["clock_cost"] == pytest.approx(off if moving else 0.0, abs=1e-12)
        assert info["swing_height_cost"] == 0.0
        paid.append(info["clock_cost"])
        if terminated:
            break
    assert max(paid) > 0.0  # the random actions lifted a foot, and it was paid for
