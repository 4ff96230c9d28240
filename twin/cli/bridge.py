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
            help="The twin's YAML (default: configs/twin_paper.yaml: the bridge runs the "
            "paper's shadow loop, which a policy that observes the body cannot run in).",
        ),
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
    setup = load_setup(twin_path)
    policy = NumpyPolicy.load(setup.policy_path)
    if observation_parts(policy.observation)[1]:
        # on hardware the onboard loop drives the policy's own model (paper III.B): it has no
        # joint readback or body state for a policy trained on the coupled body
        raise InputError(
            f"{twin_path}: files.policy: {setup.policy_path.name} observes the body state "
            f"({policy.observation!r}), which the bridge's shadow loop does not give; "
            "--twin-config configs/twin_paper.yaml flies the paper-trained walker"
        )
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
            )
            parts.append(link)
        out_servos = ServoOutput(servos, hw.servos, setup.legs) if servos else None
        if out_servos is not None:
            parts.append(out_servos)
    except BaseException:
        for p in parts:
            p.close()
        raise
    bridge = Bridge(setup, hw, mocap=source, vehicle=link, servos=out_servos, policy=policy)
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
