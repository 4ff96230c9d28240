"""PPO training of the leg policy with Stable-Baselines3 (paper Sec. III.A, Table I)."""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from legs.config import LegsConfig
from legs.env import PseudoLocomotionEnv
from legs.export import from_sb3

# the folder of a run (twin legs train --out) its checkpoints are saved in
CHECKPOINTS_DIR = "checkpoints"


def theoretical_max_return(cfg: LegsConfig) -> float:
    """alpha per step over a whole episode: 500 for the paper's alpha = 1 and 500 steps."""
    return cfg.env.reward.alpha * cfg.env.episode_steps


def make_vec_env(
    cfg: LegsConfig,
    seed: int,
    make_env: Callable[[int], Any] | None = None,
    batched: Callable[[list], Any] | None = None,
):
    """``n_envs`` seeded envs in a Dummy- or SubprocVecEnv (``train.vec_env``), with episode
    monitoring.  ``make_env(rank)``: builds env ``rank`` of another task (default
    ``PseudoLocomotion-v0`` from ``cfg``); each is wrapped in ``TimeLimit`` of
    ``env.episode_steps``.  ``batched``: that task's batched vector env (``vec_env:
    batched``), given the envs' constructors."""
    from gymnasium.wrappers import TimeLimit
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    t = cfg.train

    def factory(rank: int) -> Callable[[], TimeLimit]:
        def make() -> TimeLimit:
            if make_env is not None:
                env = make_env(rank)
            else:
                env = PseudoLocomotionEnv(
                    config=cfg, observation=t.observation, reward_sampling=t.reward_sampling
                )
            env = TimeLimit(env, max_episode_steps=cfg.env.episode_steps)
            env.reset(seed=seed + rank)
            env.action_space.seed(seed + rank)
            return env

        return make

    fns = [factory(i) for i in range(t.n_envs)]
    if t.vec_env == "batched":
        if batched is None:
            raise ValueError("train.vec_env: 'batched' needs an env with a batched form (coupled)")
        venv = batched(fns)
    else:
        venv = (DummyVecEnv if t.vec_env == "dummy" else SubprocVecEnv)(fns)
    venv.seed(seed)
    return VecMonitor(venv)


def make_ppo(
    cfg: LegsConfig, venv, seed: int, log_dir: Path | None, observation: str | None = None
):
    """Table I PPO on ``venv``; ``observation``: the kind the env gives (``legs.env.OBSERVATIONS``,
    default ``train.observation``: the coupled env's may add ``+body``), whose mirror a
    ``train.symmetric`` policy needs."""
    import torch
    from stable_baselines3 import PPO

    t = cfg.train
    torch.set_num_threads(t.torch_threads)
    act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[t.activation]
    policy, extra = "MlpPolicy", {}
    if t.symmetric:
        policy, extra = _symmetric(observation or t.observation, venv.observation_space)
    model = PPO(
        policy,
        venv,
        learning_rate=t.learning_rate,
        n_steps=t.n_steps,
        batch_size=t.batch_size,
        n_epochs=t.n_epochs,
        gamma=t.gamma,
        gae_lambda=t.gae_lambda,
        clip_range=t.clip_range,
        ent_coef=t.ent_coef,
        policy_kwargs={
            "net_arch": {"pi": list(t.net_arch), "vf": list(t.net_arch)},
            "activation_fn": act,
            "log_std_init": t.log_std_init,
        }
        | extra,
        seed=seed,
        device="cpu",
        verbose=0,
    )
    if t.start_posture == "zero_pose":
        # the action net's output bias: the zero posture's normalised action (its weights stay
        # SB3's orthogonal init at gain 0.01, so the mean is that posture to within a few %)
        from legs.env import Observation
        from legs.model import JOINTS, LegModel

        obs = Observation(cfg, t.observation, LegModel(cfg))
        zero = obs.targets_to_action(np.zeros(len(JOINTS)))
        with torch.no_grad():
            model.policy.action_net.bias.copy_(torch.as_tensor(zero, dtype=torch.float32))
    if log_dir is not None:
        from stable_baselines3.common.logger import configure

        model.set_logger(configure(str(log_dir), ["csv", "tensorboard"]))
    return model


# the train section's PPO settings that a fine-tune takes from its config (the network and its
# noise come with the weights)
_PPO_SETTINGS = (
    "learning_rate",
    "n_steps",
    "batch_size",
    "n_epochs",
    "gamma",
    "gae_lambda",
    "clip_range",
    "ent_coef",
)


def _symmetric(kind: str, observation_space) -> tuple[type, dict]:
    """The symmetric policy's class and its ``mirror`` keyword for an env's observation."""
    from legs.symmetric_policy import SymmetricActorCriticPolicy
    from legs.symmetry import mirror_for

    mirror = mirror_for(kind)
    n = observation_space.shape[0]
    if len(mirror.obs_perm) != n:
        raise ValueError(
            f"train.symmetric: the mirror of a {kind!r} observation has "
            f"{len(mirror.obs_perm)} values, the env gives {n}"
        )
    return SymmetricActorCriticPolicy, {"mirror": mirror.to_meta()}


def _episode_callback(curve_path: Path, score_key: str | None = None):
    """SB3 callback that appends (samples, return, length) of every finished episode to a CSV.
    ``score_key``: the return is that key of the episode's last info (an env whose training
    reward has terms beyond the reported score), the monitor's return in ``train_return``; an
    episode whose info lacks it (the paper's env trained beside the coupled one) is not logged."""
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeLog(BaseCallback):
        def _on_training_start(self) -> None:
            new = not curve_path.exists()
            self._fh = open(curve_path, "a", newline="", buffering=1)  # noqa: SIM115
            self._w = csv.writer(self._fh)
            if new:
                head = ["samples", "return", "length", "wall_s"]
                self._w.writerow(head + (["train_return"] if score_key else []))
            self._t0 = time.perf_counter()

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                ep = info.get("episode")
                if ep is not None and (score_key is None or score_key in info):
                    wall = time.perf_counter() - self._t0
                    ret = ep["r"] if score_key is None else info[score_key]
                    row = [self.num_timesteps, f"{ret:.3f}", ep["l"], f"{wall:.1f}"]
                    self._w.writerow(row + ([f"{ep['r']:.3f}"] if score_key else []))
            return True

        def _on_training_end(self) -> None:
            self._fh.close()

    return EpisodeLog()


def load_for_resume(
    path: Path, cfg: LegsConfig, observation_space=None, what: str = "", widen: bool = False
):
    """An SB3 PPO model to continue training; ``ValueError`` (one line) if it cannot be.
    ``observation_space``: the env's it will train on (default the paper env's from ``cfg``),
    ``what`` names that observation in the message; ``widen``: a model whose observation is
    the first values of the env's will do (a fine-tune, :func:`widen_into`)."""
    from stable_baselines3 import PPO

    try:
        model = PPO.load(path, device="cpu")
    except Exception as exc:
        raise ValueError(f"not an SB3 PPO model ({type(exc).__name__})") from None
    if observation_space is None:
        env = PseudoLocomotionEnv(config=cfg, observation=cfg.train.observation)
        observation_space = env.observation_space
        what = f"train.observation {cfg.train.observation!r}"
    got, want = model.observation_space.shape, observation_space.shape
    if widen and _is_prefix(model.observation_space, observation_space):
        return model
    if got != want:
        raise ValueError(f"takes observations of shape {got}, {what} gives {want}")
    return model


def _is_prefix(saved, space) -> bool:
    """Whether the observation ``saved`` is the first values of ``space`` (same bounds)."""
    (n,), (m,) = saved.shape, space.shape
    return n < m and bool(
        np.array_equal(saved.low, space.low[:n]) and np.array_equal(saved.high, space.high[:n])
    )


def widen_into(saved, model) -> None:
    """Copy the PPO model ``saved`` into ``model``, whose observation appends values to the
    saved one's (``extended`` to ``extended+body``): each first layer's new input columns
    start at zero, so ``model`` acts and values exactly as ``saved`` until training teaches it
    to use them (function-preserving widening, Chen et al., Net2Net, ICLR 2016)."""
    import torch

    new = model.policy.state_dict()
    old = saved.policy.state_dict()
    if set(new) != set(old):
        raise ValueError("the saved policy's network is not this config's (train.net_arch)")
    for k, w in new.items():
        o = old[k]
        if o.shape == w.shape:
            new[k] = o.clone()
        elif o.dim() == 2 and o.shape[0] == w.shape[0] and o.shape[1] < w.shape[1]:
            wide = torch.zeros_like(w)
            wide[:, : o.shape[1]] = o
            new[k] = wide
        else:
            raise ValueError(
                f"the saved policy's {k} is {tuple(o.shape)}, this config's {tuple(w.shape)}"
            )
    model.policy.load_state_dict(new)


def _progress_callback(total: int):
    """A tqdm bar on stderr (SB3's own bar writes to stdout, which ``--json`` keeps clean)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self._start = self.num_timesteps
            self._bar = tqdm(
                total=total, desc="train", unit="sample", unit_scale=True, mininterval=1.0
            )

        def _on_step(self) -> bool:
            self._bar.update(self.num_timesteps - self._start - self._bar.n)  # tqdm paces redraws
            return True

        def _on_training_end(self) -> None:
            self._bar.n = self.num_timesteps - self._start
            self._bar.close()

    return Progress()


def train(
    cfg: LegsConfig,
    run_dir: Path,
    *,
    seed: int,
    total_timesteps: int | None = None,
    resume: Path | None = None,
    fine_tune: Path | None = None,
    progress: bool = True,
    make_env: Callable[[int], Any] | None = None,
    score_key: str | None = None,
    extra_meta: dict | None = None,
    observation: str | None = None,
    batched: Callable[[list], Any] | None = None,
) -> dict:
    """Train (or resume) PPO; writes checkpoints, logs, the final model and its NumPy export.

    ``resume`` continues a run (its sample count goes on, its policy as saved); ``fine_tune``
    starts a new run from a trained model's weights (the count starts at 0, the PPO settings
    are the config's; with ``train.symmetric``, under the symmetric policy; with
    ``train.fine_tune_log_std``, that action noise).  ``make_env``,
    ``score_key``: another task (:func:`make_vec_env`, :func:`_episode_callback`);
    ``extra_meta``: more provenance for the export (its observation name, for one);
    ``observation``: the kind that task's env gives (:func:`make_ppo`); ``batched``: its
    batched vector env (:func:`make_vec_env`)."""
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    if resume is not None and fine_tune is not None:
        raise ValueError("resume or fine-tune, not both")
    t = cfg.train
    total = total_timesteps if total_timesteps is not None else t.total_timesteps
    venv = make_vec_env(cfg, seed, make_env, batched)
    start_from = resume if resume is not None else fine_tune
    if start_from is not None:
        import torch

        torch.set_num_threads(t.torch_threads)
        saved = load_for_resume(
            start_from, cfg, venv.observation_space, "the env", widen=fine_tune is not None
        )
        from stable_baselines3 import PPO

        custom = None
        if fine_tune is not None:
            # a new run: this config's PPO settings, not the ones saved with the model
            custom = {k: getattr(t, k) for k in _PPO_SETTINGS}
            if t.symmetric:
                # the same weights under the symmetric policy (a plain model, the shipped one
                # for one, becomes the mean of itself and its mirror image)
                cls, extra = _symmetric(observation or t.observation, venv.observation_space)
                custom |= {"policy_class": cls, "policy_kwargs": saved.policy_kwargs | extra}
        if saved.observation_space.shape != venv.observation_space.shape:
            # a fine-tune onto a wider observation (the shipped policy onto +body): a new model
            # of this config that starts as the saved one
            model = make_ppo(cfg, venv, seed, run_dir / "logs", observation)
            widen_into(saved, model)
        else:
            # loaded with the env: the run may use another number of envs than the model's (a
            # model saved from one env, fine-tuned on four); PPO.load rebuilds the rollout buffer
            model = PPO.load(start_from, env=venv, device="cpu", custom_objects=custom)
            from stable_baselines3.common.logger import configure

            model.set_logger(configure(str(run_dir / "logs"), ["csv", "tensorboard"]))
        if fine_tune is not None and t.fine_tune_log_std is not None:
            # the run explores again around the saved policy (its mean action unchanged)
            with torch.no_grad():
                model.policy.log_std.fill_(t.fine_tune_log_std)
    else:
        model = make_ppo(cfg, venv, seed, run_dir / "logs", observation)
    ckpt = CheckpointCallback(
        save_freq=max(1, t.checkpoint_every // t.n_envs),
        save_path=str(run_dir / CHECKPOINTS_DIR),
        name_prefix="ppo",
    )
    curve = run_dir / "learning_curve.csv"
    t0 = time.perf_counter()
    # a new run (scratch or a fine-tune) counts from 0, whatever count a loaded model carries
    start = model.num_timesteps if resume is not None else 0
    model.learn(
        total_timesteps=total,
        callback=CallbackList(
            [ckpt, _episode_callback(curve, score_key)]
            + ([_progress_callback(total)] if progress else [])
        ),
        reset_num_timesteps=resume is None,
    )
    wall = time.perf_counter() - t0
    model.save(run_dir / "model.zip")
    meta = {
        "observation": t.observation,
        "reward_sampling": t.reward_sampling,
        "samples": int(model.num_timesteps),
        "train_wall_s": round(wall, 1),
        "seed": seed,
    } | (extra_meta or {})
    if fine_tune is not None:
        meta["fine_tuned_from"] = str(fine_tune)
    policy = from_sb3(model, meta)
    policy.save(run_dir / "policy.npz")
    venv.close()
    returns = _read_curve(curve)
    tail = returns[-max(1, len(returns) // 10) :, 1] if len(returns) else np.array([np.nan])
    return {
        "samples": int(model.num_timesteps),
        "samples_this_run": int(model.num_timesteps - start),
        "train_wall_s": round(wall, 1),
        "samples_per_s": round((model.num_timesteps - start) / wall, 1),
        "final_return_mean": round(float(np.mean(tail)), 2),
        "final_return_pct": round(100 * float(np.mean(tail)) / theoretical_max_return(cfg), 1),
        "model": str(run_dir / "model.zip"),
        "policy": str(run_dir / "policy.npz"),
    }


def _read_curve(path: Path) -> np.ndarray:
    if not path.exists():
        return np.zeros((0, 2))
    rows = list(csv.reader(path.open()))[1:]
    return np.array([[float(r[0]), float(r[1])] for r in rows]).reshape(-1, 2)


def plot_learning_curve(
    curve_csv: Path, out_png: Path, max_return: float, reward_sampling: str = "instant"
) -> Path:
    """Episode return against samples, with the theoretical maximum (the paper's Fig. 4)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = _read_curve(curve_csv)
    fig, ax = plt.subplots(figsize=(7, 4))
    if len(data):
        ax.plot(data[:, 0], data[:, 1], ".", ms=2, alpha=0.3, label="episode return")
        w = max(1, len(data) // 50)
        smooth = np.convolve(data[:, 1], np.ones(w) / w, mode="valid")
        ax.plot(data[w - 1 :, 0], smooth, lw=2, label=f"mean of {w} episodes")
    ax.axhline(max_return, color="k", ls="--", label=f"theoretical maximum ({max_return:g})")
    ax.set_xlabel("samples")
    ax.set_ylabel("return per episode")
    ax.set_title(f"PPO learning curve (paper Fig. 4); training reward: {reward_sampling}")
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png
