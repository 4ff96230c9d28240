"""The training pipeline (``twin legs train --pipeline FILE``): a committed file of ordered
stages, each trained by ``legs.train`` on the coupled env (``twin.envs.training``) or the
paper's, into one run folder; resumable at the last checkpoint of the unfinished stage, each
stage evaluated on the coupled env and recorded in its manifest, the final policy exported with
its provenance (DESIGN.md, "Training is a pipeline, not a history").

A stage names the config it trains on (``configs/train_walking.yaml``, or ``legs.yaml`` for the
paper's env) and the overrides it makes, each a mapping merged key by key over one file of that
config: ``coupled`` (the coupled file: ``reward_terms``, ``env``, ``paper_envs``, ...), ``twin``
(the robot it names: ``servo``, ``autopilot.weight_support``, ...), ``legs`` (the legs file
the twin names: ``env.gait_clock``, ...) and ``train`` (PPO's section: ``learning_rate``,
``log_std_init``, ``fine_tune_log_std``, ...).  Its ``start`` is ``scratch`` or the previous
stage's ``final`` model or ``best`` checkpoint, taken by ``mode`` ``fine_tune`` (this stage's
PPO settings, the count from 0; an observation that appends values is widened) or ``resume``
(the saved model's settings, counting on).  A ``ramp`` steps one env setting linearly over the
stage's samples (Isaac Lab's ``modify_reward_weight`` at given step counts, legged_gym's
curriculum): the stage trains in ``segments`` equal parts, each on its value, each part
resuming the last; the schedule's state is the sample count, saved in every checkpoint.
"""

from __future__ import annotations

import copy
import csv
import json
import os
import platform
import re
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from legs.config import LegsConfig, TrainConfig
from legs.env import check_policy_clock
from legs.train import _PPO_SETTINGS
from twin.config import REPO_ROOT, _merged, read_yaml, validate
from twin.envs.config import CoupledFile
from twin.envs.training import CoupledTraining, load_training
from twin.errors import InputError
from twin.runs import RunDir, jsonable
from twin.settings import TwinConfig

RUN_JSON = "run.json"  # in the run folder: the pipeline, the seed, the stages
STATE_JSON = "state.json"  # in a stage's folder while it trains: where it stands
MANIFEST_JSON = "manifest.json"  # in a stage's folder once it is done
_CHECKPOINT = re.compile(r"^ppo_(\d+)_steps\.zip$")  # legs.train's CheckpointCallback names
# the train section's settings a resumed model keeps from its zip: PPO's (which a fine-tune takes
# from its config instead) and the network's
_KEPT_ON_RESUME = (*_PPO_SETTINGS, "net_arch", "activation", "symmetric")
_Pos = Annotated[float, Field(gt=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Ramp(_Strict):
    """One env setting stepped linearly from ``start`` to ``end`` over the stage's samples:
    ``segments`` equal parts, part k on ``start + (end - start) k / (segments - 1)``."""

    key: str  # coupled.<key>, twin.<key> or legs.<key>: e.g. coupled.reward_terms.feet_off
    start: float
    end: float
    segments: Annotated[int, Field(ge=2, le=100)]

    @field_validator("key")
    @classmethod
    def _an_env_setting(cls, v: str) -> str:
        head, _, rest = v.partition(".")
        if head not in ("coupled", "twin", "legs") or not rest:
            raise ValueError(
                "must be coupled.<key>, twin.<key> or legs.<key> (a setting of the env: a "
                "resumed part keeps PPO's)"
            )
        return v


class Stage(_Strict):
    """One stage of a pipeline (module docstring)."""

    name: Annotated[str, Field(pattern=r"^[a-z0-9][a-z0-9_-]*$")]
    env: Literal["coupled", "paper"] = "coupled"
    config: str  # the coupled training config, or the legs config (paper), relative to the file
    samples: Annotated[int, Field(ge=1)]
    start: Literal["scratch", "final", "best"] = "scratch"
    mode: Literal["fine_tune", "resume"] = "fine_tune"
    coupled: dict[str, Any] = {}
    twin: dict[str, Any] = {}
    legs: dict[str, Any] = {}
    train: dict[str, Any] = {}
    ramp: Ramp | None = None

    @model_validator(mode="after")
    def _paper_has_no_robot(self) -> Stage:
        if self.env == "paper":
            if self.coupled or self.twin:
                raise ValueError("env paper: the paper's env has no coupled or twin overrides")
            if self.ramp is not None and not self.ramp.key.startswith("legs."):
                raise ValueError("env paper: ramp.key must be legs.<key>")
        return self


class StageEval(_Strict):
    """The short evaluation that ends every stage (``twin legs eval --env coupled``)."""

    # the coupled config it evaluates on, relative to the file (the robot the policy ships
    # on, the same for every stage); none: each stage's own (a paper stage: train_coupled.yaml)
    config: str | None = None
    speeds_mps: Annotated[list[_Pos], Field(min_length=1)]
    episodes: Annotated[int, Field(ge=1)]  # seeded Algorithm-2 episodes
    seed: Annotated[int, Field(ge=0)] = 0


class FinalCheck(_Strict):
    """``twin legs check`` of the exported policy, once the last stage is done."""

    config: str  # the twin config it flies, relative to the file (twin.yaml: the default robot)
    seeds: Annotated[list[int], Field(min_length=1)]
    episodes: Annotated[int, Field(ge=1)] | None = None  # paper env (default: the legs' eval's)
    scenario: str | None = None  # relative to the file (default: the one the twin config names)
    range: bool = True  # fly the range scenario too (bars.range), as `twin legs check` does


class Param(_Strict):
    """One setting of a sweep's search space: a range (``low``, ``high``; ``log``; ``integer``)
    or ``choices``."""

    low: float | None = None
    high: float | None = None
    log: bool = False
    integer: bool = False
    choices: list[float | int | str | bool] | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> Param:
        if self.choices is not None:
            if self.low is not None or self.high is not None or not self.choices:
                raise ValueError("give choices (one or more) or low and high, not both")
        elif self.low is None or self.high is None or not self.low < self.high:
            raise ValueError("give low < high, or choices")
        return self

    def values(self) -> list[Any]:
        """The extremes of the range (or every choice), to validate the pipeline at each."""
        if self.choices is not None:
            return list(self.choices)
        cast = int if self.integer else float
        return [cast(self.low), cast(self.high)]


class SweepSpec(_Strict):
    """``twin legs sweep``'s search space and objective (twin/envs/sweep.py)."""

    # check: `twin legs check`'s bars held, then the last stage's coupled score (the file's
    # `check` section); eval: the last stage's evaluation (% of the maximum return)
    objective: Literal["check", "eval"]
    # dotted keys: seed, or stages.<stage name>.<field>.<key...> (e.g.
    # stages.scratch.coupled.reward_terms.pitch, stages.share.twin.autopilot.weight_support.
    # vehicle_share, stages.scratch.samples)
    params: Annotated[dict[str, Param], Field(min_length=1)]
    heartbeat_s: Annotated[int, Field(ge=1)] = 60  # a running trial's heartbeat (RDB storages)
    grace_s: Annotated[int, Field(ge=1)] | None = None  # silent this long: failed (2 heartbeats)
    max_retry: Annotated[int, Field(ge=0)] = 2  # a failed (crashed) trial's retries


class PipelineFile(_Strict):
    """The whole of a pipeline file (``configs/pipeline_*.yaml``)."""

    what: str  # one line: what it trains
    eval: StageEval
    check: FinalCheck | None = None
    stages: Annotated[list[Stage], Field(min_length=1)]
    sweep: SweepSpec | None = None

    @model_validator(mode="after")
    def _stages_chain(self) -> PipelineFile:
        names = [s.name for s in self.stages]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"stage names must differ ({dup[0]!r} twice)")
        if self.stages[0].start != "scratch":
            raise ValueError("the first stage starts from scratch (nothing before it)")
        if self.sweep is not None and self.sweep.objective == "check" and self.check is None:
            raise ValueError("sweep.objective check needs the check section")
        return self


@dataclass(frozen=True)
class Pipeline:
    """A validated pipeline file: its model, where it is and its text (a run is resumed only
    with the same text)."""

    file: PipelineFile
    path: Path
    text: str
    params: dict[str, Any]  # a sweep trial's settings, applied over the file

    @property
    def folder(self) -> Path:
        return self.path.parent


def load_pipeline(path: Path, params: dict[str, Any] | None = None) -> Pipeline:
    """Read and validate a pipeline file; ``params`` (a sweep trial's, dotted keys
    ``stages.<name>.<field>.<key>``) are set over it first.  ``InputError`` names the file and
    the key."""
    path = Path(path)
    raw = read_yaml(path)
    text = path.read_text()
    if "stages_from" in raw:
        # another pipeline's stages first (the one beside it: paths are this folder's), then
        # this file's; a run resumes only with both texts the same
        name = raw.pop("stages_from")
        first = path.parent / str(name)
        if Path(str(name)).name != str(name) or not first.is_file():
            raise InputError(f"{path}: stages_from: {name}: not a pipeline file beside this one")
        before = read_yaml(first)
        if "stages_from" in before:
            raise InputError(f"{path}: stages_from: {name} takes stages from another (one level)")
        if not isinstance(before.get("stages"), list) or not isinstance(raw.get("stages"), list):
            raise InputError(f"{path}: stages_from: both files need a list of stages")
        raw["stages"] = before["stages"] + raw["stages"]
        text = f"{first.read_text()}\n# --- {path.name}\n{text}"
    for key, value in (params or {}).items():
        _set_param(raw, key, value, path)
    return Pipeline(validate(raw, PipelineFile, str(path)), path, text, dict(params or {}))


def _set_param(raw: dict[str, Any], key: str, value: Any, path: Path) -> None:
    parts = key.split(".")
    if parts[0] != "stages" or len(parts) < 3:
        raise InputError(f"{path}: sweep.params.{key}: must be seed or stages.<stage>.<key>")
    stages = raw.get("stages") if isinstance(raw.get("stages"), list) else []
    stage = next((s for s in stages if isinstance(s, dict) and s.get("name") == parts[1]), None)
    if stage is None:
        raise InputError(f"{path}: sweep.params.{key}: no stage named {parts[1]!r}")
    _set_dotted(stage, parts[2:], value)


def _set_dotted(d: dict[str, Any], parts: list[str], value: Any) -> None:
    for p in parts[:-1]:
        if not isinstance(d.get(p), dict):
            d[p] = {}
        d = d[p]
    d[parts[-1]] = value


@dataclass(frozen=True)
class Part:
    """One part of a stage (the whole stage, or one segment of its ramp), resolved: its config
    files written, and what they load to."""

    stage: Stage
    index: int  # the stage's, from 0
    part: int  # the ramp's segment, from 0 (0 without one)
    value: float | None  # the ramp's value on this part
    config: Path  # the file it loads from: the coupled config, or the legs config (paper)
    legs: LegsConfig  # what legs.train.train trains with
    training: CoupledTraining | None  # the coupled env's (None: the paper env)
    observation: str  # the observation the env gives (legs.env.OBSERVATIONS)

    def train_args(self, seed: int) -> dict[str, Any]:
        """``legs.train.train``'s keywords for this env (none for the paper env's)."""
        return self.training.train_args(seed) if self.training is not None else {}


def stage_folder(index: int, stage: Stage) -> str:
    return f"{index + 1:02d}-{stage.name}"


def resolve(pipe: Pipeline, run_dir: Path, machine: dict[str, Any]) -> list[list[Part]]:
    """Every stage's parts, their configs written under ``run_dir/<nn-stage>/config/``, loaded
    and checked: each override against its file's model, the observation each stage starts
    from against its own, a resumed stage's PPO settings against the saved model's.
    ``machine``: train settings of this machine over every stage (``--n-envs``, ``--vec-env``).
    ``InputError`` names the pipeline file, the stage and the key."""
    out, run_dir = [], Path(run_dir).resolve()
    for i, st in enumerate(pipe.file.stages):
        where = f"{pipe.path}: stages.{i} ({st.name})"
        folder = run_dir / stage_folder(i, st) / "config"
        n = st.ramp.segments if st.ramp is not None else 1
        parts = []
        for k in range(n):
            over = {f: copy.deepcopy(getattr(st, f)) for f in ("coupled", "twin", "legs", "train")}
            value = None
            if st.ramp is not None:
                value = st.ramp.start + (st.ramp.end - st.ramp.start) * k / (n - 1)
                head, _, rest = st.ramp.key.partition(".")
                _set_dotted(over[head], rest.split("."), value)
            over["train"] |= machine
            cfg_dir = folder / f"part{k + 1}" if st.ramp is not None else folder
            cfg_dir.mkdir(parents=True, exist_ok=True)
            if st.env == "coupled":
                parts.append(_resolve_coupled(pipe, st, i, k, value, over, cfg_dir, where))
            else:
                parts.append(_resolve_paper(pipe, st, i, k, value, over, cfg_dir, where))
            if parts[-1].observation != parts[0].observation:
                raise InputError(f"{where}: ramp: {st.ramp.key} changes the observation")
        out.append(parts)
    _check_chain(pipe, out)
    _check_ends(pipe, out[-1][-1])
    return out


def _check_ends(pipe: Pipeline, last: Part) -> None:
    """The evaluation's config and the final check's robot load, and the check's legs run the
    ``last`` stage's gait clock as it observes it (before hours of training)."""
    ev, chk = pipe.file.eval, pipe.file.check
    if ev.config is not None:
        try:
            load_training(pipe.folder / ev.config)
        except InputError as exc:
            raise InputError(f"{pipe.path}: eval.config: {exc}") from None
    if chk is not None:
        from twin.flights.walk_check import range_setup
        from twin.settings import load_setup

        scenario = pipe.folder / chk.scenario if chk.scenario is not None else None
        try:
            setup = load_setup(pipe.folder / chk.config, scenario=scenario)
            if chk.range:
                range_setup(setup)
        except InputError as exc:
            raise InputError(f"{pipe.path}: check: {exc}") from None
        clock = last.legs.env.gait_clock
        meta = {"observation": last.observation, "gait_clock": clock and clock.meta()}
        try:
            check_policy_clock(meta, setup.legs)
        except ValueError as exc:
            raise InputError(
                f"{pipe.path}: check: {chk.config}: its legs do not run the last stage's gait "
                f"clock ({exc})"
            ) from None


def _abs_files(files: Any, folder: Path) -> dict[str, str]:
    """A twin config's ``files`` with each path absolute (the policy's stays: the repository
    root's, as twin.settings reads it)."""
    if not isinstance(files, dict):
        return {}
    return {
        k: v if k == "policy" or not isinstance(v, str) else str((folder / v).resolve())
        for k, v in files.items()
    }


def _named_from(path: str | Path, folder: Path) -> str:
    """How a resolved config in ``folder`` names ``path``: relative to it where both are in
    the repository (a checkout moved or cloned elsewhere, its runs with it, still reads them),
    absolute where the run folder or the file is outside it."""
    path, folder = Path(path), Path(folder)
    if path.is_relative_to(REPO_ROOT) and folder.is_relative_to(REPO_ROOT):
        return os.path.relpath(path, folder)
    return str(path)


def _shown(path: str | Path) -> str:
    """A source file as a resolved config's header names it: from the repository root."""
    path = Path(path).resolve()
    return str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)


def _write(path: Path, data: dict[str, Any], what: str) -> Path:
    head = f"# {what}, resolved by the training pipeline (twin/envs/pipeline.py)\n"
    path.write_text(head + yaml.safe_dump(jsonable(data, finite=False), sort_keys=False))
    return path


def _resolve_coupled(pipe, st, i, k, value, over, cfg_dir, where) -> Part:
    src = pipe.folder / st.config
    coupled = read_yaml(src)
    if not isinstance(coupled.get("twin"), str):
        raise InputError(f"{where}: config: {src}: twin: missing (a coupled training config)")
    twin_src = (src.parent / coupled["twin"]).resolve()
    twin = read_yaml(twin_src)
    files = _abs_files(twin.get("files"), twin_src.parent)
    files |= _abs_files(over["twin"].get("files"), pipe.folder)
    if "legs" not in files:
        raise InputError(f"{where}: {twin_src}: files.legs: missing")
    legs = _merged(read_yaml(Path(files["legs"])), over["legs"])
    validate(legs, LegsConfig, f"{where}: legs")
    twin = _merged(twin, over["twin"])
    rng = (twin.get("bars") or {}).get("range")
    if isinstance(rng, dict) and isinstance(rng.get("scenario"), str):
        # named relative to the file that set it (the stage's override or the twin's own), as
        # the files are, so that the resolved twin.yaml flies its range scenario by itself
        ours = ((over["twin"].get("bars") or {}).get("range") or {}).get("scenario")
        named_in = pipe.folder if ours is not None else twin_src.parent
        rng["scenario"] = _named_from((named_in / rng["scenario"]).resolve(), cfg_dir)
    twin["files"] = {
        k: v if k == "policy" or not isinstance(v, str) else _named_from(v, cfg_dir)
        for k, v in files.items()
    } | {"legs": "legs.yaml"}  # the twin's own, beside it
    validate(twin, TwinConfig, f"{where}: twin")
    coupled = _merged(coupled, over["coupled"])
    coupled["twin"] = "twin.yaml"
    coupled["train"] = dict(coupled.get("train") or {}) | over["train"]
    validate(coupled, CoupledFile, f"{where}: coupled")
    validate(legs["train"] | coupled["train"], TrainConfig, f"{where}: train")
    _write(cfg_dir / "legs.yaml", legs, f"the legs ({_shown(files['legs'])})")
    _write(cfg_dir / "twin.yaml", twin, f"the twin ({_shown(twin_src)})")
    path = _write(cfg_dir / "coupled.yaml", coupled, f"the coupled training ({_shown(src)})")
    try:
        tr = load_training(path)
    except InputError as exc:
        raise InputError(f"{where}: {_sections(str(exc), cfg_dir)}") from None
    return Part(st, i, k, value, path, tr.legs, tr, tr.meta()["observation"])


def _sections(message: str, cfg_dir: Path) -> str:
    """An error on a stage's resolved configs with each file named by the section of the
    stage that sets it (``coupled: ...``): where the user edits it, not the scratch file the
    validation resolved it into."""
    for name in ("coupled", "twin", "legs"):
        message = message.replace(f"{cfg_dir / name}.yaml: ", f"{name}: ")
    return message


def _resolve_paper(pipe, st, i, k, value, over, cfg_dir, where) -> Part:
    src = pipe.folder / st.config
    legs = _merged(read_yaml(src), over["legs"])
    legs["train"] = dict(legs.get("train") or {}) | over["train"]
    cfg = validate(legs, LegsConfig, f"{where}: legs")
    path = _write(cfg_dir / "legs.yaml", legs, f"the legs ({_shown(src)})")
    return Part(st, i, k, value, path, cfg, None, cfg.train.observation)


def _observation_space(part: Part):
    """The observation's bounds, as the envs give them (legs.env.Observation)."""
    from legs.env import Observation
    from legs.model import LegModel

    obs = Observation(part.legs, part.observation, LegModel(part.legs))
    return np.asarray(obs.low), np.asarray(obs.high)


def _check_chain(pipe: Pipeline, parts: list[list[Part]]) -> None:
    """A stage that starts from the previous one takes its observation (or, fine-tuned, its
    first values: widened) and, resumed, its PPO settings."""
    for i in range(1, len(parts)):
        st, prev, cur = pipe.file.stages[i], parts[i - 1][-1], parts[i][0]
        if st.start == "scratch":
            continue
        where = f"{pipe.path}: stages.{i} ({st.name})"
        (lo0, hi0), (lo1, hi1) = _observation_space(prev), _observation_space(cur)
        n, m = len(lo0), len(lo1)
        same = prev.observation == cur.observation and n == m
        prefix = n < m and np.array_equal(lo0, lo1[:n]) and np.array_equal(hi0, hi1[:n])
        if not (same or (st.mode == "fine_tune" and prefix)):
            how = " (mode resume cannot widen it; fine_tune can)" if prefix else ""
            raise InputError(
                f"{where}: start {st.start}: stage {prev.stage.name!r}'s checkpoint takes "
                f"{prev.observation} ({n} values), this stage's env gives {cur.observation} "
                f"({m} values){how}"
            )
        if st.mode == "resume":
            a, b = prev.legs.train, cur.legs.train
            for key in _KEPT_ON_RESUME:
                if getattr(a, key) != getattr(b, key):
                    raise InputError(
                        f"{where}: mode resume keeps the saved model's train.{key} "
                        f"({getattr(a, key)}); this stage's is {getattr(b, key)}: use mode "
                        "fine_tune"
                    )


def validate_pipeline(pipe: Pipeline, machine: dict[str, Any] | None = None) -> list[list[Part]]:
    """Resolve every stage in a scratch folder: all of the file's bad input, before any run."""
    with tempfile.TemporaryDirectory(prefix="pipeline-") as tmp:
        return resolve(pipe, Path(tmp), machine or {})


def git_commit() -> dict[str, Any]:
    """The repository's commit and whether its tracked files differ from it."""

    def git(*args: str) -> str | None:
        try:
            res = subprocess.run(
                ["git", "-C", str(REPO_ROOT), *args], capture_output=True, text=True, check=True
            )
        except (OSError, subprocess.CalledProcessError):
            return None
        return res.stdout.strip()

    sha = git("rev-parse", "HEAD")
    dirty = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": sha, "dirty": None if dirty is None else bool(dirty)}


# what a run writes beside its stages once they are done (PipelineRun.run)
_RUN_OUTPUTS = ("check", "policy.npz", "policy.json", "policy_sb3.zip", "summary.json",
                "learning_curve.csv", "learning_curve.png")  # fmt: skip


def _specs(pipe: Pipeline) -> list[dict[str, Any]]:
    """Each stage's definition as the file gives it (what a changed file is compared on)."""
    return [jsonable(s.model_dump(mode="json")) for s in pipe.file.stages]


# a stage's resolved config's path to another of its stage's, as a run written before they
# named each other relatively held it (absolute): where that run's folder was
_OWN_CONFIG = re.compile(r"^(/\S*)/\d\d-[^/\s]+/config/")


def _placeless(configs: dict[str, str], stage_dir: Path) -> dict[str, Any]:
    """A stage's resolved configs (``_config_files``) as compared on a changed file: read, with
    every file they name put in the run folder (``<run>/...``) or the repository
    (``<repo>/...``) rather than at a place on this machine, so that a run moved with its
    checkout compares the same, and a run that named its files absolutely (an older one)
    compares the same as its configs written now.  Comments (the sources' names) and the
    twin's ``bars`` (what ``twin legs check`` asks of the export, not what a stage trains on)
    are left out."""
    run_dir = Path(stage_dir).resolve().parent
    roots = [(str(run_dir), "<run>"), (str(REPO_ROOT), "<repo>")]
    data = {rel: yaml.safe_load(text) for rel, text in configs.items()}
    for rel, d in data.items():  # an older run's own folder, and its repository's
        named = d.get("twin") if Path(rel).name == "coupled.yaml" and isinstance(d, dict) else None
        m = _OWN_CONFIG.match(named) if isinstance(named, str) else None
        if m is not None:
            roots.append((m.group(1), "<run>"))
            if run_dir.is_relative_to(REPO_ROOT):
                inside = str(run_dir.relative_to(REPO_ROOT))
                if m.group(1).endswith("/" + inside):
                    roots.append((m.group(1)[: -len(inside) - 1], "<repo>"))
    roots.sort(key=lambda r: -len(r[0]))  # the run folder before the repository it is in

    def place(value: str, folder: Path) -> str:
        path = os.path.normpath(os.path.join(folder, value))
        for root, tag in roots:
            if path == root or path.startswith(root + os.sep):
                return tag + path[len(root) :]
        return path

    for rel, d in data.items():
        if not isinstance(d, dict):
            continue
        folder = Path(stage_dir).resolve() / "config" / Path(rel).parent
        name = Path(rel).name
        if name == "coupled.yaml" and isinstance(d.get("twin"), str):
            d["twin"] = place(d["twin"], folder)
        if name == "twin.yaml":
            # the acceptance's bars and the range scenario they fly: the check's, not what the
            # stage trains on (an older run named that scenario as its source twin did)
            d.pop("bars", None)
        if name == "twin.yaml" and isinstance(d.get("files"), dict):
            d["files"] = {
                k: place(v, folder) if k != "policy" and isinstance(v, str) else v
                for k, v in d["files"].items()
            }
    return data


def _stage_snapshot(run_dir: Path, old: dict[str, Any]) -> dict[str, Any]:
    """A run's stage definitions and resolved configs as they were, before a changed file
    resolves its own over them.  A run from before definitions were recorded has them in its
    pipeline text."""
    specs = old.get("stage_specs")
    if specs is None:
        try:
            raw = yaml.safe_load(old.get("pipeline_text", "")) or {}
            specs = [
                jsonable(Stage.model_validate(st).model_dump(mode="json"))
                for st in raw.get("stages", [])
            ]
        except (yaml.YAMLError, ValueError):
            specs = []  # nothing comparable: every stage trains again
    configs = {f: _config_files(run_dir / f) for f in old.get("stages", [])}
    return {"specs": specs, "configs": configs}


def _config_files(stage_dir: Path) -> dict[str, str]:
    """A stage's resolved configs as written, by relative path."""
    cfg = stage_dir / "config"
    if not cfg.is_dir():
        return {}
    return {str(p.relative_to(cfg)): p.read_text() for p in sorted(cfg.rglob("*.yaml"))}


def _read_json(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _write_json(path: Path, obj: dict[str, Any]) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")
    tmp.replace(path)  # a run killed mid-write keeps the last whole file


def checkpoints(stage_dir: Path) -> list[tuple[int, Path]]:
    """A stage's checkpoints, (sample count, path), in rising count."""
    folder = stage_dir / "checkpoints"
    found = [
        (int(m[1]), p) for p in folder.glob("ppo_*_steps.zip") if (m := _CHECKPOINT.match(p.name))
    ]
    return sorted(found)


def saved_whole(path: Path) -> bool:
    """Whether an SB3 zip was written to its end (its archive reads back, CRCs and all)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            return z.testzip() is None and "data" in z.namelist()
    except (OSError, zipfile.BadZipFile):
        return False


def _curve_rows(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _truncate_curve(path: Path, samples: int, since: int = -1) -> float:
    """Keep the learning curve's episodes up to ``samples`` (a resumed stage's later ones were
    trained by the model that was lost); the training's wall time (s) to the last kept
    episode after ``since`` samples (the killed attempts': each training's ``wall_s`` counts
    from its start), 0 where none."""
    if not path.is_file():
        return 0.0
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    keep = [rows[0]] + [r for r in rows[1:] if int(float(r[0])) <= samples]
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(keep)
    if "wall_s" not in rows[0]:
        return 0.0
    col = rows[0].index("wall_s")
    walls = [float(r[col]) for r in keep[1:] if int(float(r[0])) > since]
    if not walls:  # (killed before its first episode ended)
        return 0.0
    # each attempt's wall_s counts from its start: one killed again before a part ended left
    # its episodes before the next attempt's, whose clock starts again from 0
    return sum(a for a, b in zip(walls, [*walls[1:], -1.0], strict=True) if b < a)


def best_checkpoint(stage_dir: Path, window: int, final: tuple[int, Path]) -> dict[str, Any]:
    """The stage's checkpoint (or final model) after the best ``window`` samples of its
    learning curve: the highest mean of Algorithm 1's episode score over the episodes that
    ended in the ``window`` samples before it (later wins a tie; none with episodes: the
    final model)."""
    rows = _curve_rows(stage_dir / "learning_curve.csv")
    done = np.array([[float(r["samples"]), float(r["return"])] for r in rows]).reshape(-1, 2)
    best = {"samples": final[0], "model": str(final[1]), "curve_score": None}
    for n, path in [*checkpoints(stage_dir), final]:
        inside = (done[:, 0] > n - window) & (done[:, 0] <= n)
        if not inside.any():
            continue
        score = float(done[inside, 1].mean())
        if best["curve_score"] is None or score >= best["curve_score"]:
            best = {"samples": n, "model": str(path), "curve_score": round(score, 2)}
    return best


def _eval_row(r: dict[str, Any]) -> dict[str, Any]:
    """A speed's figures the run's table shows (the whole row is in the stage's eval.json)."""
    if "duration_s" not in r:
        return {"speed_mps": r["speed_mps"], "fell_at_x_m": r.get("fell_at_x_m")}
    return {
        "speed_mps": r["speed_mps"],
        "both_feet_off_frac": r["both_feet_off_frac"],
        "stance_foot_speed_median_mps": r["stance_foot_speed_median_mps"],
        "airframe_pitch_max_abs_deg": r["airframe_pitch_deg"]["max_abs"],
        "hip_height_error_p95_m": r["hip_height_error_m"]["p95"],
        "stride_m": r["stride_m"],
        "fell_at_x_m": r.get("fell_at_x_m"),
    }


class PipelineRun:
    """One run of a pipeline in one folder: :meth:`open` it (new, or resumed), :meth:`run`."""

    def __init__(
        self,
        pipe: Pipeline,
        run: RunDir,
        seed: int,
        machine: dict[str, Any],
        *,
        progress: bool = True,
        log: Callable[[str], None] = lambda _: None,
    ):
        self.pipe, self.run_dir, self.seed, self.machine = pipe, run, seed, machine
        self.path = run.path.resolve()
        self.progress, self.log = progress, log
        self.parts = resolve(pipe, self.path, machine)
        # the evaluation's and the check's configs as they are now: a config edited while
        # the run trains does not reach its later stages (their own are resolved above)
        ev, chk = pipe.file.eval, pipe.file.check
        self._eval_tr = load_training(pipe.folder / ev.config) if ev.config is not None else None
        self._check_setup = None
        if chk is not None:
            from twin.settings import load_setup

            scenario = pipe.folder / chk.scenario if chk.scenario is not None else None
            self._check_setup = load_setup(pipe.folder / chk.config, scenario=scenario)

    @classmethod
    def open(
        cls,
        pipe: Pipeline,
        out: Path | None,
        seed: int,
        machine: dict[str, Any] | None = None,
        *,
        from_changed: bool = False,
        **kw: Any,
    ) -> PipelineRun:
        """A new run folder (``out``, or ``runs/<UTC time>-legs-pipeline/``), or the run in
        ``out`` resumed: the same pipeline text, sweep settings and seed, or bad input.  With
        ``from_changed`` the run's file may have changed since: the stages before the first
        changed one (its definition or its resolved configs) are kept, that one and the rest
        are moved aside into ``superseded/<UTC time>/`` and trained again (the training is
        seeded: the same stages give the same models).  The whole file is checked before the
        folder is made."""
        machine = dict(machine or {})
        validate_pipeline(pipe, machine)
        old = _read_json(Path(out) / RUN_JSON) if out is not None else None
        if old is not None:
            for key, now in (("pipeline_text", pipe.text), ("params", pipe.params), ("seed", seed)):
                if key == "pipeline_text" and from_changed:
                    continue
                if old.get(key) != jsonable(now):
                    what = "pipeline file" if key == "pipeline_text" else key
                    hint = (
                        ", give a new folder, or --from-changed to keep its stages before the"
                        " first changed one"
                        if key == "pipeline_text"
                        else ", or give a new folder"
                    )
                    raise InputError(
                        f"--out: {out}: a run of another {what} ({old['pipeline']}, seed "
                        f"{old['seed']}); resume it with the same{hint}"
                    )
            run = RunDir(Path(out))
            if old.get("pipeline_text") != pipe.text:
                before = _stage_snapshot(run.path, old)
                changed = cls(pipe, run, seed, machine, **kw)  # the new file's configs
                changed._supersede(old, before)
                return changed
        else:
            run = RunDir.create("legs-pipeline", out)
            _write_json(
                run.path / RUN_JSON,
                {
                    "pipeline": str(pipe.path),
                    "pipeline_text": pipe.text,
                    "params": pipe.params,
                    "seed": seed,
                    "machine": machine,
                    "stages": [stage_folder(i, s) for i, s in enumerate(pipe.file.stages)],
                    "stage_specs": _specs(pipe),
                }
                | git_commit(),
            )
            (run.path / "pipeline.yaml").write_text(pipe.text)
        return cls(pipe, run, seed, machine, **kw)

    def _supersede(self, old: dict[str, Any], before: dict[str, Any]) -> None:
        """After the file changed: move the old run's stages from the first changed one on
        (and the run's export, check and summary) into ``superseded/<UTC time>/``, with their
        configs as they were, and record the change in the run's json."""
        import datetime as dt

        specs, old_specs = _specs(self.pipe), before["specs"]
        folders = [stage_folder(i, s) for i, s in enumerate(self.pipe.file.stages)]
        keep = 0
        for i, folder in enumerate(folders):
            same = (
                i < len(old_specs)
                and old_specs[i] == specs[i]
                and i < len(old["stages"])
                and old["stages"][i] == folder
                and _placeless(before["configs"].get(folder, {}), self.path / folder)
                == _placeless(_config_files(self.path / folder), self.path / folder)
            )
            if not same:
                break
            keep = i + 1
        stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
        aside = self.path / "superseded" / stamp
        moved = []
        for folder in old["stages"][keep:]:
            src = self.path / folder
            if not src.exists():
                continue
            aside.mkdir(parents=True, exist_ok=True)
            shutil.move(src, aside / folder)
            cfg = aside / folder / "config"
            shutil.rmtree(cfg, ignore_errors=True)  # the new file's, written by the resolve
            for rel, text in before["configs"].get(folder, {}).items():
                (cfg / rel).parent.mkdir(parents=True, exist_ok=True)
                (cfg / rel).write_text(text)
            moved.append(folder)
        for name in _RUN_OUTPUTS:
            if (self.path / name).exists():
                aside.mkdir(parents=True, exist_ok=True)
                shutil.move(self.path / name, aside / name)
        if aside.exists():
            (aside / "pipeline.yaml").write_text(old.get("pipeline_text", ""))
        run = dict(old)
        run |= {
            "pipeline": str(self.pipe.path),
            "pipeline_text": self.pipe.text,
            "stages": folders,
            "stage_specs": specs,
            "superseded": [
                *old.get("superseded", []),
                {"at": stamp, "kept": keep, "moved": moved, "folder": self._rel(aside)},
            ],
        }
        _write_json(self.path / RUN_JSON, run)
        (self.path / "pipeline.yaml").write_text(self.pipe.text)
        kept = ", ".join(folders[:keep]) or "none"
        self.log(f"the pipeline file changed: stages kept {kept}; the rest trained again")
        # the stages moved aside had the new configs written into their old folders
        self.parts = resolve(self.pipe, self.path, self.machine)

    # --- stages -------------------------------------------------------------------------

    def stage_dir(self, i: int) -> Path:
        return self.path / stage_folder(i, self.pipe.file.stages[i])

    def _rel(self, path: Path | str) -> str:
        """A path in the run folder as its manifests record it: relative to the folder (which
        may move), any other as it is."""
        path = Path(path)
        return str(path.relative_to(self.path)) if path.is_relative_to(self.path) else str(path)

    def _start_point(self, i: int) -> tuple[Path | None, int]:
        """Where stage ``i`` starts: the model and its sample count (none, 0: scratch)."""
        st = self.pipe.file.stages[i]
        if st.start == "scratch":
            return None, 0
        prev = _read_json(self.stage_dir(i - 1) / MANIFEST_JSON)
        assert prev is not None  # the stages run in order
        pick = prev["final"] if st.start == "final" else prev["best"]
        return self.path / pick["model"], int(pick["samples"])

    def _train_stage(self, i: int) -> dict[str, Any]:
        """Train stage ``i`` to its samples, from where it stands; its state after each part."""
        from legs.train import train

        st, parts, sdir = self.pipe.file.stages[i], self.parts[i], self.stage_dir(i)
        where = f"{self.pipe.path}: stages.{i} ({st.name})"
        state = _read_json(sdir / STATE_JSON)
        model: Path | None = None
        if state is None:
            start, start_n = self._start_point(i)
            start_n = start_n if st.mode == "resume" else 0
            state = {
                "start": {
                    "from": st.start,
                    "mode": None if start is None else st.mode,
                    "model": None if start is None else self._rel(start),
                },
                "start_samples": start_n,
                "samples": start_n,
                "parts_done": 0,
                "train_wall_s": 0.0,
                "trained": 0,  # samples of the training calls that finished (train_wall_s's)
                "resumed_at": [],
            }
            _write_json(sdir / STATE_JSON, state)
        else:
            # the latest model saved whole: a checkpoint, or the last part's end (a run killed
            # while it wrote one leaves a damaged zip); none: the stage starts again
            saved = checkpoints(sdir)
            prior = state["samples"]  # where the killed attempt started
            if state["parts_done"] > 0:
                saved.append((state["samples"], sdir / "model.zip"))
            for n_saved, path in sorted(saved, key=lambda s: s[0], reverse=True):
                if saved_whole(path):
                    state["samples"], model = n_saved, path
                    break
                self.log(f"{st.name}: {path.name} is damaged (written when the run stopped)")
            else:
                state["samples"], state["parts_done"] = state["start_samples"], 0
            if model is not None:
                state["resumed_at"].append(state["samples"])
                self.log(f"{st.name}: resuming at {state['samples']} samples ({model.name})")
            # the killed attempt's training to the checkpoint resumed from counts, as its
            # samples do
            wall = _truncate_curve(
                sdir / "learning_curve.csv", state["samples"] if model else -1, prior
            )
            if model is not None and state["samples"] > prior:
                state["train_wall_s"] = round(state["train_wall_s"] + wall, 1)
                state["trained"] += state["samples"] - prior
        start = self.path / state["start"]["model"] if state["start"]["model"] else None
        n = len(parts)
        for k, part in enumerate(parts):
            target = state["start_samples"] + round(st.samples * (k + 1) / n)
            if state["samples"] >= target:
                continue
            if model is not None:
                how = {"resume": model}
            elif start is not None:
                how = {st.mode: start}
            else:
                how = {}
            ramp = f", part {k + 1}/{n}: {st.ramp.key} = {part.value:g}" if st.ramp else ""
            self.log(
                f"stage {i + 1}/{len(self.parts)} {st.name}{ramp}: "
                f"{target - state['samples']} samples in {sdir} ..."
            )
            try:
                done = train(
                    part.legs,
                    sdir,
                    seed=self.seed,
                    total_timesteps=target - state["samples"],
                    progress=self.progress,
                    **how,
                    **part.train_args(self.seed),
                )
            except ValueError as exc:  # a checkpoint that does not fit the env, or its vec env
                src = "".join(f"{p}: " for p in how.values())
                raise InputError(f"{where}: {src}{exc}") from None
            model = sdir / "model.zip"
            state["samples"], state["parts_done"] = done["samples"], k + 1
            state["train_wall_s"] = round(state["train_wall_s"] + done["train_wall_s"], 1)
            state["trained"] += done["samples_this_run"]
            _write_json(sdir / STATE_JSON, state)
        return state

    def _eval_training(self, i: int) -> CoupledTraining:
        """What stage ``i``'s evaluation flies: the eval config's robot and env (the stage's
        own where the file names none) on the gait clock the stage trained on."""
        part = self.parts[i][-1]
        if self._eval_tr is None:
            return part.training if part.training is not None else load_training(None)
        return self._eval_tr.with_gait_clock(part.legs.env.gait_clock)

    def _run_stage(self, i: int) -> dict[str, Any]:
        from legs.export import NumpyPolicy
        from legs.train import plot_learning_curve, theoretical_max_return
        from twin.envs.evaluate import evaluate_coupled

        st, sdir, part = self.pipe.file.stages[i], self.stage_dir(i), self.parts[i][-1]
        t0 = time.perf_counter()
        state = self._train_stage(i)
        samples = state["samples"] - state["start_samples"]
        curve = sdir / "learning_curve.csv"
        png = plot_learning_curve(
            curve,
            sdir / "learning_curve.png",
            theoretical_max_return(part.legs),
            part.legs.train.reward_sampling,
        )
        final = (state["samples"], sdir / "model.zip")
        best = best_checkpoint(sdir, part.legs.train.checkpoint_every, final)
        ev = self.pipe.file.eval
        self.log(f"{st.name}: evaluating on the coupled env ({len(ev.speeds_mps)} speeds, "
                 f"{ev.episodes} episodes) ...")  # fmt: skip
        training = self._eval_training(i)
        policy = NumpyPolicy.load(sdir / "policy.npz")
        try:
            summary = evaluate_coupled(
                policy, training, speeds_mps=ev.speeds_mps, episodes=ev.episodes, seed=ev.seed
            )
        except ValueError as exc:  # a policy whose observation the eval config's env lacks
            raise InputError(f"{self.pipe.path}: eval: {training.source}: {exc}") from None
        summary |= {"config": str(training.source), "policy": self._rel(sdir / "policy.npz")}
        _write_json(sdir / "eval.json", summary)
        rows = _curve_rows(curve)
        tail = [float(r["return"]) for r in rows[-max(1, len(rows) // 10) :]]
        wall = time.perf_counter() - t0  # this attempt's: its training, curve and eval
        manifest = {
            "stage": st.name,
            "index": i,
            "status": "done",
            "env": st.env,
            "config": st.config,
            "resolved": [self._rel(p.config) for p in self.parts[i]],
            "observation": part.observation,
            "start": state["start"],
            "seed": self.seed,
            "samples": samples,
            "samples_total": state["samples"],
            "train_wall_s": state["train_wall_s"],
            "wall_s": round(wall, 1),  # of the attempt that finished it
            "samples_per_s": round(state["trained"] / state["train_wall_s"], 1)
            if state["train_wall_s"]
            else None,
            "n_envs": part.legs.train.n_envs,
            "vec_env": part.legs.train.vec_env,
            "resumed_at": state["resumed_at"],
            "ramp": None
            if st.ramp is None
            else st.ramp.model_dump() | {"values": [p.value for p in self.parts[i]]},
            "curve": {
                "episodes": len(rows),
                "score_last_tenth": round(float(np.mean(tail)), 2) if tail else None,
            },
            "final": {
                "samples": final[0],
                "model": self._rel(final[1]),
                "policy": self._rel(sdir / "policy.npz"),
            },
            "best": best | {"model": self._rel(best["model"])},
            "eval": {
                "config": summary["config"],
                "episodes": summary["episodes"],
                "return_mean": round(summary["return_mean"], 2),
                "return_pct": round(summary["return_pct"], 2),
                "speeds": [_eval_row(r) for r in summary["speeds"]],
            },
            "figures": [self._rel(png)],
        } | git_commit()
        _write_json(sdir / MANIFEST_JSON, manifest)
        (sdir / STATE_JSON).unlink(missing_ok=True)
        return manifest

    # --- the run ------------------------------------------------------------------------

    def run(self) -> dict[str, Any]:
        """Every stage not yet done, in order; then the export, the run's learning curve and
        (the file's ``check``) ``twin legs check`` of the policy.  The run's summary."""
        manifests = []
        for i, st in enumerate(self.pipe.file.stages):
            man = _read_json(self.stage_dir(i) / MANIFEST_JSON)
            if man is not None and man.get("status") == "done":
                self.log(f"stage {i + 1}/{len(self.parts)} {st.name}: done, skipped")
            else:
                man = self._run_stage(i)
            manifests.append(man)
        curve_png = self._learning_curve(manifests)
        check = self._check() if self.pipe.file.check is not None else None
        policy = self._export(manifests, check)
        summary = {
            "pipeline": str(self.pipe.path),
            "what": self.pipe.file.what,
            "seed": self.seed,
            "params": self.pipe.params,
            "run": str(self.path),
            "samples": sum(m["samples"] for m in manifests),
            "train_wall_s": round(sum(m["train_wall_s"] for m in manifests), 1),
            "stages": manifests,
            "policy": policy,
            "learning_curve_png": str(curve_png),
            "check": check,
        } | git_commit()
        self.run_dir.write_summary(summary)
        return summary

    def _learning_curve(self, manifests: list[dict[str, Any]]) -> Path:
        """The stages' learning curves end to end, in the run's samples (``stage`` column)."""
        from legs.train import plot_learning_curve, theoretical_max_return

        path, offset = self.path / "learning_curve.csv", 0
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["samples", "return", "length", "stage"])
            for i, m in enumerate(manifests):
                start = m["samples_total"] - m["samples"]
                for r in _curve_rows(self.stage_dir(i) / "learning_curve.csv"):
                    n = offset + int(float(r["samples"])) - start
                    w.writerow([n, r["return"], r["length"], m["stage"]])
                offset += m["samples"]
        legs = self.parts[-1][-1].legs
        return plot_learning_curve(
            path, self.path / "learning_curve.png", theoretical_max_return(legs)
        )

    def _check(self) -> dict[str, Any]:
        """``twin legs check`` of the run's last model, in ``check/`` (kept once done)."""
        import dataclasses

        from legs.export import NumpyPolicy
        from twin.flights.walk_check import check_policy, with_seeds

        done = _read_json(self.path / "check" / "summary.json")
        if done is not None:
            return done
        spec = self.pipe.file.check
        policy = self.stage_dir(len(self.parts) - 1) / "policy.npz"
        setup = self._check_setup
        assert setup is not None  # the file has its check
        setup = with_seeds(dataclasses.replace(setup, policy_path=policy.resolve()), spec.seeds)
        episodes = spec.episodes or setup.legs.eval.episodes
        out = RunDir(self.path / "check.partial")
        self.log(f"twin legs check of {policy} (seeds {spec.seeds}) ...")
        s = check_policy(
            setup,
            NumpyPolicy.load(policy).observation,
            episodes=episodes,
            write_json=out.write_json,
            on_progress=self.log,
            with_range=spec.range,
        )
        held = sum(s["bars"].values())
        s |= {"config": str(setup.source), "held": held, "of": len(s["bars"])}
        out.write_summary(s)
        shutil.rmtree(self.path / "check", ignore_errors=True)
        out.path.replace(self.path / "check")
        return json.loads((self.path / "check" / "summary.json").read_text())

    def _export(self, manifests: list[dict[str, Any]], check: dict | None) -> dict[str, str]:
        """The last stage's model as ``policy_sb3.zip``, its export as ``policy.npz`` and the
        provenance as ``policy.json`` (as ``legs/policies/walker_coupled.json``)."""
        import torch

        last = self.stage_dir(len(self.parts) - 1)
        sb3, npz = self.path / "policy_sb3.zip", self.path / "policy.npz"
        shutil.copyfile(last / "model.zip", sb3)
        shutil.copyfile(last / "policy.npz", npz)
        ev = manifests[-1]["eval"]
        twin = None
        if check is not None:
            failing = [k for k, ok in check["bars"].items() if not ok]
            twin = {
                "command": f"twin legs check --config {check['config']} --policy {npz}",
                "bars": f"{check['held']} of {check['of']}",
                "failing": failing or "none",
            }
        provenance = {
            "what": self.pipe.file.what,
            "command": f"twin legs train --pipeline {self.pipe.path} --seed {self.seed}",
            "pipeline": str(self.pipe.path),
            "params": self.pipe.params,
            "seed": self.seed,
            "samples": sum(m["samples"] for m in manifests),
            "stages": [
                {
                    "stage": m["stage"],
                    "start": m["start"]["from"],
                    "mode": m["start"]["mode"],
                    "samples": m["samples"],
                    "train_wall_s": m["train_wall_s"],
                    "eval_return_pct": m["eval"]["return_pct"],
                }
                for m in manifests
            ],
            "machine": (
                f"{platform.machine()}, {os.cpu_count()} cores, torch {torch.__version__}, "
                f"{manifests[-1]['vec_env']} x{manifests[-1]['n_envs']}"
            ),
            "learning_curve": "learning_curve.csv",
            "eval": {"coupled": ev, "twin": twin},
        } | git_commit()
        _write_json(self.path / "policy.json", provenance)
        return {"policy": str(npz), "sb3": str(sb3), "json": str(self.path / "policy.json")}


def _start(start: dict[str, Any]) -> str:
    return "scratch" if start["mode"] is None else f"{start['from']} ({start['mode']})"


def _duration(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.2f} h"


def table(summary: dict[str, Any]) -> str:
    """The run's stages side by side: samples, wall time, the learning curve, the evaluation."""
    stages = summary["stages"]
    cols = [m["stage"] for m in stages]
    rows: list[tuple[str, list[str]]] = [
        ("start", [_start(m["start"]) for m in stages]),
        ("samples", [f"{m['samples']:,}" for m in stages]),
        ("train wall", [_duration(m["train_wall_s"]) for m in stages]),
        ("samples/s", [str(m["samples_per_s"]) for m in stages]),
        ("curve score, last 10 %", [str(m["curve"]["score_last_tenth"]) for m in stages]),
        ("best: samples", [f"{m['best']['samples']:,}" for m in stages]),
        ("eval return (% of max)", [f"{m['eval']['return_pct']:.1f}" for m in stages]),
    ]
    speeds = [r["speed_mps"] for r in stages[-1]["eval"]["speeds"]]
    for j, v in enumerate(speeds):
        for key, label in (
            ("both_feet_off_frac", "both feet off"),
            ("stance_foot_speed_median_mps", "stance median (m/s)"),
            ("airframe_pitch_max_abs_deg", "pitch max (deg)"),
        ):
            vals = []
            for m in stages:
                r = m["eval"]["speeds"][j] if j < len(m["eval"]["speeds"]) else {}
                x = r.get(key)
                vals.append(
                    f"fell {r['fell_at_x_m']:.1f} m"
                    if x is None and r.get("fell_at_x_m") is not None
                    else "-"
                    if x is None
                    else f"{x:.3f}"
                )
            rows.append((f"{v:g} m/s {label}", vals))
    w0 = max(len(label) for label, _ in rows)
    widths = [max(len(c), *(len(v[k]) for _, v in rows)) for k, c in enumerate(cols)]
    lines = [" " * w0 + "  " + "  ".join(c.rjust(w) for c, w in zip(cols, widths, strict=True))]
    for label, vals in rows:
        lines.append(
            label.ljust(w0)
            + "  "
            + "  ".join(v.rjust(w) for v, w in zip(vals, widths, strict=True))
        )
    lines.append(f"samples in all: {summary['samples']:,}; policy: {summary['policy']['policy']}")
    if summary.get("check"):
        c = summary["check"]
        lines.append(f"twin legs check: {c['held']} of {c['of']} bars")
    return "\n".join(lines)


def plan(pipe: Pipeline, parts: list[list[Part]]) -> str:
    """``--dry-run``'s table: each stage's config, start, samples and observation."""
    lines = [f"{pipe.path}: {pipe.file.what}"]
    for i, (st, ps) in enumerate(zip(pipe.file.stages, parts, strict=True)):
        ramp = ""
        if st.ramp is not None:
            ramp = (
                f", {st.ramp.key} {st.ramp.start:g} -> {st.ramp.end:g} in {st.ramp.segments} parts"
            )
        start = "scratch" if st.start == "scratch" else f"{st.start} of the last ({st.mode})"
        lines.append(
            f"{i + 1:2d}. {st.name}: {st.env} env on {st.config}, {st.samples:,} samples from "
            f"{start}, observation {ps[0].observation}{ramp}"
        )
    lines.append(f"samples in all: {sum(s.samples for s in pipe.file.stages):,}")
    return "\n".join(lines)
