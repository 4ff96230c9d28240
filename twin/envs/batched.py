"""``PseudoLocomotionCoupled-v0`` as a batched vector env: many coupled envs whose robots step
together (:class:`twin.robot_batch.RobotBatch`: one ``mujoco.batch.Batch`` for their physics),
for PPO (Stable-Baselines3's ``VecEnv`` API).

:class:`CoupledBatchVecEnv` is SB3's ``DummyVecEnv`` over the same envs (``TimeLimit`` of
``PseudoLocomotionCoupledEnv``, as ``legs.train.make_vec_env`` builds them) with one change: the
coupled envs' policy steps run as one batched step.  Observations, rewards, ends and ``info``
are the ``DummyVecEnv``'s to the bit (``tests/twin/envs/test_batched.py``); an env that is not
a coupled one (the paper's env trained beside them, ``paper_envs``) steps alone, as there.

:class:`SubprocBatchVecEnv` splits the envs into ``workers`` processes, each a
:class:`CoupledBatchVecEnv`: the robots' Python (JSBSim, the autopilot, the estimator) runs on
every core, where one process's batch threads only its MuJoCo.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper

from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.envs.randomise import Randomiser
from twin.robot_batch import RobotBatch


def _coupled(env: gym.Env) -> tuple[PseudoLocomotionCoupledEnv, TimeLimit | None] | None:
    """The coupled env under ``env`` and its ``TimeLimit`` (None: none), or None when ``env``
    is another env; ValueError for a wrapper the batch cannot step around."""
    limit = None
    e = env
    while isinstance(e, gym.Wrapper):
        if not isinstance(e, TimeLimit) or limit is not None:
            if isinstance(env.unwrapped, PseudoLocomotionCoupledEnv):
                raise ValueError(
                    f"a batched coupled env steps under one TimeLimit only, not {type(e).__name__}"
                )
            return None
        limit, e = e, e.env
    return (e, limit) if isinstance(e, PseudoLocomotionCoupledEnv) else None


class CoupledBatchVecEnv(DummyVecEnv):
    """``DummyVecEnv(env_fns)`` with the coupled envs' robots in one :class:`RobotBatch` of
    ``threads`` threads."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]], *, threads: int = 1):
        super().__init__(env_fns)
        found = [_coupled(env) for env in self.envs]
        self._members = [j for j, f in enumerate(found) if f is not None]
        self._tasks = [found[j][0] for j in self._members]  # type: ignore[index]
        self._limits = [found[j][1] for j in self._members]  # type: ignore[index]
        self._alone = [j for j, f in enumerate(found) if f is None]
        # (a worker's share of the envs may hold none: the paper's envs come last)
        self.batch = (
            RobotBatch(
                [t.robot for t in self._tasks],
                nthread=threads,
                model_fields=Randomiser.MODEL_FIELDS,
            )
            if self._tasks
            else None
        )
        self.threads = threads

    def reset(self):
        obs = super().reset()
        for k in range(len(self._tasks)):
            self.batch.take(k)  # type: ignore[union-attr]
        return obs

    def step_wait(self):
        actions = self.actions
        tasks, members = self._tasks, self._members
        begins = [t._step_begin(actions[j]) for t, j in zip(tasks, members, strict=True)]
        observations = (
            self.batch.policy_step(
                [b[0] for b in begins], [b[1] for b in begins], [t._step_buffers() for t in tasks]
            )
            if self.batch is not None
            else []
        )
        for k, (task, limit, j) in enumerate(zip(tasks, self._limits, members, strict=True)):
            action, _, v_body, i_now = begins[k]
            obs, reward, terminated, truncated, info = task._step_end(
                action, observations[k], v_body, i_now
            )
            if limit is not None:  # TimeLimit.step's part
                limit._elapsed_steps += 1
                if limit._elapsed_steps >= limit._max_episode_steps:
                    truncated = True
            self._finish(j, obs, reward, terminated, truncated, info)
            if self.buf_dones[j]:
                self.batch.take(k)  # type: ignore[union-attr]
        for j in self._alone:
            self._finish(j, *self.envs[j].step(actions[j]))
        # each step's infos are new dicts of new arrays (the envs build them afresh): the
        # DummyVecEnv's deep copy of them would copy what nobody else holds
        return (
            self._obs_from_buf(),
            np.copy(self.buf_rews),
            np.copy(self.buf_dones),
            list(self.buf_infos),
        )

    def _finish(self, j: int, obs, reward, terminated, truncated, info) -> None:
        """Env ``j``'s step into the buffers, as ``DummyVecEnv.step_wait`` does, with its
        reset at an episode's end."""
        self.buf_rews[j] = reward
        self.buf_dones[j] = terminated or truncated
        info["TimeLimit.truncated"] = truncated and not terminated
        self.buf_infos[j] = info
        if self.buf_dones[j]:
            info["terminal_observation"] = obs
            obs, self.reset_infos[j] = self.envs[j].reset()
        self._save_obs(j, obs)


# --- the same over worker processes -------------------------------------------------------------
def _worker(remote, parent_remote, env_fns: CloudpickleWrapper, threads: int) -> None:
    parent_remote.close()
    venv = CoupledBatchVecEnv(env_fns.var, threads=threads)
    try:
        while True:
            cmd, data = remote.recv()
            if cmd == "step":
                venv.step_async(data)
                remote.send(venv.step_wait())
            elif cmd == "reset":
                seeds, options = data
                venv._seeds, venv._options = seeds, options
                obs = venv.reset()
                remote.send((obs, venv.reset_infos))
            elif cmd == "get_attr":
                remote.send(venv.get_attr(*data))
            elif cmd == "set_attr":
                remote.send(venv.set_attr(*data))
            elif cmd == "env_method":
                name, args, kwargs, indices = data
                remote.send(venv.env_method(name, *args, indices=indices, **kwargs))
            elif cmd == "env_is_wrapped":
                remote.send(venv.env_is_wrapped(*data))
            elif cmd == "spaces":
                remote.send((venv.observation_space, venv.action_space, venv.threads))
            elif cmd == "close":
                venv.close()
                remote.close()
                break
            else:
                raise ValueError(f"unknown command {cmd!r}")
    except KeyboardInterrupt:
        pass


class SubprocBatchVecEnv(VecEnv):
    """The envs of ``env_fns`` in ``workers`` processes, each a :class:`CoupledBatchVecEnv`
    of ``threads`` threads; worker ``w`` holds envs ``w``, ``w + workers``, ... (the paper's
    envs, the last ranks, spread among them as the coupled ones are: a step waits for the
    slowest worker).  ``start_method``: as SB3's ``SubprocVecEnv`` (default ``forkserver``
    where available)."""

    def __init__(
        self,
        env_fns: list[Callable[[], gym.Env]],
        *,
        workers: int = 2,
        threads: int = 1,
        start_method: str | None = None,
    ):
        n = len(env_fns)
        if not 1 <= workers <= n:
            raise ValueError(f"{workers} workers for {n} envs: between 1 and the envs' count")
        self._slices = [list(range(w, n, workers)) for w in range(workers)]
        # where each worker's envs go among all of them
        self._order = np.argsort(np.concatenate(self._slices), kind="stable")
        if start_method is None:
            methods = mp.get_all_start_methods()
            start_method = "forkserver" if "forkserver" in methods else "spawn"
        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        for sl in self._slices:
            remote, work_remote = ctx.Pipe()
            fns = CloudpickleWrapper([env_fns[j] for j in sl])
            p = ctx.Process(target=_worker, args=(work_remote, remote, fns, threads), daemon=True)
            p.start()
            work_remote.close()
            self.remotes.append(remote)
            self.processes.append(p)
        self.remotes[0].send(("spaces", None))
        observation_space, action_space, self.threads = self.remotes[0].recv()
        self.workers = workers
        self.closed = False
        super().__init__(n, observation_space, action_space)

    def step_async(self, actions: np.ndarray) -> None:
        for remote, sl in zip(self.remotes, self._slices, strict=True):
            remote.send(("step", actions[sl]))

    def _in_order(self, parts: list) -> np.ndarray:
        return np.concatenate(parts)[self._order]

    def step_wait(self):
        parts = [remote.recv() for remote in self.remotes]
        obs = self._in_order([p[0] for p in parts])
        rews = self._in_order([p[1] for p in parts])
        dones = self._in_order([p[2] for p in parts])
        infos = [info for p in parts for info in p[3]]
        return obs, rews, dones, [infos[k] for k in self._order]

    def reset(self):
        for remote, sl in zip(self.remotes, self._slices, strict=True):
            seeds = [self._seeds[j] for j in sl]
            options = [self._options[j] for j in sl]
            remote.send(("reset", (seeds, options)))
        parts = [remote.recv() for remote in self.remotes]
        infos = [info for p in parts for info in p[1]]
        self.reset_infos = [infos[k] for k in self._order]
        self._reset_seeds()
        self._reset_options()
        return self._in_order([p[0] for p in parts])

    def close(self) -> None:
        if self.closed:
            return
        for remote in self.remotes:
            remote.send(("close", None))
        for p in self.processes:
            p.join()
        self.closed = True

    def _by_worker(self, indices) -> list[tuple[Any, list[int], list[int]]]:
        """(remote, its local indices, theirs among all) for each worker holding some of
        ``indices``."""
        wanted = set(self._get_indices(indices))
        out = []
        for remote, sl in zip(self.remotes, self._slices, strict=True):
            pairs = [(k, j) for k, j in enumerate(sl) if j in wanted]
            if pairs:
                out.append((remote, [k for k, _ in pairs], [j for _, j in pairs]))
        return out

    def _gather(self, cmd: str, make_data, indices) -> list[Any]:
        """The workers' answers in the order of ``indices``."""
        targets = self._by_worker(indices)
        for remote, local, _ in targets:
            remote.send((cmd, make_data(local)))
        got = {j: x for remote, _, js in targets for j, x in zip(js, remote.recv(), strict=True)}
        return [got[j] for j in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return self._gather("get_attr", lambda local: (attr_name, local), indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for remote, local, _ in self._by_worker(indices):
            remote.send(("set_attr", (attr_name, value, local)))
            remote.recv()

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return self._gather(
            "env_method", lambda local: (method_name, method_args, method_kwargs, local), indices
        )

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return self._gather("env_is_wrapped", lambda local: (wrapper_class, local), indices)


def batched_vec_env(
    env_fns: Sequence[Callable[[], gym.Env]], *, workers: int, threads: int
) -> VecEnv:
    """The batched vector env of ``env_fns``: in this process (``workers`` 1) or in
    ``workers`` processes."""
    fns = list(env_fns)
    if workers == 1:
        return CoupledBatchVecEnv(fns, threads=threads)
    return SubprocBatchVecEnv(fns, workers=workers, threads=threads)
