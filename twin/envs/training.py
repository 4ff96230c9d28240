"""Training on the coupled env with the legs' machinery (``legs.train``): the config it needs
and the factory of its envs, for ``twin legs train --env coupled`` and ``twin bench train``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from legs.config import GaitClockConfig, LegsConfig, TrainConfig
from legs.env import PseudoLocomotionEnv, observation_name
from twin.config import validate
from twin.envs.config import CoupledFile, load_coupled
from twin.envs.coupled import PseudoLocomotionCoupledEnv
from twin.errors import InputError
from twin.settings import Setup, load_setup


@dataclass(frozen=True)
class CoupledTraining:
    """What ``legs.train.train`` takes to train on the coupled env."""

    coupled: CoupledFile
    setup: Setup
    legs: LegsConfig  # the twin's legs config with train_coupled.yaml's train overrides
    source: Path

    def make_env_factory(
        self, seed: int, *, randomise: bool | None = None
    ) -> Callable[[int], PseudoLocomotionCoupledEnv]:
        """``make(rank)`` builds env ``rank``, with its own JSBSim turbulence seed (seed + rank:
        the rank, not a call count, so that envs built in subprocesses differ too);
        observation and reward sampling from the train section.  The last ``paper_envs`` ranks
        of ``train.n_envs`` are the paper's env (``PseudoLocomotion-v0`` on the legs file as
        written, with the same observation, its body state 0): the policy keeps the paper's
        task (issue 9: 90 % of its maximum there) while it learns the coupled body's.
        ``InputError`` if they would leave no coupled env."""
        t = self.legs.train
        if self.coupled.paper_envs >= t.n_envs:
            raise InputError(
                f"{self.source}: paper_envs: {self.coupled.paper_envs} leaves none of "
                f"train.n_envs ({t.n_envs}) on the coupled body"
            )
        paper_ranks = range(t.n_envs - self.coupled.paper_envs, t.n_envs)
        env = self.coupled.env
        kind = observation_name(t.observation, env.body_state, env.clock)

        def make(rank: int = 0) -> PseudoLocomotionCoupledEnv | PseudoLocomotionEnv:
            if rank in paper_ranks:
                return PseudoLocomotionEnv(
                    config=self.paper_legs,
                    observation=kind,
                    reward_sampling=t.reward_sampling,
                )
            return PseudoLocomotionCoupledEnv(
                config=self.coupled,
                setup=self.setup,
                observation=t.observation,
                reward_sampling=t.reward_sampling,
                randomise=randomise,
                plant_seed=seed + rank,
            )

        return make

    @property
    def paper_legs(self) -> LegsConfig:
        """The legs file the paper envs train on: as written, their episodes' start
        (``paper_start_max_mps``) where the file sets one."""
        legs = self.setup.paper_legs
        top = self.coupled.paper_start_max_mps
        if top is None:
            return legs
        motion = legs.env.body_motion.model_copy(update={"start_max_mps": top})
        return legs.model_copy(update={"env": legs.env.model_copy(update={"body_motion": motion})})

    def with_gait_clock(self, clock: GaitClockConfig | None) -> CoupledTraining:
        """This training with the legs' gait clock (``env.gait_clock``) replaced by ``clock``,
        in every legs config it holds: the coupled env's, the robot's and the paper env's
        (a clock is the policy's own, what it observes: an evaluation of a policy trained on
        another clock flies it on its own)."""

        def clocked(legs: LegsConfig) -> LegsConfig:
            env = legs.env.model_copy(update={"gait_clock": clock})
            return legs.model_copy(update={"env": env})

        s = self.setup
        setup = replace(s, legs=clocked(s.legs), paper_legs=clocked(s.paper_legs))
        return replace(self, setup=setup, legs=clocked(self.legs))

    def train_args(self, seed: int) -> dict:
        """The keywords ``legs.train.train`` takes to train on this env (its envs, the score
        the learning curve logs, the export's provenance and observation): the one place
        ``twin legs train --env coupled`` and the training pipeline (twin/envs/pipeline.py)
        build them, so that both train on the same envs."""
        meta = self.meta()
        return {
            "make_env": self.make_env_factory(seed),
            "score_key": "episode_score",
            "extra_meta": meta,
            "observation": meta["observation"],
            "batched": self.batched_vec_env,
        }

    def batched_vec_env(self, env_fns: list):
        """The batched vector env of ``env_fns`` (``train.vec_env: batched``) as the file's
        ``batch`` section sets it (``legs.train.make_vec_env``'s ``batched``)."""
        from twin.envs.batched import batched_vec_env

        b = self.coupled.batch
        if b.workers > len(env_fns):
            raise InputError(
                f"{self.source}: batch.workers: {b.workers} for train.n_envs {len(env_fns)}"
            )
        return batched_vec_env(env_fns, workers=b.workers, threads=b.threads)

    def meta(self) -> dict:
        """Provenance for the policy export."""
        env = self.coupled.env
        return (
            {
                "observation": observation_name(
                    self.legs.train.observation, env.body_state, env.clock
                ),
                "env": "PseudoLocomotionCoupled-v0",
                "velocity_source": env.velocity_source,
                "randomisation": self.coupled.randomisation.enabled,
                "reward_terms": self.coupled.reward_terms.model_dump(),
                "weight_support": self.setup.twin.autopilot.weight_support.model_dump(),
                "paper_envs": self.coupled.paper_envs,
            }
            | self._paper_start_meta()
            | self._clock_meta()
        )

    def _paper_start_meta(self) -> dict:
        """The paper envs' episodes' start, where the file sets its own (an export from
        before the setting reads the same)."""
        top = self.coupled.paper_start_max_mps
        return {} if top is None else {"paper_start_max_mps": top}

    def _clock_meta(self) -> dict:
        """A +clock policy's clock (the loops that run it check theirs against it)."""
        gc = self.legs.env.gait_clock
        return {"gait_clock": gc.meta()} if self.coupled.env.clock and gc else {}


def load_training(path: Path | None = None, train_overrides: dict | None = None) -> CoupledTraining:
    """``configs/train_coupled.yaml`` (or ``path``), the twin it names, its legs config with
    the file's ``train`` overrides and then ``train_overrides`` (the command line's)."""
    coupled, twin_path = load_coupled(path)
    setup = load_setup(twin_path)
    src = path or Path("configs/train_coupled.yaml")
    merged = setup.legs.train.model_dump() | coupled.train
    train = validate(merged, TrainConfig, f"{src}: train")
    if train_overrides:
        train = validate(train.model_dump() | train_overrides, TrainConfig, "command line")
    legs = setup.legs.model_copy(update={"train": train})
    top, v_max = coupled.paper_start_max_mps, setup.paper_legs.env.body_motion.v_max_mps
    if top is not None and top > v_max:
        raise InputError(
            f"{src}: paper_start_max_mps: {top} is beyond the paper motion's v_max_mps {v_max}"
        )
    return CoupledTraining(coupled, setup, legs, Path(src))
