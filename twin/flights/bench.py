"""``twin bench``: the full twin's speed against the raw engines, measured in one run (the machine
is shared and noisy, so only the ratios between figures of the same run mean much).

- raw JSBSim: the twin's quadrotor model, ``FGFDMExec.run`` in a Python loop at hover, with
  JSBSim propagating the vehicle itself (all its models on);
- raw MuJoCo: the plant's MuJoCo model (the whole robot, its sensors and wrench motors, the
  floor), ``mj_step`` with ``nstep`` (MuJoCo's own C loop), feet on the ground;
- the twin: `twin.robot.Robot.step` on the default walk: both engines,
  coupling, mocap, estimator, policy (and, in the shadow loop, the policy's own model).
"""

from __future__ import annotations

import copy
import time
from dataclasses import replace

import mujoco
import numpy as np

from aero.quadrotor import N_ROTORS, Quadrotor
from twin.robot import Robot


def _rate(fn, seconds: float, chunk: int) -> float:
    """Calls of ``fn`` (each ``chunk`` steps) per second over about ``seconds`` of wall time."""
    fn()  # warm up
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += chunk
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return n / dt


def bench_twin(twin: Robot, *, seconds: float) -> dict[str, float]:
    """The figures of ``twin bench`` for a twin as built (it is reset and flown)."""
    setup = twin.setup
    dt_s = twin.dt_s

    # raw JSBSim: the vehicle as the twin configures it, but JSBSim propagating it itself
    quad = Quadrotor(twin.plant.aero_config, single_step_integrators=True)
    quad.set_esc((quad.hover_duty(),) * N_ROTORS)
    run = quad.fdm.run
    chunk = 1000

    def jsbsim_chunk() -> None:
        for _ in range(chunk):
            run()

    raw_jsbsim = _rate(jsbsim_chunk, seconds, chunk)

    # raw MuJoCo: the plant's own model (its sensors and motors too), standing, the airframe
    # held up by a constant wrench of its share of the weight
    plant = twin.plant
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, plant.data)
    d.ctrl[plant.idx.wrench] = (0.0, 0.0, plant.airframe_mass_kg * -m.opt.gravity[2], 0, 0, 0)
    qpos0, qvel0, act0 = d.qpos.copy(), d.qvel.copy(), d.act.copy()

    def mujoco_chunk() -> None:
        d.qpos[:], d.qvel[:], d.act[:] = qpos0, qvel0, act0
        mujoco.mj_step(m, d, nstep=chunk)

    raw_mujoco = _rate(mujoco_chunk, seconds, chunk)

    twin.reset()
    ref = setup.reference(dt_s)
    step = twin.follow(ref)
    start = int(np.flatnonzero(~ref.stand)[0])  # walking, not the take-off
    for k in range(start):
        step(k)
    k = start
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds and k < ref.n:
        for _ in range(100):  # the clock is read every 100 steps
            step(k)
            k += 1
        n += 100
    # the twin's physics steps per second: its ticks times their MuJoCo steps (the raw
    # engines run both at the physics rate, the figure the twin is held to)
    sub = twin.substeps
    twin_rate = n * sub / (time.perf_counter() - t0)
    both_raw = 1.0 / (1.0 / raw_jsbsim + 1.0 / raw_mujoco)
    budget = step_budget_us(twin, seconds=seconds)
    return {
        "raw_jsbsim_steps_per_s": raw_jsbsim,
        "raw_mujoco_steps_per_s": raw_mujoco,
        "raw_both_steps_per_s": both_raw,
        "twin_steps_per_s": twin_rate,
        "realtime_factor": twin_rate * twin.plant.physics_dt_s,
        "fraction_of_raw": twin_rate / both_raw,
        "physics_rate_hz": 1.0 / twin.plant.physics_dt_s,
        "autopilot_rate_hz": 1.0 / dt_s,
        "policy_loop": setup.twin.policy.joint_angles,
        # where a physics step goes: the engines as the twin calls them, each alone, per
        # physics step (us; JSBSim and the controller run once a tick); what is left of the
        # twin's step is the Python between them, the mocap, the estimator, the policy
        "step_us": {
            "twin": 1e6 / twin_rate,
            **budget,
            "rest": 1e6 / twin_rate - sum(budget.values()),
        },
        # 0.6 of the raw engines leaves this much per physics step
        "budget_at_0_6_us": 1e6 / (0.6 * both_raw),
    }


def _best_us(fn, seconds: float, chunk: int = 500) -> float:
    """The least time of one call of ``fn`` (us) over rounds of ``chunk`` calls in about
    ``seconds`` (the machine is shared: the least is the least disturbed)."""
    best, t_end = float("inf"), time.perf_counter() + seconds
    while True:
        t0 = time.perf_counter()
        for _ in range(chunk):
            fn()
        best = min(best, (time.perf_counter() - t0) / chunk)
        if time.perf_counter() >= t_end:
            return best * 1e6


def step_budget_us(twin: Robot, *, seconds: float) -> dict[str, float]:
    """The twin's physics step taken apart (us, each timed alone on copies, the twin
    untouched): MuJoCo's step of the plant, JSBSim's force model with its property writes
    (``Quadrotor.step_at``) and the controller's update over the physics steps of a tick, the
    shadow's MuJoCo step (the shadow loop only, once a tick)."""
    plant = twin.plant
    sub = twin.substeps
    m, d = plant.model, mujoco.MjData(plant.model)
    mujoco.mj_copyData(d, m, plant.data)
    out = {"plant_mujoco": _best_us(lambda: mujoco.mj_step(m, d), seconds)}
    quad = Quadrotor(plant.aero_config, host_propagation=True)
    quad.set_esc((quad.hover_duty(),) * N_ROTORS)
    out["jsbsim_force_model"] = (
        _best_us(lambda: quad.step_at((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 1.0), seconds) / sub
    )
    shadow = twin.onboard.shadow
    if shadow is not None:
        sm, sd = shadow.model, mujoco.MjData(shadow.model)
        mujoco.mj_copyData(sd, sm, shadow.data)
        out["shadow_mujoco"] = _best_us(lambda: mujoco.mj_step(sm, sd), seconds) / sub
    fc = copy.deepcopy(twin.fc)
    r, sp = plant.readings().copy(), copy.deepcopy(twin.sp)
    out["controller"] = _best_us(lambda: fc.update(r, sp), seconds) / sub
    return out


def _env_rate(env, seconds: float, seed: int) -> float:
    """Steps per second of a Gymnasium env under seeded random actions (resets included, as
    in training)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    env.step(env.action_space.sample())  # warm up
    n, t0 = 0, time.perf_counter()
    while (wall := time.perf_counter() - t0) < seconds or n == 0:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        n += 1
        if terminated or truncated:
            env.reset()
    return n / wall


def _vec_rate(venv, seconds: float, seed: int) -> float:
    """Env steps per second (all envs' together) of a vector env under seeded random actions
    (its episodes' ends and resets included); closes it."""
    rng = np.random.default_rng(seed)
    n = venv.num_envs
    shape = (n, *venv.action_space.shape)
    venv.reset()
    venv.step(rng.uniform(-1.0, 1.0, shape))  # warm up
    k, t0 = 0, time.perf_counter()
    while (wall := time.perf_counter() - t0) < seconds or k == 0:
        venv.step(rng.uniform(-1.0, 1.0, shape))
        k += n
    venv.close()
    return k / wall


def _ppo_rate(cfg, seed: int, make_env=None, observation: str | None = None, batched=None) -> float:
    """PPO's samples per second over one rollout and one update (legs.train's machinery;
    ``observation``: the kind ``make_env``'s envs give; ``batched``: their batched vector
    env, for ``vec_env: batched``)."""
    from legs.train import make_ppo, make_vec_env

    venv = make_vec_env(cfg, seed, make_env, batched)
    model = make_ppo(cfg, venv, seed, None, observation)
    n = cfg.train.n_steps * cfg.train.n_envs
    t0 = time.perf_counter()
    model.learn(total_timesteps=n)
    rate = n / (time.perf_counter() - t0)
    venv.close()
    return rate


# the batched env's sizes measured (the 1, 4, 16 and 64 robots)
BATCH_SIZES = (1, 4, 16, 64)


def _with_train(training, **train):
    """``training`` with its legs' train section updated."""
    legs = training.legs
    return replace(
        training, legs=legs.model_copy(update={"train": legs.train.model_copy(update=train)})
    )


def bench_train(training, *, seconds: float, seed: int, sizes=BATCH_SIZES) -> dict:
    """``twin bench train``: the coupled env's steps per second and PPO's samples per second on
    it, alone and batched (``twin.envs.batched``, ``sizes`` robots, the file's ``batch``
    workers and threads), with the paper env's as the baseline, all in one run
    (``training``: a :class:`twin.envs.training.CoupledTraining`; its legs config is PPO's for
    all, the paper env's with legs.yaml's own envs and vector env).  A training on the
    batched env (``vec_env: batched``) is measured as it trains; the env alone, as PPO
    trains on it without the batch: legs.yaml's envs in subprocesses, the same samples a
    rollout."""
    from gymnasium.wrappers import TimeLimit

    from legs.env import PseudoLocomotionEnv
    from legs.train import make_vec_env

    # the coupled env alone: paper_envs trained beside it would count the paper's samples
    training = replace(training, coupled=training.coupled.model_copy(update={"paper_envs": 0}))
    cfg = training.legs
    t = cfg.train
    own = training.setup.legs.train
    rollout = t.n_steps * t.n_envs
    if t.vec_env == "batched":
        batched_training = training
        alone = _with_train(
            training, vec_env="subproc", n_envs=own.n_envs, n_steps=rollout // own.n_envs
        )
    else:
        alone = training
        batched_training = _with_train(training, vec_env="batched")
    steps = cfg.env.episode_steps
    paper = TimeLimit(
        PseudoLocomotionEnv(
            config=cfg, observation=t.observation, reward_sampling=t.reward_sampling
        ),
        max_episode_steps=steps,
    )
    coupled = TimeLimit(training.make_env_factory(seed)(), max_episode_steps=steps)
    paper_env = _env_rate(paper, seconds, seed)
    coupled_env = _env_rate(coupled, seconds, seed)
    batch = training.coupled.batch
    by_n = {}
    for n in sizes:
        sized = _with_train(batched_training, n_envs=n)
        sized = replace(
            sized,
            coupled=sized.coupled.model_copy(
                update={"batch": batch.model_copy(update={"workers": min(batch.workers, n)})}
            ),
        )
        venv = make_vec_env(sized.legs, seed, sized.make_env_factory(seed), sized.batched_vec_env)
        by_n[n] = _vec_rate(venv, seconds, seed)
    # the paper env's PPO runs as legs.yaml trains it (its envs, vector env and policy: on 2
    # cores a DummyVecEnv beats subprocesses for an env that fast), the coupled ones as
    # configured
    paper_train = t.model_copy(
        update={"n_envs": own.n_envs, "vec_env": own.vec_env, "symmetric": own.symmetric}
    )
    paper_ppo = _ppo_rate(cfg.model_copy(update={"train": paper_train}), seed)
    kind = training.meta()["observation"]
    coupled_ppo = _ppo_rate(alone.legs, seed, alone.make_env_factory(seed), kind)
    bl = batched_training.legs
    batched_ppo = _ppo_rate(
        bl, seed, batched_training.make_env_factory(seed), kind, batched_training.batched_vec_env
    )
    n_train = bl.train.n_envs
    batched_env = (
        by_n[n_train]
        if n_train in by_n
        else _vec_rate(
            make_vec_env(
                bl, seed, batched_training.make_env_factory(seed), batched_training.batched_vec_env
            ),
            seconds,
            seed,
        )
    )
    a = alone.legs.train
    return {
        "paper_env_steps_per_s": paper_env,
        "coupled_env_steps_per_s": coupled_env,
        "coupled_env_vs_paper": coupled_env / paper_env,
        "batched_env_steps_per_s": batched_env,
        "batched_env_vs_paper": batched_env / paper_env,
        "batched_env_steps_per_s_by_n": {str(n): r for n, r in by_n.items()},
        "batched_env_vs_paper_by_n": {str(n): r / paper_env for n, r in by_n.items()},
        "paper_ppo_samples_per_s": paper_ppo,
        "coupled_ppo_samples_per_s": coupled_ppo,
        "coupled_ppo_vs_paper": coupled_ppo / paper_ppo,
        "batched_ppo_samples_per_s": batched_ppo,
        "batched_ppo_vs_paper": batched_ppo / paper_ppo,
        "coupled_minutes_per_1m_samples": 1e6 / coupled_ppo / 60.0,
        "batched_minutes_per_1m_samples": 1e6 / batched_ppo / 60.0,
        "ppo_samples_per_rollout": rollout,
        "ppo_n_envs": a.n_envs,
        "ppo_vec_env": a.vec_env,
        "batched_n_envs": n_train,
        "batched_workers": min(batch.workers, n_train),
        "batched_threads": batch.threads,
        "paper_ppo_n_envs": own.n_envs,
        "paper_ppo_vec_env": own.vec_env,
    }
