"""``twin sitl``: the twin as a MAVLink vehicle that ground stations and offboard APIs fly."""

from __future__ import annotations

import math
import signal
from pathlib import Path
from typing import Annotated, Any

import typer

from twin.cli.common import (
    ConfigOpt,
    JsonOpt,
    OutOpt,
    RerunUrlOpt,
    SeedOpt,
    ViewConfigOpt,
    finish,
    log,
)
from twin.errors import InputError
from twin.runs import RunDir

# the vehicle's state, the last columns of both logs (twin.flights.sitl and .ardupilot rows)
VEHICLE_COLUMNS = [
    "n_m", "e_m", "d_m", "vn_mps", "ve_mps", "vd_mps", "roll_rad", "pitch_rad", "yaw_rad",
    "hip_z_m", "foot_L_contact", "foot_R_contact", "v_forward_est_mps", "battery_v",
]  # fmt: skip
SITL_COLUMNS = [
    "t_s", "armed", "mode", "landed_state", "stand", "ground",
    "ref_n_m", "ref_e_m", "ref_d_m", "ref_vn_mps", "ref_ve_mps", "ref_vd_mps",
    *VEHICLE_COLUMNS,
]  # fmt: skip


def _table(s: dict[str, Any]) -> str:
    lat = s["setpoint_latency_us"]
    lines = [
        f"sitl ({s['personality']}): {s['sim_s']:.1f} s flown in {s['wall_s']:.1f} s "
        f"(real-time factor {s['realtime_factor']:.2f}, headroom {s['headroom']:.1f}x, "
        f"fell behind {s['fell_behind']} times)",
        f"messages: {sum(s['messages_sent'].values())} sent, {s['messages_received']} received, "
        f"{s['bad_frames']} bad, {s['wrong_target']} for another system, "
        f"{s['rejected_unsigned']} unsigned rejected",
        f"setpoints: {lat['n']}, read-to-use latency p50 {lat['p50']:.0f} us, p95 "
        f"{lat['p95']:.0f} us (links read every {lat['poll_period_us']:.0f} us)",
        f"walking {s['walking_s']:.1f} s, in the air {s['airborne_s']:.1f} s; "
        f"end: mode {s['mode']}, {'armed' if s['armed'] else 'disarmed'}",
    ]
    return "\n".join(lines)


def sitl_cmd(
    config: ConfigOpt = None,
    twin_config: Annotated[
        Path | None,
        typer.Option("--twin-config", help="The twin's YAML (default: configs/twin.yaml)."),
    ] = None,
    mavlink: Annotated[
        list[str] | None,
        typer.Option(
            "--mavlink",
            help="A pymavlink connection string (repeatable; default: the config's, "
            "udpout:127.0.0.1:14550 and udpout:127.0.0.1:14540).",
        ),
    ] = None,
    personality: Annotated[
        str | None, typer.Option(help="arducopter or px4 (default: the config's).")
    ] = None,
    signing_key: Annotated[
        Path | None,
        typer.Option(help="A file with the MAVLink 2 signing passphrase (MAVProxy's key)."),
    ] = None,
    duration: Annotated[
        float | None, typer.Option(help="Stop after this many simulated seconds (default: Ctrl-C).")
    ] = None,
    realtime: Annotated[
        bool, typer.Option(help="Pace to the wall clock (off: as fast as it runs).")
    ] = True,
    speedup: Annotated[
        float, typer.Option(help="Paced this many times faster than the wall clock.")
    ] = 1.0,
    physics_for: Annotated[
        str | None,
        typer.Option(
            "--physics-for",
            help="ardupilot: be ArduPilot SITL's physics (its JSON interface, "
            "sim_vehicle.py -f JSON) instead of a MAVLink vehicle; --config is then "
            "configs/ardupilot.yaml.",
        ),
    ] = None,
    json_port: Annotated[
        int | None,
        typer.Option(
            "--json-port", help="With --physics-for: the UDP port to listen on (default 9002)."
        ),
    ] = None,
    json_host: Annotated[
        str | None,
        typer.Option(
            "--json-host",
            help="With --physics-for: the address to listen on (default 0.0.0.0, every one).",
        ),
    ] = None,
    rerun: RerunUrlOpt = None,
    view_config: ViewConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
) -> None:
    """Serve the twin as MAVLink vehicle sysid 1 (ArduCopter or PX4 personality), paced to the
    wall clock, the legs walking whenever it moves at ride height; stop with Ctrl-C.  With
    --physics-for ardupilot, ArduPilot's SITL flies the twin as its physics instead."""
    if physics_for is not None:
        if physics_for != "ardupilot":
            raise InputError(f"--physics-for: {physics_for!r} is not ardupilot")
        given = {
            "--mavlink": bool(mavlink),
            "--personality": personality is not None,
            "--signing-key": signing_key is not None,
            "--speedup": speedup != 1.0,
            "--no-realtime": not realtime,  # lockstep: ArduPilot paces it
            "--rerun": rerun is not None,
        }
        for name, on in given.items():
            if on:
                raise InputError(
                    f"{name}: not used with --physics-for ardupilot (ArduPilot is the "
                    "vehicle: its MAVLink, its modes, its --speedup)"
                )
        _physics_for_ardupilot(
            config, twin_config, json_host, json_port, duration, out, seed, json_
        )
        return
    if json_port is not None or json_host is not None:
        raise InputError("--json-port/--json-host: only with --physics-for ardupilot")
    from twin.flights.sitl import Sitl, load_sitl
    from twin.flights.sitl import signing_key as load_key
    from twin.robot import Robot
    from twin.settings import load_setup

    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration: {duration:g} s must be > 0")
    if not (math.isfinite(speedup) and speedup > 0):
        raise InputError(f"--speedup: {speedup:g} must be > 0")
    cfg_path = config
    cfg = load_sitl(cfg_path)
    if personality is not None:
        if personality not in ("arducopter", "px4"):
            raise InputError(f"--personality: {personality!r} is not arducopter or px4")
        cfg = cfg.model_copy(update={"personality": personality})
    if mavlink:
        cfg = cfg.model_copy(update={"links": cfg.links.model_copy(update={"urls": mavlink})})
    from twin.config import default_config

    key = load_key(cfg, Path(cfg_path) if cfg_path else default_config("sitl.yaml"), signing_key)
    setup = load_setup(twin_config)
    live = None
    if rerun is not None:  # before any work: one line, no run folder
        from twin.flights.rerun_log import live_view

        view = live_view(rerun, view_config)
    run = RunDir.create("sitl", out)
    twin = Robot(setup, seed=seed)
    if rerun is not None:
        from twin.flights.rerun_log import LiveStream, RobotRecording

        rec = RobotRecording.live(rerun, twin.plant.model, view.rerun, weight_n=twin.weight_n())
        live = LiveStream(rec, view.rerun.live_hz)
    try:
        sitl = Sitl(twin, cfg, tlog=run.path / "flight.tlog", key=key, log=log)
    except ValueError as exc:  # a connection string pymavlink cannot open
        raise InputError(f"--mavlink: {exc}") from None
    run.write_config({"twin": twin.resolved_config(), "sitl": cfg.model_dump(mode="json")})
    log(
        f"twin sitl: vehicle {cfg.links.system_id}/{cfg.links.component_id} ({cfg.personality}"
        f"{', signed' if key else ''}) on {', '.join(cfg.links.urls)}; run folder {run.path}"
    )
    log_every = setup.ticks(setup.twin.rates.log_hz, "rates.log_hz")
    status_every = setup.ticks(0.1, "status every 10 s")
    counts = {"walking": 0, "airborne": 0}
    stop = {"now": False}

    def on_signal(_sig, _frame) -> None:
        stop["now"] = True

    old = signal.signal(signal.SIGINT, on_signal)
    old_term = signal.signal(signal.SIGTERM, on_signal)
    with run.series("sitl", SITL_COLUMNS) as series:

        def on_step(s: Sitl, target) -> None:
            tw, v = s.twin, s.vehicle
            if live is not None:
                live.robot(tw)
            g = v.guidance
            if not target.stand:
                counts["walking"] += 1
            elif not target.ground:
                counts["airborne"] += 1
            k = s.steps
            if k % status_every == 0 and k:
                st = tw.state
                log(
                    f"  t {tw.time_us / 1e6:7.1f} s  {v.mode:<12} "
                    f"{'armed' if v.armed else 'disarmed':<8} hip {st.hip_position_m[2]:.3f} m"
                )
            if k % log_every:
                return
            st, tel = tw.state, s.tel
            contacts = st.foot_contacts
            series.write(
                [tw.time_us * 1e-6, int(v.armed), v.mode, g.landed_state.name,
                 int(target.stand), int(target.ground),
                 *target.position_ned_m, *target.velocity_ned_mps,
                 *tel.position_ned_m, *tel.velocity_ned_mps, *tel.euler_rad,
                 float(st.hip_position_m[2]), int(contacts[0]), int(contacts[1]),
                 tel.v_forward_est_mps, tel.battery_v]
            )  # fmt: skip

        try:
            figures = sitl.run(
                duration,
                realtime=realtime,
                speedup=speedup,
                should_stop=lambda: stop["now"],
                on_step=on_step,
            )
        finally:
            signal.signal(signal.SIGINT, old)
            signal.signal(signal.SIGTERM, old_term)
            sitl.close()
            if live is not None:
                live.close()
    dt = twin.dt_s
    summary = {
        "personality": cfg.personality,
        "links": cfg.links.urls,
        "signed": key is not None,
        "seed": seed,
        **figures,
        "walking_s": counts["walking"] * dt,
        "airborne_s": counts["airborne"] * dt,
        "tlog": str(run.path / "flight.tlog"),
    }
    if live is not None:
        summary["rerun"] = live.summary(rerun, sitl.busy_s)
    finish(run, summary, json_, _table(summary))


AP_COLUMNS = [
    "t_s", "frame_count", "motor1_pwm_us", "motor2_pwm_us", "motor3_pwm_us", "motor4_pwm_us",
    "duty0", "duty1", "duty2", "duty3", "held", "stand",
    *VEHICLE_COLUMNS,
]  # fmt: skip


def _ap_table(s: dict[str, Any]) -> str:
    bad = s["bad_packets"]
    return "\n".join(
        [
            f"ardupilot physics: {s['sim_s']:.2f} s stepped in {s['wall_s']:.1f} s "
            f"(real-time factor {s['realtime_factor']:.2f} since the first packet), frame "
            f"rate {s['frame_rate_hz']} Hz, peer {s['peer']}",
            f"packets: {s['packets']} answered ({s['packets_16ch']} of 16, "
            f"{s['packets_32ch']} of 32 channels), {s['frames']} frames stepped, "
            f"{s['repeated_frames']} repeated, {s['lost_frames']} lost, {s['restarts']} "
            f"restarts; bad: {bad['short']} short, {bad['bad_magic']} bad magic, "
            f"{bad['bad_length']} too long",
            f"walking {s['walking_s']:.1f} s, off the rig {s['off_rig_s']:.1f} s, highest CG "
            f"{s['max_height_m']:.2f} m",
        ]
    )


def _physics_for_ardupilot(
    config: Path | None,
    twin_config: Path | None,
    host: str | None,
    port: int | None,
    duration: float | None,
    out: Path | None,
    seed: int,
    json_: bool,
) -> None:
    """``twin sitl --physics-for ardupilot``: twin/flights/ardupilot.py on ArduPilot's JSON
    interface, lockstep; the run folder gets ``ardupilot.csv`` as it goes."""
    from aero.readings import Readings
    from bridge.ardupilot_json import JsonPhysicsServer
    from twin.flights.ardupilot import ArduPilotPhysics, load_ardupilot, param_file, serve
    from twin.robot import Robot
    from twin.settings import load_setup, with_autopilot_rate

    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration: {duration:g} s must be > 0")
    if port is not None and not 0 <= port <= 65535:
        raise InputError(f"--json-port: {port} is not a UDP port (0-65535)")
    cfg, source = load_ardupilot(config)
    parm = param_file(cfg, source)
    listen = cfg.listen.model_copy(
        update={k: v for k, v in (("host", host), ("port", port)) if v is not None}
    )
    cfg = cfg.model_copy(update={"listen": listen})
    # ArduPilot's loop is the autopilot and its frames the ticks: the engines in lockstep
    setup = with_autopilot_rate(load_setup(twin_config), None)
    frame: dict[str, Any] = {"count": -1, "pwm": (0, 0, 0, 0)}
    built: dict[str, ArduPilotPhysics] = {}

    channels = [m.channel - 1 for m in sorted(cfg.motors.frame, key=lambda m: m.motor)]

    def step(pkt):
        state = built["physics"].step(pkt)  # checks the channels are in the packet
        frame["count"], frame["pwm"] = pkt.frame_count, [pkt.pwm_us[c] for c in channels]
        return state

    # the port first: one in use is bad input before the twin is built
    try:
        server = JsonPhysicsServer(
            listen.host, listen.port, step=step, reset=lambda: built["physics"].reset()
        )
    except OSError as exc:
        raise InputError(
            f"--json-port: cannot listen on udp {listen.host}:{listen.port}: {exc.strerror or exc}"
        ) from None
    try:
        twin = Robot(setup, seed=seed)
        physics = built["physics"] = ArduPilotPhysics(twin, cfg, source)
        run = RunDir.create("sitl-ardupilot", out)
    except BaseException:
        server.close()
        raise
    run.write_config({"twin": twin.resolved_config(), "ardupilot": cfg.model_dump(mode="json")})
    host_, port_ = server.address
    log(
        f"twin sitl --physics-for ardupilot: waiting for ArduPilot's servo packets on udp "
        f"{host_}:{port_}; start it with\n  sim_vehicle.py -v ArduCopter -f JSON "
        f"--add-param-file={parm} --console --map\nrun folder {run.path}"
    )
    log_every = setup.ticks(setup.twin.rates.log_hz, "rates.log_hz")
    status_every = setup.ticks(0.1, "status every 10 s")
    stop = {"now": False, "logged": 0, "status": 0, "connected": False}

    def on_signal(_sig, _frame) -> None:
        stop["now"] = True

    old = signal.signal(signal.SIGINT, on_signal)
    old_term = signal.signal(signal.SIGTERM, on_signal)
    with run.series("ardupilot", AP_COLUMNS) as series:
        plant = twin.plant

        def on_poll() -> None:
            if server.peer is not None and not stop["connected"]:
                stop["connected"] = True
                log(f"  ArduPilot at {server.peer[0]}:{server.peer[1]}")
            k = physics.physics_steps
            if k // status_every > stop["status"]:
                stop["status"] = k // status_every
                r = Readings(plant.readings())
                log(
                    f"  t {k * twin.dt_s:7.1f} s  height {r.height_m:.2f} m  "
                    f"{'on the rig' if physics.held else 'free'}  "
                    f"{'standing' if physics.stand else 'walking'}"
                )
            if k // log_every > stop["logged"] and twin.state is not None:
                stop["logged"] = k // log_every
                r, st = Readings(plant.readings()), twin.state
                series.write(
                    [twin.time_us * 1e-6, frame["count"], *frame["pwm"], *twin.duties,
                     int(physics.held), int(physics.stand), *r.position_ned_m,
                     *r.velocity_ned_mps, *r.euler_rad, float(st.hip_position_m[2]),
                     int(st.foot_contacts[0]), int(st.foot_contacts[1]), twin.v_forward_est,
                     r.battery_v]
                )  # fmt: skip

        try:
            figures = serve(
                physics,
                server,
                duration_s=duration,
                poll_s=cfg.poll_s,
                should_stop=lambda: stop["now"],
                on_poll=on_poll,
            )
        finally:
            signal.signal(signal.SIGINT, old)
            signal.signal(signal.SIGTERM, old_term)
            server.close()
    summary = {
        "physics_for": "ardupilot",
        "listen": f"{host_}:{port_}",
        "param_file": str(parm),
        "seed": seed,
        **figures,
    }
    finish(run, summary, json_, _ap_table(summary))


def bench_cmd(
    walk_s: Annotated[float, typer.Option("--walk-s", help="Seconds of walking measured.")] = 10.0,
    garbage: Annotated[
        int, typer.Option(help="Bad frames a second at the vehicle while it walks.")
    ] = 0,
    rerun: RerunUrlOpt = None,
    view_config: ViewConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
) -> None:
    """The MAVLink vehicle walking, flown by a ground station on loopback in real time: the
    telemetry rates received, the setpoint-to-autopilot latency, the real-time headroom; with
    --rerun, the live stream's share of the loop's time."""
    from twin.flights.sitl_bench import bench_sitl

    if not (math.isfinite(walk_s) and walk_s > 0):
        raise InputError(f"--walk-s: {walk_s:g} must be > 0")
    if garbage < 0:
        raise InputError(f"--garbage: {garbage} must be >= 0")
    view = None
    if rerun is not None:  # before any work: one line, no run folder
        from twin.flights.rerun_log import live_view

        view = live_view(rerun, view_config)
    run = RunDir.create("bench-sitl", out)
    s = bench_sitl(walk_s, garbage_per_s=garbage, seed=seed, log=log, rerun=rerun, view=view)
    lat = s["setpoint_latency_us"]
    table = "\n".join(
        [f"walking {s['walk_s']:.1f} s (legs walking {s['walking_frac']:.0%} of it), "
         f"{garbage} bad frames/s"]
        + [f"  {k:<20} {hz:6.1f} Hz received (configured {s['configured_hz'][k]:g})"
           for k, hz in s["received_hz"].items()]
        + [f"setpoint send -> autopilot: p50 {lat['p50']:.0f} us, p95 {lat['p95']:.0f} us, "
           f"max {lat['max']:.0f} us ({lat['used']} of {lat['sent']} used)",
           f"real-time headroom {s['headroom']:.1f}x, fell behind {s['fell_behind']} times"]
        + ([f"rerun live stream at {s['rerun']['rate_hz']:g} Hz: {s['rerun']['frames']} frames, "
            f"{s['rerun']['cost_frac']:.1%} of the loop's time"] if "rerun" in s else [])
    )  # fmt: skip
    finish(run, s, json_, table)


def bench_ardupilot_cmd(
    frames: Annotated[int, typer.Option(help="Frames served (at 1000 Hz: 1 ms each).")] = 5000,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
) -> None:
    """ArduPilot's JSON interface served on loopback to a lockstep client that flies the twin:
    the server's time per frame against the physics' alone, in the same run."""
    from twin.flights.ardupilot_bench import bench_ardupilot

    if frames < 2:
        raise InputError(f"--frames: {frames} must be >= 2")
    run = RunDir.create("bench-ardupilot", out)
    s = bench_ardupilot(frames, seed=seed, log=log)
    table = "\n".join(
        [
            f"{s['frames']} frames at {s['frame_rate_hz']} Hz ({s['sim_s']:.1f} s simulated, "
            f"climbed {s['climbed_m']:.2f} m, {'off' if s['off_rig'] else 'on'} the rig)",
            f"  physics alone     {s['physics_us_per_frame']:7.1f} us a frame",
            f"  served (UDP+JSON) {s['served_us_per_frame']:7.1f} us a frame (p95 "
            f"{s['served_p95_us']:.1f}), {s['protocol_ratio']:.2f}x the physics",
            f"  headroom at {s['frame_rate_hz']} Hz: {s['headroom_at_frame_rate']:.1f}x; the "
            f"whole loop with its client {s['loop_frames_per_s']:.0f} frames/s",
        ]
    )
    finish(run, s, json_, table)
