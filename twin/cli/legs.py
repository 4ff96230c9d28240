"""``twin legs train|eval`` and ``twin bench legs``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from twin.cli.common import ConfigOpt, JsonOpt, OutOpt, SeedOpt, ViewConfigOpt, finish, log
from twin.config import default_config, load, read_yaml, validate
from twin.errors import EXIT_CHECK_FAILED, InputError
from twin.runs import RunDir

SHIPPED_POLICY = Path(__file__).resolve().parents[2] / "legs" / "policies" / "walker.npz"

app = typer.Typer(help="The legs: train and evaluate the walking policy.", no_args_is_help=True)


def _config(path: Path | None):
    from legs.config import LegsConfig

    return load(path or default_config("legs.yaml"), LegsConfig)


def _numbers(opt: str, text: str, ok, want: str) -> list[float]:
    """A comma-separated list of finite numbers each ``ok``, or one line of bad input that
    asks for ``want``."""
    try:
        values = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise InputError(f"{opt}: {text!r} is not a comma-separated list of numbers") from None
    if not values or not all(math.isfinite(v) and ok(v) for v in values):
        raise InputError(f"{opt}: {text!r}: give one or more {want}")
    return values


def _parse_speeds(text: str | None, default: list[float]) -> list[float]:
    if text is None:
        return list(default)
    return _numbers("--speeds", text, lambda v: v > 0, "speeds > 0 m/s")


@app.command("train")
def train_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    timesteps: Annotated[
        int | None, typer.Option(help="Samples (default: train.total_timesteps).")
    ] = None,
    n_envs: Annotated[
        int | None, typer.Option(help="Parallel envs (default: train.n_envs).")
    ] = None,
    vec_env: Annotated[
        str | None, typer.Option(help="dummy, subproc or batched (default: train.vec_env).")
    ] = None,
    observation: Annotated[str | None, typer.Option(help="paper or extended.")] = None,
    resume: Annotated[
        Path | None, typer.Option(help="Continue from a checkpoint or model .zip.")
    ] = None,
    fine_tune: Annotated[
        Path | None,
        typer.Option(help="Start from a trained SB3 model (e.g. legs/policies/walker_sb3.zip)."),
    ] = None,
    env: Annotated[
        str,
        typer.Option(
            help="paper (PseudoLocomotion-v0, --config legs.yaml) or coupled "
            "(PseudoLocomotionCoupled-v0, --config train_coupled.yaml)."
        ),
    ] = "paper",
    pipeline: Annotated[
        Path | None,
        typer.Option(
            help="A pipeline file (configs/pipeline_walking.yaml): its stages in order into one "
            "run folder; the same command with that --out resumes it."
        ),
    ] = None,
    dry_run: Annotated[
        bool, typer.Option(help="With --pipeline: check the file, print its stages, train none.")
    ] = False,
    from_changed: Annotated[
        bool,
        typer.Option(
            help="With --pipeline and the --out of a run whose file has changed since: keep its "
            "stages before the first changed one, move the rest into superseded/ and train "
            "them again."
        ),
    ] = False,
) -> None:
    """Train the leg policy with PPO (paper Table I); logs, checkpoints, learning curve."""
    from legs.train import plot_learning_curve, train

    if pipeline is not None:
        from twin.cli.pipeline import machine_settings, train_pipeline

        given = {"--config": config, "--timesteps": timesteps, "--observation": observation,
                 "--resume": resume, "--fine-tune": fine_tune}  # fmt: skip
        given = [k for k, v in given.items() if v is not None] + ["--env"] * (env != "paper")
        if given:
            raise InputError(f"--pipeline: {given[0]}: the stages' settings are the file's")
        train_pipeline(
            pipeline, out, seed, json_, dry_run, machine_settings(n_envs, vec_env), from_changed
        )
        return
    if dry_run:
        raise InputError("--dry-run: only with --pipeline")
    if from_changed:
        raise InputError("--from-changed: only with --pipeline")
    if env not in ("paper", "coupled"):
        raise InputError(f"--env: {env!r}: must be paper or coupled")
    if resume is not None and fine_tune is not None:
        raise InputError("--resume and --fine-tune: give one of them")
    upd = {
        k: v
        for k, v in {"n_envs": n_envs, "vec_env": vec_env, "observation": observation}.items()
        if v is not None
    }
    if env == "coupled":
        _train_coupled(config, out, seed, json_, timesteps, upd, resume, fine_tune)
        return
    cfg = _config(config)
    if upd:
        from legs.config import TrainConfig
        from twin.config import validate

        merged = cfg.train.model_dump() | upd
        cfg = cfg.model_copy(update={"train": validate(merged, TrainConfig, "command line")})
    if timesteps is not None and timesteps < 1:
        raise InputError("--timesteps: must be >= 1")
    if resume is not None:
        from legs.train import load_for_resume

        if not resume.is_file():
            raise InputError(f"--resume: {resume}: no such file")
        try:
            load_for_resume(resume, cfg)
        except ValueError as exc:
            raise InputError(f"--resume: {resume}: {exc}") from None
    if fine_tune is not None:
        _check_start(fine_tune, "--fine-tune", cfg, None)
    run = RunDir.create("legs-train", out)
    run.write_config(cfg.model_dump())
    log(f"training in {run.path} ...")
    summary = train(
        cfg, run.path, seed=seed, total_timesteps=timesteps, resume=resume, fine_tune=fine_tune
    )
    from legs.train import theoretical_max_return

    png = plot_learning_curve(
        run.path / "learning_curve.csv",
        run.path / "learning_curve.png",
        theoretical_max_return(cfg),
    )
    summary["learning_curve_png"] = str(png)
    table = "\n".join(f"{k:>22}: {v}" for k, v in summary.items())
    finish(run, summary, json_, table)


def _check_start(path: Path, flag: str, cfg, observation_space) -> None:
    """Bad input unless ``path`` is a PPO model that takes the env's observations (or, to
    fine-tune, their first values)."""
    from legs.train import load_for_resume

    if not path.is_file():
        raise InputError(f"{flag}: {path}: no such file")
    try:
        widen = flag == "--fine-tune"
        load_for_resume(path, cfg, observation_space, "the env's observation", widen=widen)
    except ValueError as exc:
        raise InputError(f"{flag}: {path}: {exc}") from None


def _train_coupled(config, out, seed, json_, timesteps, upd, resume, fine_tune) -> None:
    """``twin legs train --env coupled``: the same machinery on PseudoLocomotionCoupled-v0."""
    from legs.train import plot_learning_curve, theoretical_max_return, train
    from twin.envs.training import load_training

    tr = load_training(config, upd)
    cfg = tr.legs
    if timesteps is not None and timesteps < 1:
        raise InputError("--timesteps: must be >= 1")
    make_env = tr.make_env_factory(seed)
    if resume is not None or fine_tune is not None:
        probe = make_env()
        for path, flag in ((resume, "--resume"), (fine_tune, "--fine-tune")):
            if path is not None:
                _check_start(path, flag, cfg, probe.observation_space)
    run = RunDir.create("legs-train-coupled", out)
    run.write_config(
        {
            "coupled": tr.coupled.model_dump(),
            "legs": cfg.model_dump(),
            "twin": tr.setup.twin.model_dump(),
            "source": str(tr.source),
        }
    )
    log(f"training on the coupled plant in {run.path} ...")
    summary = train(
        cfg,
        run.path,
        seed=seed,
        total_timesteps=timesteps,
        resume=resume,
        fine_tune=fine_tune,
        **tr.train_args(seed),
    )
    png = plot_learning_curve(
        run.path / "learning_curve.csv",
        run.path / "learning_curve.png",
        theoretical_max_return(cfg),
        cfg.train.reward_sampling,
    )
    summary["env"] = "coupled"
    summary["learning_curve_png"] = str(png)
    table = "\n".join(f"{k:>22}: {v}" for k, v in summary.items())
    finish(run, summary, json_, table)


@app.command("eval")
def eval_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    policy: Annotated[
        Path | None,
        typer.Option(
            help="policy.npz (default: the shipped one); with --env coupled, 'reference' for "
            "the scripted reference gait."
        ),
    ] = None,
    speeds: Annotated[
        str | None, typer.Option(help="Comma-separated m/s, e.g. 0.5,0.75,1.0.")
    ] = None,
    episodes: Annotated[
        int | None, typer.Option(help="Algorithm-2 episodes for the return.")
    ] = None,
    check: Annotated[bool, typer.Option(help="Exit 1 unless the eval.bars hold.")] = False,
    env: Annotated[
        str,
        typer.Option(
            help="paper (--config legs.yaml) or coupled (the twin's plant, --config "
            "train_coupled.yaml; no randomisation)."
        ),
    ] = "paper",
    rerun: Annotated[
        bool,
        typer.Option(
            help="Write eval_<speed>mps.rrd, a Rerun recording of each walk (the paper's env; "
            "needs the view extra)."
        ),
    ] = False,
    view_config: ViewConfigOpt = None,
) -> None:
    """Evaluate a policy at constant speeds (paper Fig. 5) and on Algorithm-2 episodes."""
    from legs.evaluate import SERIES_COLUMNS, check_bars, evaluate, series_rows
    from legs.export import NumpyPolicy
    from legs.plots import plot_foot_speed, plot_foot_trajectories

    if env not in ("paper", "coupled"):
        raise InputError(f"--env: {env!r}: must be paper or coupled")
    if rerun:  # before any work: one line, no run folder
        from twin.flights.rerun_log import require_rerun
        from twin.flights.view_config import load_view

        if env != "paper":
            raise InputError("--rerun: the paper's env only (the coupled robot: twin fly --rerun)")
        view = load_view(view_config)
        require_rerun()
    path = policy or SHIPPED_POLICY
    if env == "coupled" and str(policy) == "reference":
        _eval_coupled(config, out, seed, json_, None, path, speeds, episodes)
        return
    if not path.is_file():
        raise InputError(f"--policy: {path}: no such file")
    try:
        pol = NumpyPolicy.load(path)
    except Exception as exc:  # a wrong or damaged file: say which, not a traceback
        raise InputError(f"--policy: {path}: not a policy export ({exc})") from None
    if env == "coupled":
        _eval_coupled(config, out, seed, json_, pol, path, speeds, episodes)
        return
    cfg = _config(config)
    from legs.env import check_policy_clock

    try:
        check_policy_clock(pol.meta, cfg)
    except ValueError as exc:
        raise InputError(f"--policy: {path}: {exc}") from None
    speed_list = _parse_speeds(speeds, cfg.eval.speeds_mps)
    n_ep = episodes if episodes is not None else cfg.eval.episodes
    if n_ep < 1:
        raise InputError("--episodes: must be >= 1")
    for v in speed_list:
        ramp_m = v**2 / (2 * cfg.eval.ramp_accel_mps2)
        if ramp_m > cfg.eval.window_m[0]:
            raise InputError(
                f"--speeds: {v} m/s needs {ramp_m:.1f} m to reach, more than the "
                f"window start {cfg.eval.window_m[0]} m (eval.ramp_accel_mps2)"
            )
    run = RunDir.create("legs-eval", out)
    run.write_config(cfg.model_dump() | {"policy": str(path)})
    from tqdm import tqdm

    with tqdm(total=len(speed_list) + 1, desc="eval", unit="part", leave=False) as bar:

        def progress(done: str) -> None:
            bar.set_postfix_str(done)
            bar.update(1)

        def write_series(rec) -> None:
            with run.series(f"feet_{rec.speed_mps:g}mps", SERIES_COLUMNS) as ts:
                for row in series_rows(rec):
                    ts.write(row)

        recordings = None
        if rerun:
            from twin.flights.watch import EvalRecordings

            recordings = EvalRecordings(run.path, view.rerun)
        try:
            summary, recs = evaluate(
                pol,
                cfg,
                speeds_mps=speed_list,
                episodes=n_ep,
                seed=seed,
                on_progress=progress,
                on_recording=write_series,
                on_step=recordings.hook if recordings is not None else lambda _v: None,
            )
        finally:
            if recordings is not None:
                recordings.close()
    if recordings is not None:
        summary["rerun"] = [str(p) for p in recordings.paths]
    summary["policy"] = str(path)
    summary["policy_meta"] = pol.meta
    summary["pass"] = check_bars(summary, cfg)
    plots = [
        plot_foot_trajectories(recs, run.path / "foot_trajectories.png"),
        plot_foot_speed(recs, run.path / "foot_speed.png"),
    ]
    summary["plots"] = [str(p) for p in plots]
    finish(run, summary, json_, _eval_table(summary))
    if not json_:
        print("plots: " + ", ".join(summary["plots"]))
    if check and not all(summary["pass"].values()):
        raise typer.Exit(EXIT_CHECK_FAILED)


def _eval_coupled(config, out, seed, json_, pol, path, speeds, episodes) -> None:
    """``twin legs eval --env coupled``: the policy on the coupled plant (twin/envs/evaluate.py)."""
    from twin.envs.evaluate import evaluate_coupled
    from twin.envs.training import load_training

    tr = load_training(config)
    cfg = tr.legs
    if pol is None:  # --policy reference: the scripted gait (twin/envs/reference.py)
        from twin.envs.reference import ReferenceGait

        if tr.coupled.reference_gait is None:
            raise InputError(f"{tr.source}: reference_gait: missing (--policy reference)")
        pol = ReferenceGait(cfg, tr.coupled.reference_gait)
    speed_list = _parse_speeds(speeds, cfg.eval.speeds_mps)
    n_ep = episodes if episodes is not None else cfg.eval.episodes
    if n_ep < 1:
        raise InputError("--episodes: must be >= 1")
    run = RunDir.create("legs-eval-coupled", out)
    run.write_config({"coupled": tr.coupled.model_dump(), "policy": str(path)})
    from tqdm import tqdm

    with tqdm(total=len(speed_list) + 1, desc="eval", unit="part", leave=False) as bar:

        def progress(done: str) -> None:
            bar.set_postfix_str(done)
            bar.update(1)

        try:
            summary = evaluate_coupled(
                pol, tr, speeds_mps=speed_list, episodes=n_ep, seed=seed, on_progress=progress
            )
        except ValueError as exc:  # a policy whose observation the env cannot give
            raise InputError(f"--policy: {path}: {exc}") from None
    summary["policy"] = str(path)
    summary["policy_meta"] = pol.meta
    lines = [
        f"return over {n_ep} Algorithm-2 episodes on the coupled plant: "
        f"{summary['return_mean']:.1f} +- {summary['return_std']:.1f} "
        f"({summary['return_pct']:.1f} % of {summary['theoretical_max_return']:g})",
        f"{'speed':>6} {'median':>7} {'mid':>7} {'mean':>7} {'off':>5} {'stride':>7} "
        f"{'x sim':>5} {'cad.':>5} {'swing mm':>11} "
        f"{'pitch':>6} {'hip p95':>7} {'v rmse':>7} {'fell':>6}",
    ]
    for r in summary["speeds"]:
        if "duration_s" not in r:
            lines.append(f"{r['speed_mps']:>6.2f} fell at x = {r['fell_at_x_m']} m")
            continue
        lines.append(
            f"{r['speed_mps']:>6.2f} {r['stance_foot_speed_median_mps']:>7.4f} "
            f"{r['midstance_foot_speed_mean_mps']:>7.4f} {r['stance_foot_speed_mean_mps']:>7.4f} "
            f"{r['both_feet_off_frac']:>5.2f} {r['stride_m']:>7.3f} {_gait_cols(r)} "
            f"{r['airframe_pitch_deg']['max_abs']:>6.1f} {r['hip_height_error_m']['p95']:>7.3f} "
            f"{r['velocity_rmse_mps']:>7.3f} {str(r['fell_at_x_m']):>6}"
        )
    finish(run, summary, json_, "\n".join(lines))


def _swing(r: dict) -> str:
    """The swing height's median / 10th percentile, mm."""
    h = r["swing_height_m"]
    return f"{1000 * h['median']:.1f}/{1000 * h['p10']:.1f}"


def _gait_cols(r: dict) -> str:
    """Stride against dynamic similarity, cadence, swing height: a row's gait columns."""
    return f"{r['stride_vs_similarity']:>5.2f} {r['cadence_hz']:>5.2f} {_swing(r):>11}"


def _eval_table(s: dict) -> str:
    lines = [
        f"return over {s['episodes']} Algorithm-2 episodes: {s['return_mean']:.1f} "
        f"+- {s['return_std']:.1f} ({s['return_pct']:.1f} % of {s['theoretical_max_return']:g})",
        f"{'speed':>6} {'mean':>7} {'median':>7} {'p95':>7} {'mid':>7} {'slip':>7} "
        f"{'stride':>7} {'cad.':>6} {'duty':>5} {'air':>5} {'x sim':>5} {'swing':>11}",
        f"{'m/s':>6} {'m/s':>7} {'m/s':>7} {'m/s':>7} {'m/s':>7} {'mm':>7} {'m':>7} "
        f"{'Hz':>6} {'':>5} {'':>5} {'':>5} {'mm med/p10':>11}",
    ]
    for r in s["speeds"]:
        lines.append(
            f"{r['speed_mps']:>6.2f} {r['stance_foot_speed_mean_mps']:>7.4f} "
            f"{r['stance_foot_speed_median_mps']:>7.4f} {r['stance_foot_speed_p95_mps']:>7.4f} "
            f"{r['midstance_foot_speed_mean_mps']:>7.4f} {1000 * r['slip_per_step_m']:>7.1f} "
            f"{r['stride_m']:>7.3f} {r['cadence_hz']:>6.2f} {r['duty_factor']:>5.2f} "
            f"{r['airborne_frac']:>5.2f} {r['stride_vs_similarity']:>5.2f} {_swing(r):>11}"
        )

    def band(b: dict) -> str:
        lo_hi = b["speeds_mps"]
        return "stopped" if lo_hi == "stopped" else f"{lo_hi[0]:g}-{lo_hi[1]:g} m/s"

    lost = [
        f"{band(b)} {b['lost_pct']:.1f} ({100 * b['steps_frac']:.0f} % of the steps)"
        for b in s.get("return_lost_by_speed", [])
    ]
    if lost:
        lines.append("return lost, points of the maximum: " + ", ".join(lost))
    stops = s.get("stops")
    if stops:
        lines.append(
            "feet at the stops (both down / one down): "
            + ", ".join(
                f"{part} steps {f['both_feet_down_frac']:.2f} / {f['one_foot_down_frac']:.2f}"
                f" of {f['steps']}"
                for part, f in stops.items()
            )
        )
    failed = [k for k, ok in s["pass"].items() if not ok]
    lines.append("bars: all hold" if not failed else "bars failing: " + ", ".join(failed))
    return "\n".join(lines)


def _parse_list(opt: str, text: str, *, low: float, high: float) -> list[float]:
    """A comma-separated list of numbers in [low, high], or one line of bad input."""
    return _numbers(opt, text, lambda v: low <= v <= high, f"numbers in [{low:g}, {high:g}]")


@app.command("tradeoff")
def tradeoff_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    policy: Annotated[
        Path | None,
        typer.Option(help="policy.npz (default: the paper's walker, legs/policies/walker.npz)."),
    ] = None,
    scales: Annotated[
        str, typer.Option(help="Comma-separated scales of its servo targets about the zero pose.")
    ] = "0.25,0.5,0.75,1",
    shares: Annotated[
        str,
        typer.Option(
            help="Comma-separated shares of the weight the vehicle carries walking, "
            "'schedule' among them for the twin's own (autopilot.weight_support)."
        ),
    ] = "schedule",
    speeds: Annotated[str, typer.Option(help="Comma-separated m/s.")] = "0.5,1.0",
) -> None:
    """What a natural gait costs the coupled body: a walker's servo targets scaled about the
    zero posture (stride and swing scaled together), flown at constant speeds for each walking
    share; each row the gait's figures beside the airframe's peak pitch and the heading's error
    (twin/envs/tradeoff.py; --config: a coupled training config, default train_walking.yaml)."""
    from legs.export import NumpyPolicy
    from twin.envs.tradeoff import table, tradeoff
    from twin.envs.training import load_training

    scale_list = _parse_list("--scales", scales, low=0.0, high=2.0)
    items = [x.strip() for x in shares.split(",")]
    numbers = ",".join(x for x in items if x != "schedule")
    share_list: list[float | None] = [None] * ("schedule" in items)
    if numbers or not share_list:
        share_list += _parse_list("--shares", numbers, low=0.0, high=1.0)
    speed_list = _parse_speeds(speeds, [])
    path = policy or SHIPPED_POLICY
    if not path.is_file():
        raise InputError(f"--policy: {path}: no such file")
    pol = NumpyPolicy.load(path)
    tr = load_training(config or default_config("train_walking.yaml"))
    run = RunDir.create("legs-tradeoff", out)
    run.write_config({"coupled": tr.coupled.model_dump(), "policy": str(path)})
    from tqdm import tqdm

    n = len(scale_list) * len(share_list) * len(speed_list)
    with tqdm(total=n, desc="tradeoff", unit="flight", leave=False) as bar:
        try:
            rows = tradeoff(
                pol, tr, scales=scale_list, shares=share_list, speeds=speed_list, seed=seed,
                progress=lambda: bar.update(1),
            )  # fmt: skip
        except ValueError as exc:  # a policy whose observation the env cannot give
            raise InputError(f"--policy: {path}: {exc}") from None
    summary = {"policy": str(path), "config": str(tr.source), "seed": seed, "rows": rows}
    finish(run, summary, json_, table(rows))


@app.command("export")
def export_cmd(
    model: Annotated[Path, typer.Option(help="An SB3 model or checkpoint .zip.")],
    out: Annotated[Path, typer.Option("--out", help="The policy .npz to write.")],
    force: Annotated[bool, typer.Option(help="Overwrite --out if it exists.")] = False,
    observation: Annotated[
        str | None,
        typer.Option(
            help="paper or extended, with +body, +clock or both (extended+body+clock; default: "
            "the config's train.observation)."
        ),
    ] = None,
    config: ConfigOpt = None,
    json_: JsonOpt = False,
) -> None:
    """Export a trained model to plain NumPy weights (no PyTorch needed to run it)."""
    from stable_baselines3 import PPO

    from legs.export import from_sb3

    cfg = _config(config)
    if not model.is_file():
        raise InputError(f"--model: {model}: no such file")
    if out.exists() and not force:
        raise InputError(f"--out: {out}: exists (use --force to overwrite)")
    from legs.env import OBSERVATIONS, observation_parts

    obs = observation or cfg.train.observation
    if obs not in OBSERVATIONS:
        raise InputError(f"--observation: {obs!r}: must be one of {', '.join(OBSERVATIONS)}")
    try:
        sb3 = PPO.load(model, device="cpu")
    except Exception as exc:
        raise InputError(f"--model: {model}: not an SB3 PPO model ({exc})") from None
    n_obs = sb3.observation_space.shape[0]
    from legs.env import PseudoLocomotionEnv

    expected = PseudoLocomotionEnv(config=cfg, observation=obs).observation_space.shape[0]
    if n_obs != expected:
        raise InputError(f"--observation: {obs} has {expected} values, the model takes {n_obs}")
    meta = {"observation": obs, "samples": int(sb3.num_timesteps), "source": str(model)}
    if observation_parts(obs)[2]:
        # the clock it was trained on, which the loops that run it check theirs against: the
        # one its training run recorded, else the config's
        meta["gait_clock"] = _trained_clock(model, cfg.env.gait_clock.meta(), config)
    from_sb3(sb3, meta).save(out)
    finish(None, {"policy": str(out)} | meta, json_, f"policy written to {out}")


def _trained_clock(model: Path, clock: dict, config: Path | None) -> dict:
    """The gait clock a ``twin legs train`` run recorded in its ``config.yaml`` (beside the
    model, or above its checkpoints' folder), else ``clock`` (the legs config's).  A clock given
    by ``--config`` that is not the run's is bad input: the export would mislabel the policy."""
    from legs.train import CHECKPOINTS_DIR

    run = model.parent.parent if model.parent.name == CHECKPOINTS_DIR else model.parent
    run_config = run / "config.yaml"
    if not run_config.is_file():
        return clock
    data = read_yaml(run_config)
    recorded = (data.get("legs", data).get("env") or {}).get("gait_clock")
    if recorded is None:
        return clock
    from legs.config import GaitClockConfig

    # (a run's config from before the clock's cadence was a setting names none: fixed)
    recorded = validate(recorded, GaitClockConfig, f"{run_config}: legs.env.gait_clock").meta()
    if config is not None and recorded != clock:
        raise InputError(
            f"--config: {config}: env.gait_clock {clock} is not the clock {model}'s run trained "
            f"on ({run_config}: {recorded})"
        )
    return recorded


def bench_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    seconds: Annotated[float, typer.Option(help="Wall time per measurement.")] = 3.0,
) -> None:
    """Env and PPO steps per second against raw MuJoCo on the same model, in one run."""
    from legs.bench import bench_legs

    cfg = _config(config)
    if seconds <= 0:
        raise InputError("--seconds: must be > 0")
    run = RunDir.create("bench-legs", out)
    run.write_config(cfg.model_dump())
    summary = bench_legs(cfg, seconds=seconds, seed=seed)
    table = "\n".join(f"{k:>24}: {v}" for k, v in summary.items())
    finish(run, summary, json_, table)


def _rounded(v):
    """A bench figure (or a table of them) to three decimals."""
    if isinstance(v, dict):
        return {k: _rounded(x) for k, x in v.items()}
    return round(v, 3) if isinstance(v, float) else v


def bench_train_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    seconds: Annotated[float, typer.Option(help="Wall time per env measurement.")] = 5.0,
    n_steps: Annotated[
        int | None, typer.Option(help="PPO steps per env per rollout (default: train.n_steps).")
    ] = None,
    n_envs: Annotated[int | None, typer.Option(help="PPO's envs (default: train.n_envs).")] = None,
    vec_env: Annotated[
        str | None, typer.Option(help="dummy, subproc or batched (default: train.vec_env).")
    ] = None,
    batch_sizes: Annotated[
        str, typer.Option(help="The batched env's robots measured, comma-separated.")
    ] = "1,4,16,64",
) -> None:
    """The coupled env's steps/s and PPO's samples/s on it, alone and batched, with the paper
    env's as the baseline, in one run (--config: default train_walking.yaml, the recipe the
    default walker trains on, on the default robot)."""
    from twin.config import default_config
    from twin.envs.training import load_training
    from twin.flights.bench import bench_train

    if seconds <= 0:
        raise InputError("--seconds: must be > 0")
    try:
        sizes = tuple(int(v) for v in batch_sizes.split(","))
    except ValueError:
        sizes = ()
    if not sizes or min(sizes) < 1:
        raise InputError(f"--batch-sizes: {batch_sizes!r}: whole numbers >= 1, comma-separated")
    opts = {"n_steps": n_steps, "n_envs": n_envs, "vec_env": vec_env}
    path = config if config is not None else default_config("train_walking.yaml")
    tr = load_training(path, {k: v for k, v in opts.items() if v is not None})
    run = RunDir.create("bench-train", out)
    run.write_config({"coupled": tr.coupled.model_dump(), "legs": tr.legs.model_dump()})
    log(f"measuring, {seconds:g} s per env and one PPO rollout each ...")
    summary = bench_train(tr, seconds=seconds, seed=seed, sizes=sizes)
    summary = {k: _rounded(v) for k, v in summary.items()}
    table = "\n".join(f"{k:>32}: {v}" for k, v in summary.items())
    finish(run, summary, json_, table)


def _check_runs(flights: dict, lines: list[str]) -> None:
    """One scenario's flights in the check's table: a row per loop, seed and barred segment,
    the end and the estimator's line per flight."""
    from twin.flights.estimator_check import consistency_line

    for loop, runs in flights.items():
        if isinstance(runs, str):
            lines.append(f"{loop:>8}  {runs}")
            continue
        for r in runs:
            if not r["completed"]:
                lines.append(
                    f"{loop:>8} {r['seed']:>4}  LOST at {r['lost_at_s']:.2f} s: {r['lost_reason']}"
                )
            for name, g in r["segments"].items():
                g = {k: float("nan") if v is None else v for k, v in g.items()}
                lines.append(
                    f"{loop:>8} {r['seed']:>4} {name:>15} "
                    f"{g['stance_foot_speed_median_mps']:7.3f} "
                    f"{g['midstance_foot_speed_mean_mps']:7.3f} "
                    f"{g['stance_foot_speed_mean_mps']:7.3f} {g['airborne_frac']:5.2f} "
                    f"{g['duty_left']:4.2f}/{g['duty_right']:4.2f} {g['stride_m']:6.3f} "
                    f"{g['stride_vs_similarity']:5.2f} {g['cadence_hz']:5.2f} "
                    f"{1000 * g['swing_height_median_m']:5.1f}/"
                    f"{1000 * g['swing_height_p10_m']:<5.1f}"
                    f"{g['touchdown_ahead_m']:+5.3f}/{g['liftoff_ahead_m']:+5.3f} "
                    f"{g['airframe_pitch_max_abs_deg']:6.1f} "
                    f"{g['hip_height_error_p95_m']:7.3f} {g['velocity_rmse_mps']:7.4f}"
                )
            lines.append(
                f"{loop:>8} {r['seed']:>4} {'end':>15} peak load "
                f"{r['peak_tether_load_weights']:.2f} weights, both feet down "
                f"{r['stop_both_feet_down_frac']:.2f} of the last second"
            )
            if r.get("estimator"):
                est = consistency_line(r["estimator"])
                lines.append(f"{loop:>8} {r['seed']:>4} {'':>15} {est}")


# what each group of bars holds, for the table
_GROUP_TITLES = {
    "walking": "walking (the default scenario, bars.walking; the paper env)",
    "range": "range (the range scenario, bars.range, on bars.walking's figures)",
    "gait": "gait (both scenarios, bars.gait)",
}


def _check_table(s: dict) -> str:
    """The default and the range scenario's flights (:func:`_check_runs`), the paper env's
    return, and the bars by group, a failing bar once with the seeds it fails on."""
    import re

    from twin.flights.walk_check import group_of

    head = (
        f"{'loop':>8} {'seed':>4} {'segment':>15} {'median':>7} {'mid':>7} {'mean':>7} "
        f"{'off':>5} {'L/R on':>9} {'stride':>6} {'x sim':>5} {'cad.':>5} {'swing mm':>11}"
        f"{'land/lift':>11} {'pitch':>6} {'hip p95':>7} {'v RMSE':>7}"
    )
    lines = ["default scenario:", head]
    _check_runs(s["flights"], lines)
    rng = s.get("range", "not flown")
    if isinstance(rng, str):
        lines.append(f"range scenario: {rng}")
    else:
        lines += [f"range scenario ({rng['scenario']}):", head]
        _check_runs(rng["flights"], lines)
    est = s.get("estimator")
    if est:
        from twin.onboard.consistency import inside

        where = {True: "inside", False: "OUTSIDE"}
        lines.append(
            f"estimator over the {est['flights']} measured flights (reported; each flight's "
            f"bars at {100 * est['each_probability']:.2f} %): NEES {est['nees_mean']:.3f} "
            f"{where[inside(est['nees_mean'], est['nees_interval'])]} "
            f"[{est['nees_interval'][0]:.3f}, {est['nees_interval'][1]:.3f}], NIS "
            f"{est['nis_mean']:.3f} {where[inside(est['nis_mean'], est['nis_interval'])]} "
            f"[{est['nis_interval'][0]:.3f}, {est['nis_interval'][1]:.3f}] "
            f"({100 * est['interval_probability']:g} %)"
        )
    lines.append(f"paper env: {s['paper_env']['return_pct']:.1f} % of the maximum return")
    for group, g in s["groups"].items():
        title = _GROUP_TITLES[group]
        failed = [k for k, ok in s["bars"].items() if not ok and group_of(k) == group]
        if not failed:
            lines.append(f"bars, {title}: all {g['bars']} hold")
            continue
        # a bar that fails on several seeds, once, with the seeds
        seeds: dict[str, list[str]] = {}
        for k in failed:
            m = re.match(r"(?:(range|gait) )?(?:(\w+) )?seed (\d+): (.*)", k)
            bar, where = (f"{m[2] + ': ' if m[2] else ''}{m[4]}", m[3]) if m else (k, "")
            seeds.setdefault(bar, []).append(where)
        lines.append(f"bars, {title}: {len(failed)} of {g['bars']} failing:")
        for bar, on in seeds.items():
            which = f" (seed{'s' if len(on) > 1 else ''} {', '.join(on)})" if on[0] else ""
            lines.append(f"  {bar}{which}")
    failing = sum(not ok for ok in s["bars"].values())
    total = len(s["bars"])
    lines.append(
        f"bars: all {total} hold" if not failing else f"bars: {failing} of {total} failing"
    )
    return "\n".join(lines)


@app.command("check")
def check_cmd(
    config: ConfigOpt = None,
    scenario: Annotated[
        Path | None,
        typer.Option(help="Scenario YAML (default: the one the twin config names)."),
    ] = None,
    out: OutOpt = None,
    json_: JsonOpt = False,
    policy: Annotated[
        Path | None, typer.Option(help="policy.npz (default: the one the twin config names).")
    ] = None,
    seeds: Annotated[
        str | None, typer.Option(help="Comma-separated seeds (default: bars.walking.seeds).")
    ] = None,
    held_out: Annotated[
        bool, typer.Option(help="Fly the held-out seeds (bars.walking.held_out_seeds).")
    ] = False,
    range_: Annotated[
        bool,
        typer.Option(
            "--range/--no-range", help="Fly the range scenario too (bars.range, bars.gait)."
        ),
    ] = True,
    episodes: Annotated[
        int | None, typer.Option(help="Algorithm-2 episodes in the paper env (default: eval's).")
    ] = None,
) -> None:
    """A walking policy's acceptance in the twin's own flight (--config twin.yaml): the
    scenario and the range scenario flown on each seed in the measured loop (and the shadow
    loop, reported), the paper env's return; the bars in groups: walking (bars.walking), range
    (bars.range), gait (bars.gait); exit code 1 if a bar fails."""
    import dataclasses

    from legs.export import NumpyPolicy
    from twin.flights.walk_check import check_policy, range_setup, with_seeds
    from twin.settings import load_setup

    if held_out and seeds is not None:
        raise InputError("--held-out: give it or --seeds, not both")
    setup = load_setup(config, scenario=scenario)
    if range_:
        range_setup(setup)  # bad input before any work
    if held_out:
        setup = with_seeds(setup, setup.twin.bars.walking.held_out_seeds)
    if policy is not None:
        if not policy.is_file():
            raise InputError(f"--policy: {policy}: no such file")
        setup = dataclasses.replace(setup, policy_path=policy.resolve())
    try:
        pol = NumpyPolicy.load(setup.policy_path)
    except Exception as exc:  # a wrong or damaged file: say which, not a traceback
        raise InputError(f"policy: {setup.policy_path}: not a policy export ({exc})") from None
    if seeds is not None:
        try:
            seed_list = [int(s) for s in seeds.split(",") if s.strip()]
        except ValueError:
            msg = f"--seeds: {seeds!r}: not a comma-separated list of integers"
            raise InputError(msg) from None
        if not seed_list:
            raise InputError(f"--seeds: {seeds!r}: give one or more seeds")
        setup = with_seeds(setup, seed_list)
    n_ep = episodes if episodes is not None else setup.legs.eval.episodes
    if n_ep < 1:
        raise InputError("--episodes: must be >= 1")
    run = RunDir.create("legs-check", out)
    run.write_config({"twin": setup.twin.model_dump(), "policy": str(setup.policy_path)})
    log(f"checking {setup.policy_path} in the twin's flight, in {run.path} ...")
    summary = check_policy(
        setup,
        pol.observation,
        episodes=n_ep,
        write_json=run.write_json,
        on_progress=log,
        with_range=range_,
    )
    finish(run, summary, json_, _check_table(summary))
    if not summary["all"]:
        raise typer.Exit(EXIT_CHECK_FAILED)


@app.command("compare")
def compare_cmd(
    checks: Annotated[
        list[Path],
        typer.Argument(help="twin legs check folders (or their summary.json), one per walker."),
    ],
    names: Annotated[
        str | None,
        typer.Option(help="Comma-separated column names (default: each check's folder name)."),
    ] = None,
    json_: JsonOpt = False,
) -> None:
    """Walkers side by side from their twin legs check folders: the bars held by group, the
    paper env's return, and per scenario and segment the figures over the seeds (min-max):
    both feet off, pitch, stance foot, stride per similarity, steps/s, swing height."""
    from twin.flights.compare import compare, load_check, markdown

    summaries = [load_check(p) for p in checks]
    if names is None:
        # a pipeline's check is its run folder's check/: name it by the run
        cols = [(p.parent if p.name in ("check", "summary.json") else p).name for p in checks]
    else:
        cols = [n.strip() for n in names.split(",")]
        if len(cols) != len(checks) or not all(cols):
            raise InputError(
                f"--names: {names!r}: give one name for each of the {len(checks)} checks"
            )
    if len(set(cols)) != len(cols):
        raise InputError(f"columns {cols}: two checks of one name (give --names)")
    table = compare(dict(zip(cols, summaries, strict=True)))
    finish(None, table, json_, markdown(table))
