"""``twin fly`` (the main job: a scripted flight of the whole twin) and ``twin bench`` (the
twin's speed against the raw engines)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from twin.cli.common import ConfigOpt, JsonOpt, OutOpt, SeedOpt, ViewConfigOpt, finish, log
from twin.errors import EXIT_CHECK_FAILED
from twin.runs import RunDir


def _setup(config: Path | None, scenario: Path | None):
    from twin.settings import load_setup

    return load_setup(config, scenario=scenario)


def _fmt(v: Any, digits: int = 4) -> str:
    if isinstance(v, float):
        return "-" if not np.isfinite(v) else f"{v:.{digits}f}"
    return str(v)


def _fly_table(s: dict[str, Any]) -> str:
    from twin.flights.estimator_check import consistency_line

    keys = [
        ("speed_mps", "v (m/s)"),
        ("stance_foot_speed_mean_mps", "stance mean"),
        ("stance_foot_speed_p95_mps", "stance p95"),
        ("slip_per_step_m", "slip/step"),
        ("velocity_rmse_mps", "v RMSE"),
        ("tracking_error_m", "track (m)"),
        ("peak_tether_load_n", "peak load (N)"),
        ("airborne_frac", "airborne"),
        ("stride_m", "stride (m)"),
        ("cadence_hz", "cadence (Hz)"),
        ("stride_vs_similarity", "x similarity"),
    ]
    head = (
        f"{'segment':>15} "
        + " ".join(f"{h:>13}" for _, h in keys)
        + f" {'swing mm':>13} {'legs eval':>13}"
    )
    lines = [head]
    for seg in s["segments"]:
        ref = seg.get("legs_eval", {}).get("stance_foot_speed_mean_mps")
        swing = seg["swing_height_m"]
        lines.append(
            f"{seg['name']:>15} "
            + " ".join(f"{_fmt(seg[k]):>13}" for k, _ in keys)
            + f" {_fmt(1000 * swing['median'], 1) + '/' + _fmt(1000 * swing['p10'], 1):>13}"
            + f" {_fmt(ref) if ref is not None else '':>13}"
        )
    est = s["estimator"]
    lines += [
        "",
        f"flight: {s['sim_s']:.1f} s simulated in {s['wall_s']:.1f} s "
        f"(real-time factor {s['realtime_factor']:.1f}); "
        + (
            "completed" if s["completed"] else f"LOST at {s['lost_at_s']:.2f} s: {s['lost_reason']}"
        ),
        f"estimator: forward-velocity RMSE {est['velocity_rmse_mps']:.4f} m/s, "
        f"{est['frames_accepted']} frames used, {est['outliers_rejected']} outliers rejected, "
        f"{est['frames_dropped']} dropped",
        f"peak tether load {s['peak_tether_load_n']:.1f} N (robot weight {s['weight_n']:.2f} N)",
    ]
    if "consistency" in est:
        lines.append(consistency_line(est["consistency"]))
    lines += [f"  [{'ok' if ok else 'FAIL'}] {name}" for name, ok in s["bars"].items()]
    return "\n".join(lines)


def fly_cmd(
    config: ConfigOpt = None,
    scenario: Annotated[
        Path | None,
        typer.Option(help="Scenario YAML (default: the one configs/twin.yaml names)."),
    ] = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    video: Annotated[bool, typer.Option(help="Render flight.mp4 (MuJoCo offscreen).")] = False,
    rerun: Annotated[
        bool, typer.Option(help="Write flight.rrd, a Rerun recording (needs the view extra).")
    ] = False,
    view_config: ViewConfigOpt = None,
    realtime: Annotated[bool, typer.Option(help="Pace the loop to the wall clock.")] = False,
    check: Annotated[bool, typer.Option(help="Exit 1 unless every bar holds.")] = False,
    compare: Annotated[
        bool, typer.Option(help="Also run `twin legs eval` at the segment speeds.")
    ] = True,
) -> None:
    """Fly a scripted scenario with the whole twin in the loop (JSBSim quadrotor, MuJoCo legs,
    tether loads, mocap, Kalman filter, policy) and write the run folder."""
    from tqdm import tqdm

    from twin.flights import plots
    from twin.flights.estimator_check import add_to_summary
    from twin.flights.fly import LOG_COLUMNS, fly, summarise
    from twin.flights.view_config import load_view
    from twin.flights.watch import FlightWatch
    from twin.robot import Robot

    setup = _setup(config, scenario)
    view = load_view(view_config)
    if rerun:  # before any work: without the SDK, one line and no run folder
        from twin.flights.rerun_log import require_rerun

        require_rerun()
    run = RunDir.create("fly", out)
    twin = Robot(setup, seed=seed)
    run.write_config(twin.resolved_config())
    total_s = setup.scenario.duration_s
    log(f"flying '{setup.scenario.name}' ({total_s:g} s) in {run.path} ...")
    bar = tqdm(total=round(total_s, 1), unit="sim s", leave=False, disable=None)
    done = [0.0]

    def progress(t_s: float) -> None:
        bar.update(round(t_s - done[0], 1))
        done[0] = round(t_s, 1)

    watch = FlightWatch(setup, view, run.path, video=video, rerun=rerun)
    with run.series("flight", LOG_COLUMNS) as series:
        try:
            twin, rec = fly(
                setup,
                seed=seed,
                twin=twin,
                on_log_row=series.write,
                on_frame=watch.on_frame if watch.frame_every else None,
                frame_every=watch.frame_every,
                realtime=realtime,
                progress=progress,
            )
            watched = watch.finish(rec)
        finally:
            bar.close()
            watch.close()
    run.write_arrays(
        "physics",
        dt_s=rec.dt_s,
        hip_pos_m=rec.hip_pos_m,
        hip_vel_mps=rec.hip_vel_mps,
        yaw_rad=rec.yaw_rad,
        load_world_n=rec.load_world_n,
        foot_pos_m=rec.foot_pos_m,
        foot_vel_mps=rec.foot_vel_mps,
        contact=rec.contact,
        foot_force_n=rec.foot_force_n,
        thrust_n=rec.thrust_n,
        ref_position_m=rec.ref.position_m,
        segment=rec.ref.segment,
        # the truth and the exact accelerometer, for `twin estimator tune RUN`
        cg_pos_m=rec.cg_pos_m,
        cg_vel_mps=rec.cg_vel_mps,
        cg_quat=rec.cg_quat,
        accel_flu_mps2=rec.accel_flu_mps2,
    )
    if realtime and rec.fell_behind:
        log(f"fell behind the wall clock {rec.fell_behind} times (checked every 0.1 s)")
    if compare:
        log("comparing with `twin legs eval` at the segment speeds ...")
    summary = summarise(setup, twin, rec, seed=seed, compare=compare)
    # the estimator's consistency, RMSE and lag over the flight, and their bars (--check)
    add_to_summary(summary, rec, setup.twin.bars.estimator)
    names = [s.name for s in setup.scenario.segments]
    walking = [
        i for i, s in enumerate(setup.scenario.segments) if s.legs == "policy" and s.speed_mps > 0
    ]
    p = run.path
    summary["plots"] = [
        str(plots.plot_path_and_speed(rec, names, p / "body_path_speed.png")),
        str(plots.plot_velocity_estimate(rec, names, p / "velocity_estimate.png")),
        str(plots.plot_feet(rec, names, walking, p / "feet.png")),
        str(plots.plot_thrust_and_load(rec, names, twin.weight_n(), p / "thrust_load.png")),
    ]
    summary |= watched
    finish(run, summary, json_, _fly_table(summary))
    if check and not all(summary["bars"].values()):
        raise typer.Exit(EXIT_CHECK_FAILED)


def bench_cmd(
    ctx: typer.Context,
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
    seconds: Annotated[float, typer.Option(help="Wall time per measurement.")] = 3.0,
) -> None:
    """The whole twin at 1 kHz against raw JSBSim and raw MuJoCo, in one run (``twin bench``);
    ``twin bench legs`` and ``twin bench aero`` measure the parts."""
    if ctx.invoked_subcommand is not None:
        return
    from twin.errors import InputError
    from twin.flights.bench import bench_twin

    if seconds <= 0:
        raise InputError("--seconds: must be > 0")
    setup = _setup(config, None)
    from twin.robot import Robot

    run = RunDir.create("bench", out)
    twin = Robot(setup, seed=seed)
    run.write_config(twin.resolved_config())
    log(f"measuring, {seconds:g} s per figure ...")
    summary = bench_twin(twin, seconds=seconds)
    lines = []
    for k, v in summary.items():
        if isinstance(v, dict):  # step_us: one line, each piece's us
            v = ", ".join(f"{p} {_fmt(x, 1)}" for p, x in v.items())
        lines.append(f"{k:>24}: {_fmt(v, 3)}")
    finish(run, summary, json_, "\n".join(lines))


def bench_rates_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    json_: JsonOpt = False,
    rate: Annotated[
        float | None,
        typer.Option(help="The autopilot's rate, Hz (default: the config's rates.autopilot_hz)."),
    ] = None,
    seeds: Annotated[str, typer.Option(help="Comma-separated seeds.")] = "0,1,2,3",
) -> None:
    """The robot at ``rates.autopilot_hz`` against the 1 kHz lockstep reference: the scenario
    on each seed, every figure of ``twin legs check`` against its noise (twin/flights/rates.py);
    exit code 1 if the rate moves one beyond it."""
    from twin.errors import InputError
    from twin.flights.rates import compare_rates

    setup = _setup(config, None)
    hz = rate if rate is not None else setup.twin.rates.autopilot_hz
    if hz is None:
        raise InputError(f"{setup.source}: rates.autopilot_hz: not set (lockstep); give --rate")
    try:
        seed_list = [int(s) for s in seeds.split(",") if s.strip()]
    except ValueError:
        raise InputError(f"--seeds: {seeds!r} is not a comma-separated list of integers") from None
    if not seed_list:
        raise InputError("--seeds: no seed given")
    run = RunDir.create("bench-rates", out)
    log(f"flying seeds {seed_list} in lockstep, at half the step and at {hz:g} Hz ...")
    summary = compare_rates(setup, hz, seed_list)
    lines = [f"{'figure':>46}   lockstep  half step  {f'{hz:g} Hz':>9}      noise"]
    for name, f in summary["figures"].items():
        mark = "" if f["within_noise"] else "  MOVED"
        cols = (f["reference_mean"], f["half_step_mean"], f["rate_mean"], f["noise"])
        lines.append(f"{name:>46}" + "".join(f"  {v:9.4g}" for v in cols) + mark)
    lines.append(f"all within noise: {summary['all_within_noise']}")
    finish(run, summary, json_, "\n".join(lines))
    if not summary["all_within_noise"]:
        raise typer.Exit(EXIT_CHECK_FAILED)
