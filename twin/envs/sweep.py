"""Sweeps of a training pipeline (``twin legs sweep``): an Optuna study on a shared storage
whose trials each run the pipeline with settings drawn from its file's search space (the RL
Zoo's shape: ``--storage``, ``--study``, any number of workers on any number of machines).

Each worker opens the storage with heartbeats (RDB storages: SQLite on one machine, PostgreSQL
or MySQL on many), so that a trial whose worker died is failed by the next worker and retried
with the same settings (``RetryHeartbeatStaleTrialCallback``); the retry runs in the first
try's folder, so it resumes the pipeline at its last checkpoint where the folder is shared.
The objective (``sweep.objective``): ``check``, ``twin legs check``'s bars held plus the last
stage's coupled score scaled into [0, 1) (so that the bars count first); ``eval``, the last
stage's evaluation, % of the maximum return.
"""

from __future__ import annotations

import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

from twin.envs.pipeline import Param, PipelineRun, load_pipeline, validate_pipeline
from twin.errors import InputError
from twin.studies import open_storage

SEED_KEY = "seed"  # a search-space key that is the pipeline's seed, not a setting in the file


def objective(summary: dict[str, Any], kind: str) -> float:
    """A pipeline run's figure for the study (module docstring)."""
    pct = summary["stages"][-1]["eval"]["return_pct"]
    if kind == "eval":
        return float(pct)
    # the score is -100..100 % of the maximum return: (pct + 100) / 201 is in [0, 1)
    return float(summary["check"]["held"]) + (pct + 100.0) / 201.0


def _suggest(trial, key: str, p: Param) -> Any:
    if p.choices is not None:
        return trial.suggest_categorical(key, p.choices)
    if p.integer:
        return trial.suggest_int(key, int(p.low), int(p.high), log=p.log)
    return trial.suggest_float(key, p.low, p.high, log=p.log)


def check_search_space(path: Path, machine: dict[str, Any]) -> None:
    """Validate the pipeline at each end of every range (every choice), before any trial."""
    spec = load_pipeline(path).file.sweep
    if spec is None:
        raise InputError(f"{path}: sweep: missing (the search space and the objective)")
    for key, p in spec.params.items():
        if key == SEED_KEY and not all(isinstance(v, int) and v >= 0 for v in p.values()):
            raise InputError(f"{path}: sweep.params.seed: integers >= 0 (integer: true)")
    for k in range(max(len(p.values()) for p in spec.params.values())):
        params = {
            key: p.values()[min(k, len(p.values()) - 1)]
            for key, p in spec.params.items()
            if key != SEED_KEY
        }
        validate_pipeline(load_pipeline(path, params), machine)


def run_sweep(
    path: Path,
    *,
    storage: str,
    study_name: str,
    trials: int,
    folder: Path,
    sampler_seed: int | None,
    machine: dict[str, Any],
    log: Callable[[str], None] = lambda _: None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run ``trials`` trials as one worker of the study; each trial's pipeline in
    ``folder/trial-<n>`` (n: the first try's number).  The rows of :func:`report` for them."""
    import optuna

    check_search_space(path, machine)
    spec = load_pipeline(path).file.sweep
    store = open_storage(
        storage, heartbeat_s=spec.heartbeat_s, grace_s=spec.grace_s, max_retry=spec.max_retry
    )
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name=study_name,
        storage=store,
        sampler=optuna.samplers.TPESampler(seed=sampler_seed),
        direction="maximize",
        load_if_exists=True,
    )
    mine: list[int] = []

    def run_trial(trial) -> float:
        params = {key: _suggest(trial, key, p) for key, p in spec.params.items()}
        seed = int(params.pop(SEED_KEY, 0))
        frozen = next(t for t in study.get_trials(deepcopy=False) if t.number == trial.number)
        first = optuna.storages.RetryHeartbeatStaleTrialCallback.retried_trial_number(frozen)
        number = trial.number if first is None else first
        out = folder / f"trial-{number:04d}"
        trial.set_user_attr("run", str(out))
        trial.set_user_attr("host", platform.node())
        mine.append(trial.number)
        again = f" (retrying trial {first})" if first is not None else ""
        log(f"trial {trial.number}{again}: seed {seed}, {params}, in {out} ...")
        run = PipelineRun.open(
            load_pipeline(path, params), out, seed, machine, log=log, progress=progress
        )
        summary = run.run()
        trial.set_user_attr("eval_return_pct", [m["eval"]["return_pct"] for m in summary["stages"]])
        if summary["check"] is not None:
            trial.set_user_attr("bars", f"{summary['check']['held']} of {summary['check']['of']}")
        return objective(summary, spec.objective)

    study.optimize(run_trial, n_trials=trials)
    return [r for r in report(store, study_name) if r["number"] in mine]


def report(storage: Any, study_name: str) -> list[dict[str, Any]]:
    """The study's trials, a row each: number, state, value, settings, the first try's number
    (a retry), its run folder and host, its figures."""
    import optuna

    store = open_storage(storage) if isinstance(storage, str) else storage
    try:
        study = optuna.load_study(study_name=study_name, storage=store)
    except KeyError:
        raise InputError(f"--study: {study_name}: no such study in the storage") from None
    rows = []
    for t in study.get_trials(deepcopy=False):
        first = t.system_attrs.get("failed_trial")
        dur = t.duration.total_seconds() if t.duration is not None else None
        rows.append(
            {
                "number": t.number,
                "state": t.state.name,
                "value": t.value,
                "params": t.params,
                "retry_of": first,
                "duration_s": None if dur is None else round(dur, 1),
            }
            | t.user_attrs
        )
    return rows


def report_table(rows: list[dict[str, Any]]) -> str:
    """:func:`report`'s rows as a table."""
    lines = [f"{'trial':>5} {'state':>8} {'value':>9} {'retry of':>8} {'time':>8}  settings"]
    for r in rows:
        value = "" if r["value"] is None else f"{r['value']:.3f}"
        retry = "" if r["retry_of"] is None else str(r["retry_of"])
        dur = "" if r["duration_s"] is None else f"{r['duration_s']:.0f} s"
        params = ", ".join(f"{k.split('.')[-1]}={v:.4g}" if isinstance(v, float) else
                           f"{k.split('.')[-1]}={v}" for k, v in r["params"].items())  # fmt: skip
        lines.append(f"{r['number']:>5} {r['state']:>8} {value:>9} {retry:>8} {dur:>8}  {params}")
    return "\n".join(lines)
