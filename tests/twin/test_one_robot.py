"""One robot for every loop: the coupled training env and a flight drive the same
:class:`twin.robot.Robot`, so a policy trained in the env flies the robot it learnt on.  The
proof is bit for bit: the env's episode, flown again as a flight (the onboard loop's own
policy, ``step_setpoint`` per tick) with the env's setpoints and actions, gives the same
observations and the same plant states."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aero.controller import Setpoint
from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.robot import Robot


@dataclass
class _Tape:
    """What the env asked of its robot: each tick's setpoint, stand and ground flags (the
    autopilot's update) and each tick's plant state."""

    setpoints: list = field(default_factory=list)
    states: list = field(default_factory=list)


def _record(env: PseudoLocomotionCoupledEnv) -> _Tape:
    tape, robot = _Tape(), env.robot
    update, stepped = robot.autopilot.update, robot.plant.stepped

    def recording_update(readings, sp, *, stand, pinned):
        tape.setpoints.append((sp.position_ned_m, sp.velocity_ned_mps, sp.yaw_rad, stand, pinned))
        return update(readings, sp, stand=stand, pinned=pinned)

    def recording_stepped():
        state = stepped()
        tape.states.append((state.raw_sensors.copy(), state.raw_jsbsim.copy()))
        return state

    # every tick's plant step ends in stepped (Plant.step, or a policy step's parts)
    robot.autopilot.update, robot.plant.stepped = recording_update, recording_stepped
    return tape


class _Replay:
    """A policy that plays the env's actions back, as a NumPy policy is called onboard."""

    def __init__(self, observation: str, n_in: int, actions: list[np.ndarray]):
        self.observation = observation
        self.meta: dict = {}
        self.weights = [np.zeros((4, n_in))]
        self._actions = iter(actions)
        self.seen: list[np.ndarray] = []

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.seen.append(obs.copy())
        return next(self._actions)


def test_the_env_and_a_flight_fly_the_same_robot_bit_for_bit() -> None:
    env = PseudoLocomotionCoupledEnv(config="configs/train_walking.yaml")
    robot = env.robot
    starts: list = []
    reset, settle = robot.reset, robot.settle

    def recording_reset(seed=None, **kw):
        starts.append((seed, kw))
        reset(seed, **kw)

    def recording_settle(sp, ticks, servos):
        starts.append((sp.position_ned_m, sp.velocity_ned_mps, ticks, np.array(servos)))
        settle(sp, ticks, servos)

    robot.reset, robot.settle = recording_reset, recording_settle
    tape = _record(env)
    obs, _ = env.reset(seed=11)
    rng = np.random.default_rng(4)
    steps = 30  # 1.5 s, through Algorithm 2's first jump
    observations, actions = [obs], []
    for _ in range(steps):
        actions.append(rng.uniform(-0.6, 0.6, 4))
        obs, _, terminated, _, _ = env.step(actions[-1])
        observations.append(obs)
        assert not terminated
    (seed, kw), (pos, vel, settle_ticks, servos) = starts
    ticks = steps * env.frame_skip
    # the settle's ticks, the episode's, and the next step's first tick begun
    assert len(tape.setpoints) == settle_ticks + ticks + 1
    assert len(tape.states) == settle_ticks + ticks

    # the flight: a robot as `twin fly` builds it, on the env's set-up, the policy onboard
    policy = _Replay(env.obs.kind, len(env.obs.low), actions)
    flight = Robot(env.setup, seed=0, policy=policy)
    flight.reset(seed, **kw)
    settle_sp = Setpoint(position_ned_m=pos, velocity_ned_mps=vel, yaw_rad=0.0)
    flight.settle(settle_sp, settle_ticks, servos)
    sp = flight.sp
    states = []
    for pos, vel, yaw, stand, pinned in tape.setpoints[settle_ticks : settle_ticks + ticks]:
        sp.position_ned_m, sp.velocity_ned_mps, sp.yaw_rad = pos, vel, yaw
        s = flight.step_setpoint(sp, stand=stand, ground=pinned)
        states.append((s.raw_sensors.copy(), s.raw_jsbsim.copy()))
    # the onboard policy saw the env's observations, bit for bit
    assert len(policy.seen) == steps
    np.testing.assert_array_equal(np.array(policy.seen), np.array(observations[:steps]))
    # and the plant went through the same states, every tick
    for (s_got, j_got), (s_want, j_want) in zip(states, tape.states[settle_ticks:], strict=True):
        np.testing.assert_array_equal(s_got, s_want)
        np.testing.assert_array_equal(j_got, j_want)
    # (a test that could not fail would prove nothing: other actions give other states)
    assert not np.array_equal(tape.states[-1][0], _other_episode_last_state(env))


def _other_episode_last_state(env: PseudoLocomotionCoupledEnv) -> np.ndarray:
    env.reset(seed=11)
    for _ in range(30):
        env.step(np.zeros(4))
    return env.plant.data.sensordata.copy()
