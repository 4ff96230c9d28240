"""``twin legs train --pipeline FILE`` and ``twin legs sweep``: the staged training pipeline
(twin/envs/pipeline.py) and its Optuna sweeps (twin/envs/sweep.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from twin.cli.common import JsonOpt, check_seed, finish, log
from twin.errors import InputError
from twin.runs import RunDir, dumps_summary


def machine_settings(n_envs: int | None, vec_env: str | None) -> dict[str, Any]:
    """This machine's train settings over every stage (``--n-envs``, ``--vec-env``)."""
    return {k: v for k, v in {"n_envs": n_envs, "vec_env": vec_env}.items() if v is not None}


def train_pipeline(
    path: Path,
    out: Path | None,
    seed: int,
    json_: bool,
    dry_run: bool,
    machine: dict,
    from_changed: bool = False,
) -> None:
    """``twin legs train --pipeline``: every stage into one run folder; ``out`` holding a run
    of the same file and seed resumes it (``from_changed``: of a file changed since, from its
    first changed stage)."""
    from twin.envs.pipeline import PipelineRun, load_pipeline, plan, table, validate_pipeline

    pipe = load_pipeline(path)
    if dry_run:
        parts = validate_pipeline(pipe, machine)
        stages = [{"stage": s.name, "samples": s.samples, "observation": p[0].observation}
                  for s, p in zip(pipe.file.stages, parts, strict=True)]  # fmt: skip
        finish(None, {"pipeline": str(path), "stages": stages}, json_, plan(pipe, parts))
        return
    run = PipelineRun.open(pipe, out, seed, machine, from_changed=from_changed, log=log)
    log(f"pipeline {path}, seed {seed}, in {run.path} (tensorboard --logdir {run.path})")
    summary = run.run()
    finish(run.run_dir, summary, json_, table(summary))


def sweep_cmd(
    pipeline: Annotated[
        Path | None, typer.Option(help="The pipeline file with a sweep section.")
    ] = None,
    storage: Annotated[
        str,
        typer.Option(
            help="Optuna storage: sqlite:///study.db (one machine), "
            "postgresql://user:pw@host/db or mysql+pymysql://... (many), journal:PATH."
        ),
    ] = "",
    study: Annotated[str, typer.Option(help="The study's name (workers share it).")] = "",
    trials: Annotated[int, typer.Option(min=1, help="Trials this worker runs.")] = 1,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", help="The study's folder (default: runs/sweep-<study>/), a trial-<n> each."
        ),
    ] = None,
    seed: Annotated[
        int | None,
        typer.Option(
            help="The sampler's seed (default: random, so that workers draw apart).",
            callback=check_seed,
        ),
    ] = None,
    report: Annotated[bool, typer.Option(help="Print the study's trials; run none.")] = False,
    n_envs: Annotated[int | None, typer.Option(help="Parallel envs of every stage.")] = None,
    vec_env: Annotated[
        str | None, typer.Option(help="dummy, subproc or batched, every stage.")
    ] = None,
    json_: JsonOpt = False,
) -> None:
    """Run trials of a pipeline with settings from its search space, as one worker of an Optuna
    study on a shared storage; --report prints the study's trials."""
    from twin.envs import sweep

    if not storage:
        raise InputError("--storage: give the study's storage (e.g. sqlite:///sweep.db)")
    if not study:
        raise InputError("--study: give the study's name")
    if report:
        rows = sweep.report(storage, study)
        if json_:
            print(dumps_summary({"study": study, "trials": rows}), flush=True)
        else:
            print(sweep.report_table(rows), flush=True)
        return
    if pipeline is None:
        raise InputError("--pipeline: give the pipeline file (or --report)")
    folder = RunDir(out if out is not None else Path("runs") / f"sweep-{study}")
    done = sweep.run_sweep(
        pipeline,
        storage=storage,
        study_name=study,
        trials=trials,
        folder=folder.path,
        sampler_seed=seed,
        machine=machine_settings(n_envs, vec_env),
        log=log,
    )
    summary = {"study": study, "storage": storage, "folder": str(folder.path), "trials": done}
    table = sweep.report_table(done)
    finish(None, summary, json_, table + f"\nstudy {study}: trials in {folder.path}")
