"""PseudoLocomotion-v0: the Gymnasium contract, seeding, bounds, reward sum, info."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import legs  # noqa: F401  (registers the env)
from legs.env import PseudoLocomotionEnv


def test_registered_with_500_step_time_limit():
    env = gym.make("PseudoLocomotion-v0")
    assert env.spec.max_episode_steps == 500
    env.reset(seed=0)
    steps, trunc = 0, False
    while not trunc:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        assert not term
        steps += 1
    assert steps == 500


@pytest.mark.parametrize("observation", ["paper", "extended", "extended+body+clock"])
def test_check_env(legs_cfg, observation):
    check_env(PseudoLocomotionEnv(config=legs_cfg, observation=observation), skip_render_check=True)


def test_paper_observation_and_action(legs_cfg):
    env = PseudoLocomotionEnv(config=legs_cfg)
    assert env.observation_space.shape == (5,)
    assert env.action_space.shape == (4,)
    np.testing.assert_allclose(env.action_to_targets(np.full(4, -1.0)), -1.0)
    np.testing.assert_allclose(env.action_to_targets(np.full(4, 1.0)), 1.5)
    np.testing.assert_allclose(env.action_to_targets(np.full(4, -0.2)), 0.0)
    assert env.frame_skip == 50  # 1 kHz physics, 20 Hz policy


def test_gait_clock_counts_policy_steps_from_reset(legs_cfg):
    # legs.yaml's clock at the 20 Hz policy: its phase turns by frequency * 50 ms a step
    gc = legs_cfg.env.gait_clock
    env = PseudoLocomotionEnv(config=legs_cfg, observation="extended+clock")
    assert env.observation_space.shape == (15,)
    step_turn = 2 * np.pi * gc.frequency_hz * legs_cfg.sim.policy_dt_s
    for episode in range(2):  # a reset starts the clock again
        obs, _ = env.reset(seed=episode)
        seen = [obs[-2:]]
        for _ in range(7):
            obs, *_ = env.step(env.action_space.sample())
            seen.append(obs[-2:])
        k = np.arange(len(seen))
        np.testing.assert_allclose(
            np.array(seen), np.c_[np.sin(k * step_turn), np.cos(k * step_turn)], atol=1e-6
        )
    steps_per_cycle = 1.0 / (gc.frequency_hz * legs_cfg.sim.policy_dt_s)
    assert env.obs.clock_phase(0) == 0.0
    assert env.obs.clock_phase(3) == pytest.approx(3.0 / steps_per_cycle % 1.0)
    assert env.obs.clock_phase(11) == pytest.approx(11.0 / steps_per_cycle % 1.0)


def _similarity_clock(legs_cfg, stride_share=1.0):
    gc = legs_cfg.env.gait_clock.model_copy(
        update={"cadence": "similarity", "frequency_hz": None, "stride_share": stride_share}
    )
    return legs_cfg.model_copy(update={"env": legs_cfg.env.model_copy(update={"gait_clock": gc})})


def test_a_similarity_clock_runs_at_the_cadence_of_dynamic_similarity(legs_cfg):
    from legs.metrics import similarity_stride_m

    env = PseudoLocomotionEnv(config=_similarity_clock(legs_cfg), observation="extended+clock")
    obs = env.obs
    h = legs_cfg.model.hip_height_m
    # a stride of dynamic similarity a cycle: for the 0.47 m hip, 1.11 Hz at 0.5 m/s, 1.46 at 1.0
    for v in (0.25, 0.5, 1.0, 1.5):
        assert obs.similarity_cadence_hz(v) == pytest.approx(v / similarity_stride_m(v, h))
    assert obs.similarity_cadence_hz(0.5) == pytest.approx(1.11, abs=0.01)
    assert obs.similarity_cadence_hz(1.5) / obs.similarity_cadence_hz(0.5) > 1.5
    assert obs.similarity_cadence_hz(0.0) == 0.0  # standing, the clock stands still
    # a clock of a share of the stride runs the inverse share quicker
    half = _similarity_clock(legs_cfg, stride_share=0.5)
    half_obs = PseudoLocomotionEnv(config=half, observation="extended+clock").obs
    assert half_obs.similarity_cadence_hz(1.0) == pytest.approx(2 * obs.similarity_cadence_hz(1.0))
    # each step's phase runs on at the frequency of the speed the step before observed
    dt = legs_cfg.sim.policy_dt_s
    q = np.zeros(4)
    speeds = [0.0, 0.5, 0.5, 1.0, 0.0, 0.0, 1.5]
    phase = prev = 0.0
    for k, v in enumerate(speeds):
        out = obs.build(v, q, step=k)
        np.testing.assert_allclose(
            out[-2:], [np.sin(2 * np.pi * phase), np.cos(2 * np.pi * phase)], atol=1e-6
        )
        assert obs.clock_at(k) == pytest.approx((phase, obs.similarity_cadence_hz(v)))
        if k > 0:  # the step before is still known (the coupled env scores it after the next)
            assert obs.clock_at(k - 1)[0] == pytest.approx(prev)
        prev = phase
        phase = (phase + dt * obs.similarity_cadence_hz(v)) % 1.0
    assert obs.clock_at(len(speeds))[0] == pytest.approx(phase)  # the next, from the last
    # steps the policy did not run (a flight's stand segments): the clock stood still with them
    later = len(speeds) + 40
    assert obs.clock_at(later) == pytest.approx((phase, 0.0))
    out = obs.build(0.5, q, step=later)
    np.testing.assert_allclose(
        out[-2:], [np.sin(2 * np.pi * phase), np.cos(2 * np.pi * phase)], atol=1e-6
    )
    with pytest.raises(ValueError, match="gait clock at step"):
        obs.clock_at(2)
    obs.build(0.5, q, step=0)  # a new episode starts it again
    assert obs.clock_at(0) == (0.0, obs.similarity_cadence_hz(0.5))


def test_a_similarity_clock_s_stride_share_may_follow_the_speed(legs_cfg):
    from pydantic import ValidationError

    from legs.config import GaitClockConfig
    from legs.env import check_policy_clock

    plain = _similarity_clock(legs_cfg, stride_share=0.6)
    gc = plain.env.gait_clock
    sched = GaitClockConfig.model_validate(
        gc.model_dump()
        | {"stride_share_by_speed": {"speeds_mps": [0.5, 1.5], "shares": [0.6, 0.7]}}
    )
    assert sched.stride_share_at(0.25) == sched.stride_share_at(0.5) == 0.6
    assert sched.stride_share_at(1.0) == pytest.approx(0.65)  # linear between the knots
    assert sched.stride_share_at(2.0) == 0.7  # held beyond the last
    cfg = plain.model_copy(update={"env": plain.env.model_copy(update={"gait_clock": sched})})
    a = PseudoLocomotionEnv(config=plain, observation="extended+clock").obs
    b = PseudoLocomotionEnv(config=cfg, observation="extended+clock").obs
    # the same cadence to the first knot; beyond it the longer stride is the slower cadence
    assert b.similarity_cadence_hz(0.5) == pytest.approx(a.similarity_cadence_hz(0.5))
    assert b.similarity_cadence_hz(1.5) == pytest.approx(a.similarity_cadence_hz(1.5) * 0.6 / 0.7)
    assert b.similarity_cadence_hz(1.5) / b.similarity_cadence_hz(0.5) > 1.2  # still rising
    assert "stride_share_by_speed" not in gc.meta()
    assert sched.meta()["stride_share_by_speed"]["shares"] == [0.6, 0.7]
    # the schedule runs the phase the policy observes: a policy flies only on its own
    meta = {"observation": "extended+body+clock", "gait_clock": sched.meta()}
    check_policy_clock(meta, cfg)
    with pytest.raises(ValueError, match="trained on the gait clock"):
        check_policy_clock(meta, plain)
    with pytest.raises(ValidationError, match="shares: 2 for 3 speeds_mps"):
        GaitClockConfig.model_validate(
            gc.model_dump()
            | {"stride_share_by_speed": {"speeds_mps": [0.5, 1.0, 1.5], "shares": [0.6, 0.7]}}
        )
    with pytest.raises(ValidationError, match="only a similarity cadence takes it"):
        GaitClockConfig(
            frequency_hz=2.0,
            duty=0.6,
            stride_share_by_speed={"speeds_mps": [0.5, 1.5], "shares": [0.6, 0.7]},
        )


def test_at_rest_a_similarity_clock_may_move_on_to_its_next_double_support(legs_cfg):
    from pydantic import ValidationError

    from legs.config import GaitClockConfig

    plain = _similarity_clock(legs_cfg, stride_share=0.6)
    gc = plain.env.gait_clock.model_copy(update={"duty": 0.6})
    rest = GaitClockConfig.model_validate(gc.model_dump() | {"at_rest": "double_support"})
    # both feet down from 0 and from 0.5 for 0.1 of a cycle: the middles 0.05 and 0.55
    assert rest.rest_phase(0.0) == pytest.approx(0.05)
    assert rest.rest_phase(0.3) == pytest.approx(0.55)  # the right foot's swing: it lands
    assert rest.rest_phase(0.55) == pytest.approx(0.55)
    assert rest.rest_phase(0.8) == pytest.approx(0.05)  # the left's: on into the next cycle
    assert gc.rest_phase(0.3) == 0.3  # held, by default
    assert "at_rest" not in gc.meta() and rest.meta()["at_rest"] == "double_support"
    cfg = plain.model_copy(update={"env": plain.env.model_copy(update={"gait_clock": rest})})
    obs = PseudoLocomotionEnv(config=cfg, observation="extended+clock").obs
    q = np.zeros(4)
    dt = legs_cfg.sim.policy_dt_s
    phase = 0.0
    for k, v in enumerate([0.5, 0.5, 0.5]):
        obs.build(v, q, step=k)
        assert obs.clock_phase(k) == pytest.approx(phase)
        phase = (phase + dt * obs.similarity_cadence_hz(v)) % 1.0
    stop = rest.rest_phase(phase)
    assert stop != pytest.approx(phase)
    for k in (3, 4):  # stopped: on to the double support, and held there
        out = obs.build(0.0, q, step=k)
        assert obs.clock_at(k) == pytest.approx((stop, 0.0))
        np.testing.assert_allclose(
            out[-2:], [np.sin(2 * np.pi * stop), np.cos(2 * np.pi * stop)], atol=1e-6
        )
    obs.build(0.5, q, step=5)  # the walk resumes from it
    assert obs.clock_phase(5) == pytest.approx(stop)
    assert obs.clock_phase(6) == pytest.approx(stop + dt * obs.similarity_cadence_hz(0.5))
    obs.build(0.0, q, step=0)  # an episode that starts at rest starts at a double support
    assert obs.clock_at(0) == pytest.approx((0.05, 0.0))
    obs.build(0.5, q, step=0)  # and one that starts walking at 0, as before
    assert obs.clock_phase(0) == 0.0
    with pytest.raises(ValidationError, match="needs a duty above 0.5 at rest"):
        GaitClockConfig.model_validate(gc.model_dump() | {"at_rest": "double_support", "duty": 0.5})
    with pytest.raises(ValidationError, match="only a similarity cadence stands still"):
        GaitClockConfig(frequency_hz=2.0, duty=0.6, at_rest="double_support")


def test_a_clock_is_fixed_or_similar_and_a_policy_flies_only_its_own(legs_cfg):
    from pydantic import ValidationError

    from legs.config import GaitClockConfig
    from legs.env import check_policy_clock

    with pytest.raises(ValidationError, match="frequency_hz: a fixed cadence needs it"):
        GaitClockConfig(duty=0.6)
    with pytest.raises(ValidationError, match="frequency_hz: the similarity cadence takes none"):
        GaitClockConfig(cadence="similarity", frequency_hz=2.0, duty=0.6)
    with pytest.raises(ValidationError, match="stride_share: only a similarity cadence takes it"):
        GaitClockConfig(frequency_hz=2.0, duty=0.6, stride_share=0.5)
    gc = legs_cfg.env.gait_clock
    meta = {"observation": "extended+body+clock"}
    # an export from before the cadence was a setting names the frequency and duty only
    check_policy_clock(
        meta | {"gait_clock": {"frequency_hz": gc.frequency_hz, "duty": gc.duty}}, legs_cfg
    )
    check_policy_clock(meta | {"gait_clock": gc.model_dump()}, legs_cfg)
    similar = _similarity_clock(legs_cfg)
    for theirs, cfg in (
        (gc.model_dump(), similar),
        (similar.env.gait_clock.model_dump(), legs_cfg),
    ):
        with pytest.raises(ValueError, match="trained on the gait clock"):
            check_policy_clock(meta | {"gait_clock": theirs}, cfg)
    check_policy_clock(meta | {"gait_clock": similar.env.gait_clock.model_dump()}, similar)


def test_a_clock_observation_needs_the_legs_gait_clock(legs_cfg):
    cfg = legs_cfg.model_copy(update={"env": legs_cfg.env.model_copy(update={"gait_clock": None})})
    with pytest.raises(ValueError, match="needs the legs' env.gait_clock"):
        PseudoLocomotionEnv(config=cfg, observation="paper+clock")
    PseudoLocomotionEnv(config=cfg, observation="extended+body")  # without the clock it runs
    with pytest.raises(ValueError, match="observation must be one of"):
        PseudoLocomotionEnv(config=legs_cfg, observation="extended+clock+body")


def test_same_seed_same_episode(legs_cfg):
    def episode(seed):
        env = PseudoLocomotionEnv(config=legs_cfg)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(123)
        out = [obs]
        for _ in range(60):
            obs, r, *_ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
            out.append(np.append(obs, r))
        return np.concatenate(out)

    np.testing.assert_array_equal(episode(3), episode(3))
    assert not np.array_equal(episode(3), episode(4))


def test_observations_stay_in_bounds_under_extreme_actions(legs_cfg):
    # The env clips to its bounds; check the unclipped physics too, so that the bounds are
    # real and the clip only shaves MuJoCo's soft-limit overshoot.
    env = PseudoLocomotionEnv(config=legs_cfg, observation="extended")
    obs, _ = env.reset(seed=0)
    space = env.observation_space
    omega0 = legs_cfg.servo.no_load_speed_rad_s
    worst_overshoot = 0.0
    for i in range(300):
        a = np.where((i // 5) % 2, 1.0, -1.0) * np.ones(4, dtype=np.float32)
        obs, *_ = env.step(a * 10)  # out-of-range actions are clipped, not an error
        raw = np.concatenate(
            [
                [env.legs.body_velocity()],
                env.legs.joint_angles(),
                env.legs.joint_velocities() / omega0,
                a,
            ]
        )
        over = np.maximum(raw - space.high, space.low - raw).max()
        worst_overshoot = max(worst_overshoot, over)
        assert space.contains(obs)
        np.testing.assert_allclose(obs, np.clip(raw, space.low, space.high), atol=1e-6)
    assert worst_overshoot < 0.05  # rad past a joint limit, or no-load speeds past 2


def test_reward_is_the_sum_of_the_info_terms(legs_cfg):
    for sampling in ("instant", "interval"):
        env = PseudoLocomotionEnv(config=legs_cfg, reward_sampling=sampling)
        env.reset(seed=1)
        for _ in range(100):
            _, r, _, _, info = env.step(env.action_space.sample())
            assert r == pytest.approx(info["alive"] + info["foot_speed"] + info["no_support"])


def test_info_carries_contacts_and_foot_velocities(legs_cfg):
    env = PseudoLocomotionEnv(config=legs_cfg, record_substeps=True)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.full(4, -0.2, dtype=np.float32))  # hold the zero posture
    assert info["contact"].shape == (2,) and info["contact"].all()
    assert info["foot_vel_mps"].shape == (2, 3)
    np.testing.assert_allclose(info["foot_speed_mps"], np.linalg.norm(info["foot_vel_mps"], axis=1))
    sub = info["substeps"]
    assert sub["foot_pos_m"].shape == (50, 2, 3) and sub["contact"].shape == (50, 2)
    # The body moved at the velocity the source gave for this step; row i is the start of
    # physics step i, the info the end of the policy step.
    v = info["v_body_mps"]
    assert sub["body_x_m"][0] == 0.0
    assert sub["body_x_m"][-1] == pytest.approx(v * 0.049, rel=1e-3, abs=1e-9)
    assert info["body_x_m"] == pytest.approx(v * 0.05, rel=1e-3, abs=1e-9)


def test_body_velocity_follows_the_source_despite_leg_loads(legs_cfg):
    env = PseudoLocomotionEnv(config=legs_cfg, record_substeps=True)
    env.reset(seed=0)
    for _ in range(40):
        a = env.action_space.sample()
        _, _, _, _, info = env.step(a)
        v = np.diff(info["substeps"]["body_x_m"]) / legs_cfg.sim.physics_dt_s
        np.testing.assert_allclose(v, info["v_body_mps"], atol=1e-5)


def test_the_servos_readout_noise_is_seeded_and_the_models_own_angles_exact(legs_cfg):
    """``servo.position_noise_rad``: the policy reads the joint angles with that noise, drawn
    from the episode's seed (the same seed, the same readings; the body's draws unchanged);
    an observation without a stream (the shadow's) reads them exactly."""
    noisy = legs_cfg.model_copy(
        update={"servo": legs_cfg.servo.model_copy(update={"position_noise_rad": 0.01})}
    )

    def episode(cfg, seed):
        env = PseudoLocomotionEnv(config=cfg)
        obs = [env.reset(seed=seed)[0]]
        exact = [env.legs.joint_angles()]
        speeds = [env._v]
        for _ in range(20):
            obs.append(env.step(np.zeros(4))[0])
            exact.append(env.legs.joint_angles())
            speeds.append(env._v)
        return np.array(obs), np.array(exact), np.array(speeds), env

    obs, exact, speeds, env = episode(noisy, 3)
    read = obs[:, 1:5] - exact
    assert 0.006 < read.std() < 0.014 and abs(read.mean()) < 0.005
    np.testing.assert_array_equal(episode(noisy, 3)[0], obs)
    assert not np.array_equal(episode(noisy, 4)[0], obs)
    # the episode's other draws (reset posture, Algorithm 2's speeds) are the exact reading's
    clean_obs, clean_exact, clean_speeds, _ = episode(legs_cfg, 3)
    np.testing.assert_array_equal(clean_speeds, speeds)
    np.testing.assert_array_equal(clean_obs[0, 1:5], clean_exact[0].astype(np.float32))
    np.testing.assert_array_equal(clean_exact[0], exact[0])
    env.obs.rng = None
    np.testing.assert_array_equal(env.obs.joint_angles(), env.legs.joint_angles())


def test_a_clock_s_duty_may_follow_the_speed_and_a_policy_flies_on_another_duty(legs_cfg):
    from pydantic import ValidationError

    from legs.config import GaitClockConfig
    from legs.env import check_policy_clock

    gc = legs_cfg.env.gait_clock
    assert gc.duty_at(0.3) == gc.duty_at(1.7) == gc.duty  # no schedule: the one duty
    sched = gc.model_copy(
        update={"duty_by_speed": {"speeds_mps": [1.0, 1.5], "duties": [0.6, 0.55]}}
    )
    sched = GaitClockConfig.model_validate(sched.model_dump())
    assert sched.duty_at(0.5) == 0.6 and sched.duty_at(2.0) == 0.55  # held beyond the ends
    assert sched.duty_at(1.25) == pytest.approx(0.575)  # linear between
    assert "duty_by_speed" not in gc.meta() and sched.meta()["duty_by_speed"]["duties"] == [
        0.6,
        0.55,
    ]
    for bad, msg in (
        ({"speeds_mps": [0.5, 1.0, 1.5], "duties": [0.6, 0.55]}, "duties: 2 for 3 speeds_mps"),
        ({"speeds_mps": [1.5, 1.0], "duties": [0.6, 0.55]}, "must increase strictly"),
        ({"speeds_mps": [1.0, 1.5], "duties": [0.6, 1.0]}, "less than 1"),
    ):
        with pytest.raises(ValidationError, match=msg):
            GaitClockConfig.model_validate(gc.model_dump() | {"duty_by_speed": bad})
    # the duty is the reward's pattern, not what the policy sees: a policy trained on one flies
    # on a legs config of another; a clock of another cadence is refused as before
    meta = {"observation": "extended+body+clock", "gait_clock": sched.meta()}
    check_policy_clock(meta, legs_cfg)
    quicker = gc.model_copy(update={"frequency_hz": gc.frequency_hz * 2})
    with pytest.raises(ValueError, match="trained on the gait clock"):
        check_policy_clock(meta | {"gait_clock": quicker.model_dump()}, legs_cfg)


def test_below_its_stand_speed_a_clock_asks_for_a_stand(legs_cfg):
    from pydantic import ValidationError

    from legs.config import GaitClockConfig
    from legs.env import check_policy_clock

    gc = legs_cfg.env.gait_clock
    sched = {"speeds_mps": [1.0, 1.5], "duties": [0.6, 0.55]}
    stand = GaitClockConfig.model_validate(
        gc.model_dump() | {"duty_by_speed": sched, "stand_below_mps": 0.1}
    )
    # a duty of 1 (both feet down, no swing) below the stand speed, the schedule from it on
    assert stand.duty_at(0.0) == stand.duty_at(0.099) == 1.0
    assert stand.duty_at(0.1) == 0.6 and stand.duty_at(2.0) == 0.55
    assert gc.duty_at(0.0) == gc.duty  # off (0) by default
    assert "stand_below_mps" not in gc.meta() and stand.meta()["stand_below_mps"] == 0.1
    with pytest.raises(ValidationError, match="greater than or equal to 0"):
        GaitClockConfig.model_validate(gc.model_dump() | {"stand_below_mps": -0.1})
    # the policy sees it (its clock reads a stand): one trained on it is refused by a legs
    # config without it, and the other way round
    meta = {"observation": "extended+body+clock", "gait_clock": stand.meta()}
    with pytest.raises(ValueError, match="trained on the gait clock"):
        check_policy_clock(meta, legs_cfg)
    with pytest.raises(ValueError, match="trained on the gait clock"):
        check_policy_clock(meta | {"gait_clock": gc.meta()}, _with_clock(legs_cfg, stand))
    check_policy_clock(meta, _with_clock(legs_cfg, stand))


def _with_clock(cfg, gc):
    return cfg.model_copy(update={"env": cfg.env.model_copy(update={"gait_clock": gc})})


def test_below_its_stand_speed_the_policy_s_clock_reads_a_stand(legs_cfg):
    from legs.config import GaitClockConfig

    gc = legs_cfg.env.gait_clock
    stand = GaitClockConfig.model_validate(gc.model_dump() | {"stand_below_mps": 0.1})
    env = PseudoLocomotionEnv(config=_with_clock(legs_cfg, stand), observation="extended+clock")
    env.reset(seed=0)
    obs = env.obs
    # 3 policy steps in, the phase is off (0, 0) at a walking speed, (0, 0) below the stand
    walking = obs.build(0.5, np.zeros(4), step=3)[-2:]
    assert np.hypot(*walking) == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_array_equal(obs.build(0.05, np.zeros(4), step=3)[-2:], [0.0, 0.0])
    # the cadence speed decides where the caller gives one (the walking command)
    np.testing.assert_array_equal(
        obs.build(0.5, np.zeros(4), step=3, cadence_speed_mps=0.0)[-2:], [0.0, 0.0]
    )
