"""``twin estimator tune SOURCE``: tune the velocity estimator on recorded data, compare it with
classic differentiators, write the tuned ``estimation.yaml`` (``twin.estimation``)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from twin.cli.common import JsonOpt, OutOpt, SeedOpt, finish, log
from twin.errors import InputError
from twin.runs import RunDir

app = typer.Typer(help="The velocity estimator: tune it on recorded data.", no_args_is_help=True)


@app.command("tune")
def tune_cmd(
    source: Annotated[
        Path,
        typer.Argument(
            help="A twin run folder, an OptiTrack Motive CSV export, a MAVLink .tlog, or a"
            " plain CSV of time,x,y,z."
        ),
    ],
    config: Annotated[
        Path | None,
        typer.Option("--config", help="estimation.yaml to start from (default: configs/)."),
    ] = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    trials: Annotated[int, typer.Option(min=1, help="Optuna trials.")] = 40,
    storage: Annotated[
        str | None,
        typer.Option(help="Optuna RDB storage URL (default: sqlite:///<run>/optuna.db)."),
    ] = None,
    imu: Annotated[
        bool | None,
        typer.Option(help="Tune the IMU-aided filter (default: when the data has an IMU)."),
    ] = None,
    search_r: Annotated[
        bool,
        typer.Option(
            help="Search R too (recorded data; default: R stays at the config's, the camera's"
            " noise)."
        ),
    ] = False,
    objective: Annotated[
        str,
        typer.Option(
            help="likelihood (NEES and log-determinant against the truth, or the innovations'"
            " likelihood) or rmse (against the truth: accuracy alone)."
        ),
    ] = "likelihood",
    body: Annotated[
        str | None, typer.Option(help="Motive CSV: the rigid body (default: the first).")
    ] = None,
) -> None:
    """Search the motion model and noise (Optuna), report RMSE, lag, NEES/NIS, whiteness,
    outliers and dropouts against central difference, filtered difference and alpha-beta, and
    write the tuned estimation.yaml with a twin.yaml for `twin fly --config`."""
    import yaml

    from twin.config import default_config
    from twin.estimation import sources, tuning
    from twin.onboard.estimator import load_estimation
    from twin.studies import open_storage

    if objective not in tuning_objectives():
        raise InputError(f"--objective: {objective!r}: one of {', '.join(tuning_objectives())}")
    # a bad URL is bad input before any work
    store = open_storage(storage) if storage is not None else None
    est_path = config or default_config("estimation.yaml")
    files = load_estimation(est_path)
    if source.suffix.lower() == ".csv" and body is not None:
        rec = sources.load_motive_csv(source, body=body)
    else:
        rec = sources.load(source)
    use_imu = bool(rec.imu) if imu is None else imu
    if use_imu and not rec.imu:
        raise InputError(f"{source}: --imu: the data has no accelerometer readings")
    if objective == "rmse" and not rec.has_truth:
        raise InputError(f"{source}: --objective rmse: the data has no truth ({rec.kind})")
    run = RunDir.create("estimator-tune", out)
    url = storage or f"sqlite:///{(run.path / 'optuna.db').resolve()}"
    before = files.estimator
    if use_imu and before.imu is None:
        # a mocap-only file: the search starts from the shipped IMU-aided figures
        before = before.model_copy(update={"imu": load_estimation().estimator.imu})
    if before.aiding == "imu" and not rec.imu:
        # the given filter cannot run as configured on data without an accelerometer
        log("the data has no accelerometer: the given filter is compared mocap-only")
        before = before.model_copy(update={"aiding": "none"})
    log(f"tuning on {rec.kind} {source} ({len(rec.frames)} frames, {rec.duration_s:.1f} s), "
        f"{trials} trials, storage {url} ...")  # fmt: skip
    done = [0]

    def progress() -> None:
        done[0] += 1
        if done[0] % 10 == 0 or done[0] == trials:
            log(f"  {done[0]}/{trials} trials")

    best, study = tuning.tune(
        rec,
        before,
        trials=trials,
        seed=seed,
        storage=store or open_storage(url),
        imu=use_imu,
        search_r=search_r,
        objective_kind=objective,
        progress=progress,
    )
    rows, series, ref = tuning.compare(rec, before, best)
    tuned = files.model_copy(update={"estimator": best})
    if rec.mocap is not None:
        tuned = tuned.model_copy(update={"mocap": rec.mocap})
    est_out = run.path / "estimation.yaml"
    est_out.write_text(
        "# Tuned by `twin estimator tune` "
        f"({rec.kind} {source}, {trials} trials, seed {seed}); see summary.json\n"
        + yaml.safe_dump(tuned.model_dump(mode="json"), sort_keys=False)
    )
    twin_yaml = _twin_yaml_for(est_out)
    plots = tuning.plot(series, ref, rec, run.path)
    period_s = _median_period_s(rec)
    latency_s = rec.mocap.latency_s if rec.mocap is not None else 0.0
    summary: dict[str, Any] = {
        "source": str(source),
        "kind": rec.kind,
        "frames": len(rec.frames),
        "duration_s": rec.duration_s,
        "reference": ref.kind,
        "trials": len(study.trials),
        "storage": url,
        "objective": objective,
        "best_value": study.best_value,
        "best_params": study.best_params,
        "aiding": best.aiding,
        "model": best.model,
        "kalata_bound_mps": tuning.kalata_bound_mps(best, period_s, latency_s)
        if best.aiding == "none" and best.model == "constant_velocity"
        else None,
        "table": rows,
        "estimation_yaml": str(est_out),
        "twin_yaml": str(twin_yaml),
        "plots": [str(p) for p in plots],
    }
    text = tuning.table(rows, ref.kind) + (
        f"\n\ntuned: {best.aiding} / {best.model}  {study.best_params}\n"
        f"wrote {est_out} (twin fly --config {twin_yaml})"
    )
    finish(run, summary, json_, text)


def tuning_objectives() -> tuple[str, ...]:
    from twin.estimation.tuning import OBJECTIVES

    return OBJECTIVES


def _median_period_s(rec) -> float:
    import numpy as np

    t = np.array([f.capture_time_us for f in rec.frames])
    return float(np.median(np.diff(t))) / 1e6


def _twin_yaml_for(est_path: Path) -> Path:
    """A twin.yaml beside the tuned estimation.yaml: configs/twin.yaml with the other files
    named by absolute path, so that `twin fly --config` flies the tuned estimator."""
    import yaml

    from twin.config import default_config, read_yaml

    src = default_config("twin.yaml")
    data = read_yaml(src)  # its base merged in: the copy stands alone
    for key, name in data["files"].items():
        if key == "policy":
            continue
        data["files"][key] = str((src.parent / name).resolve())
    data["files"]["estimation"] = est_path.name
    path = est_path.parent / "twin.yaml"
    path.write_text(
        f"# {src} with the tuned estimation.yaml beside this file\n"
        + yaml.safe_dump(data, sort_keys=False)
    )
    return path
