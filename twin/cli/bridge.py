"""``twin bridge``: the onboard loop on the real robot, between live mocap, the autopilot and the
legs' servos (twin/hardware/)."""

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

BRIDGE_COLUMNS = [
    "t_s",
    "mode",
    "why",
    "mocap_age_s",
    "link_age_s",
    "v_forward_est_mps",
    "target_hip_L_rad",
    "target_knee_L_rad",
    "target_hip_R_rad",
    "target_knee_R_rad",
    "sent",
]
_LOG_HZ = 100  # DESIGN.md, Time: log 100 Hz


def _table(s: dict[str, Any]) -> str:
    m, v, sv = s["mocap"], s["vision"], s["servos"]
    modes = ", ".join(f"{k} {t:.1f} s" for k, t in s["mode_s"].items())
    lines = [
        f"bridge: {s['wall_s']:.1f} s ({modes}); headroom {s['headroom']:.1f}x, "
        f"fell behind {s['fell_behind']} times",
        f"mocap: {m['frames']} frames ({m['valid']} valid, {m['rate_hz']:.1f} Hz), "
        f"{m['bad_packets']} bad packets",
        f"vision to the vehicle: {v['sent']} ({v['rate_hz']:.1f} Hz, configured "
        f"{v['configured_hz']:g})",
        f"servos ({sv['protocol']}): {sv['commands']} commands, {sv['faults']} faults"
        + (f" (last: {sv['last_error']})" if sv["last_error"] else ""),
    ]
    if "vehicle" in s:
        got = ", ".join(f"{k} {n}" for k, n in s["vehicle"]["received"].items())
        lines.append(f"vehicle {s['vehicle']['url']}: {got or 'nothing received'}")
    if s["killed"]:
        lines.append("killed: servo output stopped")
    return "\n".join(lines)


def bridge_cmd(
    mocap: Annotated[
        str,
        typer.Option(
            help="natnet://HOST[:COMMAND_PORT][?unicast or ?interface=LOCAL_IP], or a Motive "
            "CSV take (replayed as if live)."
        ),
    ],
    vehicle: Annotated[
        str | None,
        typer.Option(
            help="The autopilot: a pymavlink connection string (udpin:0.0.0.0:14550, "
            "tcp:HOST:5760, /dev/ttyACM0,921600); left out, no vehicle link."
        ),
    ] = None,
    servos: Annotated[
        str | None,
        typer.Option(
            help="ics:DEVICE[,BAUD] (Kondo ICS 3.5 chain) or line:DEVICE[,BAUD] (a relay); "
            "left out, no servo output."
        ),
    ] = None,
    duration: Annotated[
        float | None, typer.Option(help="Stop after this many seconds (default: Ctrl-C).")
    ] = None,
    config: ConfigOpt = None,
    twin_config: Annotated[
        Path | None,
        typer.Option(
            "--twin-config",
            help="The twin's YAML (default: configs/twin_paper.yaml, the paper's shadow loop; "
            "configs/twin.yaml flies the default walker in the measured loop, which needs "
            "--vehicle and ics: servos, and carries the robot's weight share with attitude "
            "setpoints).",
        ),
    ] = None,
    scenario: Annotated[
        Path | None,
        typer.Option(
            help="The walking command of the weight support (default: "
            "configs/scenarios/bridge_walk.yaml: stand, 0.5 m/s, stop)."
        ),
    ] = None,
    signing_key: Annotated[
        Path | None,
        typer.Option(help="A file with the MAVLink 2 signing passphrase (MAVProxy's key)."),
    ] = None,
    rerun: RerunUrlOpt = None,
    view_config: ViewConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
) -> None:
    """Run the robot's onboard loop on hardware: mocap in, external vision to the autopilot,
    the policy's targets to the legs' servos, with failsafes (mocap lost: stand; vehicle link
    lost: hold; SIGUSR1 or MAV_CMD_DO_FLIGHTTERMINATION: servo output stops).  Ctrl-C stops."""
    from twin.hardware import load_hardware
    from twin.hardware.bridge import Bridge
    from twin.hardware.mocap_in import open_mocap
    from twin.hardware.servo_out import ServoOutput
    from twin.hardware.vehicle_in import VehicleLink
    from twin.settings import load_setup

    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration: {duration:g} s must be > 0")
    from legs.env import observation_parts
    from legs.export import NumpyPolicy
    from twin.config import default_config

    hw = load_hardware(config)
    twin_path = twin_config if twin_config is not None else default_config("twin_paper.yaml")
    walk = scenario if scenario is not None else default_config("scenarios/bridge_walk.yaml")
    setup = load_setup(twin_path, scenario=walk)
    policy = NumpyPolicy.load(setup.policy_path)
    measured = setup.twin.policy.joint_angles == "measured"
    if observation_parts(policy.observation)[1] and not measured:
        raise InputError(
            f"{twin_path}: files.policy: {setup.policy_path.name} observes the body state "
            f"({policy.observation!r}): it runs in the measured loop (policy.joint_angles)"
        )
    if measured and vehicle is None:
        raise InputError(
            f"--vehicle: {twin_path} flies the measured loop, whose body state is the "
            "autopilot's (ATTITUDE, the accelerometer): give the autopilot's link"
        )
    if measured and (servos is None or not servos.startswith("ics:")):
        raise InputError(
            f"--servos: {twin_path} flies the measured loop, which reads the joints from the "
            "servos' position replies: give an ics: chain"
        )
    key = None
    if signing_key is not None:
        from twin.flights.sitl import key_from_file

        key = key_from_file(signing_key)
    if rerun is not None:  # before any device: one line, nothing opened
        from twin.flights.rerun_log import live_view

        view = live_view(rerun, view_config)
    est = setup.estimation.mocap
    # every device opened before the run folder: bad input leaves nothing behind
    parts: list[Any] = []
    try:
        source = open_mocap(mocap, hw.mocap, latency_us=est.latency_us)
        parts.append(source)
        link = None
        if vehicle is not None:
            link = VehicleLink(
                vehicle,
                hw.vehicle,
                position_std_m=est.position_noise_std_m,
                angle_std_rad=est.yaw_noise_std_rad,
                key=key,
            )
            parts.append(link)
        out_servos = ServoOutput(servos, hw.servos, setup.legs) if servos else None
        if out_servos is not None:
            parts.append(out_servos)
    except BaseException:
        for p in parts:
            p.close()
        raise
    bridge = Bridge(
        setup, hw, mocap=source, vehicle=link, servos=out_servos, policy=policy, seed=seed
    )
    run = RunDir.create("bridge", out)
    run.write_config(
        {
            "hardware": hw.model_dump(mode="json"),
            "estimation": setup.estimation.model_dump(mode="json"),
            "legs": setup.legs.model_dump(mode="json"),
            "policy_path": str(setup.policy_path),
            "mocap": mocap,
            "vehicle": vehicle,
            "servos": servos,
            "seed": seed,
            "scenario": setup.scenario.model_dump(mode="json") if measured else None,
            "signed": key is not None,
        }
    )
    log(
        f"twin bridge: mocap {mocap}, vehicle {vehicle or '(none)'}, servos {servos or '(none)'}"
        f"; run folder {run.path}; SIGUSR1 (kill -USR1 PID) stops the servo output"
    )
    stop = {"now": False}

    def on_stop(_sig, _frame) -> None:
        stop["now"] = True

    def on_kill(_sig, _frame) -> None:
        bridge.kill()

    old = {
        s: signal.signal(s, h)
        for s, h in ((signal.SIGINT, on_stop), (signal.SIGTERM, on_stop), (signal.SIGUSR1, on_kill))
    }
    live = None
    if rerun is not None:
        from twin.flights.rerun_log import LiveStream, bridge_recording

        live = LiveStream(bridge_recording(rerun, bridge, view.rerun), view.rerun.live_hz)
    log_every_us = 1_000_000 // _LOG_HZ
    state = {"log_us": 0, "status_us": 1_000_000, "mode": None}
    with run.series("bridge", BRIDGE_COLUMNS) as series:

        def on_tick(t) -> None:
            if live is not None:
                live.bridge_tick(bridge, t)
            if t.mode != state["mode"]:
                log(
                    f"  t {t.time_us / 1e6:7.2f} s  legs {t.mode}"
                    + (f" ({t.why})" if t.why else "")
                )
                state["mode"] = t.mode
            if t.time_us >= state["status_us"]:
                state["status_us"] += 1_000_000
                c = bridge.c
                log(
                    f"  t {t.time_us / 1e6:7.1f} s  {t.mode:<6} mocap {c.mocap_valid} valid, "
                    f"vision {c.vision_sent}, servo commands {c.servo_commands} "
                    f"({c.servo_faults} faults), v_fwd {t.v_forward_est_mps:+.2f} m/s"
                )
            if t.time_us >= state["log_us"]:
                state["log_us"] = t.time_us - t.time_us % log_every_us + log_every_us
                series.write(
                    [
                        t.time_us * 1e-6,
                        t.mode,
                        t.why,
                        t.mocap_age_s,
                        t.link_age_s,
                        t.v_forward_est_mps,
                        *t.targets_rad.tolist(),
                        int(t.sent),
                    ]
                )

        def should_stop() -> bool:
            return stop["now"] or bool(getattr(source, "finished", False) and duration is None)

        try:
            figures = bridge.run(duration, should_stop=should_stop, on_tick=on_tick)
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            bridge.close()
            if live is not None:
                live.close()
    summary = {
        "mocap_source": mocap,
        "vehicle_url": vehicle,
        "servo_spec": servos,
        "seed": seed,
        **figures,
    }
    if live is not None:  # the loop's busy time, from its headroom over the ticks it ran
        busy_s = figures["loop_s"] / figures["headroom"] if figures["headroom"] else 0.0
        summary["rerun"] = live.summary(rerun, busy_s)
    finish(run, summary, json_, _table(summary))


def _bench_table(s: dict[str, Any]) -> str:
    lines = [f"the chain: twin sitl <-> twin bridge <-> ICS chain and Motive, seed {s['seed']}"]
    for f in s["flights"]:
        w, st, lat, v = f["walk"], f["stop"], f["latency_ms"], f["vehicle"]
        lines += [
            f"{f['personality']} ({v['mode']}, {v['attitude_targets']} attitude setpoints, "
            f"hover thrust {v['hover_thrust']:.3f}):",
            f"  walk {w['window_s']:.1f} s steady at {w['speed_mps']:.3f} m/s: both feet off "
            f"{w['both_feet_off_frac']:.3f} (bar {s['bars']['both_feet_off_frac']:g}), stance "
            f"median {w['stance_foot_speed_median_mps']:.4f} m/s (bar "
            f"{s['bars']['stance_foot_speed_median_mps']:g})",
            f"  stop: both feet down {st['both_feet_down_frac']:.2f} of its last "
            f"{st['window_s']:.1f} s",
            f"  latency, mocap frame to servo command: p50 {lat['p50']:.1f} / p95 "
            f"{lat['p95']:.1f} / max {lat['max']:.1f} ms on the chain's clock (budget "
            f"{lat['budget']:.0f}); the bridge's computing p50 {lat['compute_p50']:.2f} / p95 "
            f"{lat['compute_p95']:.2f} / max {lat['compute_max']:.2f} ms",
        ]
    lines.append("all bars held" if s["passed"] else "a bar failed: " + ", ".join(s["failed"]))
    return "\n".join(lines)


def bench_cmd(
    personality: Annotated[
        str, typer.Option(help="arducopter, px4 or both (the chain flown once for each).")
    ] = "both",
    scenario: Annotated[
        Path | None,
        typer.Option(help="The walking command (default: configs/scenarios/bridge_walk.yaml)."),
    ] = None,
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = 0,
    json_: JsonOpt = False,
) -> None:
    """The whole real-hardware chain without hardware (``twin.flights.hil``): the built-in
    vehicle, the bridge carrying the default walker with attitude setpoints, the robot's servos
    on an ICS pty and a Motive server on loopback, in lockstep.  Prints the walk's figures from
    the vehicle's truth and the loop's latency; exit 1 if a bar fails."""
    from twin.flights.hil import Chain
    from twin.hardware import load_hardware

    names = {"both": ["arducopter", "px4"], "arducopter": ["arducopter"], "px4": ["px4"]}
    if personality not in names:
        raise InputError(f"--personality: {personality!r}: arducopter, px4 or both")
    hw = load_hardware(config)
    if hw.support is None:
        raise InputError(f"{config}: support: the chain needs the bridge's weight support")
    if hw.chain_bars is None:
        raise InputError(f"{config}: chain_bars: the bench's bars are missing")
    run = RunDir.create("bench-bridge", out)
    flights = []
    for name in names[personality]:
        log(f"twin bench bridge: {name} ...")
        chain = Chain(name, seed=seed, scenario=scenario, hardware=hw)
        try:
            flights.append(chain.fly())
        finally:
            chain.close()
    bars = hw.chain_bars.model_dump()
    failed = []
    for f in flights:
        p, w = f["personality"], f["walk"]
        if not w.get("both_feet_off_frac", 1.0) <= bars["both_feet_off_frac"]:
            failed.append(f"{p} both feet off")
        if not w.get("stance_foot_speed_median_mps", 1.0) <= bars["stance_foot_speed_median_mps"]:
            failed.append(f"{p} stance median")
        if not f["stop"]["both_feet_down_frac"] >= bars["stop_both_feet_down_frac"]:
            failed.append(f"{p} stop")
        if not f["latency_ms"]["max"] <= f["latency_ms"]["budget"]:
            failed.append(f"{p} latency")
    summary = {"seed": seed, "bars": bars, "flights": flights, "passed": not failed}
    summary["failed"] = failed
    finish(run, summary, json_, _bench_table(summary))
    if failed:
        raise typer.Exit(1)
