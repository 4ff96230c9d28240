"""``twin aero check`` (the drone engineer's checks of issue 3) and ``twin bench aero``."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from twin.cli.common import ConfigOpt, JsonOpt, OutOpt, finish, log
from twin.cli.common import ConfigSeedOpt as SeedOpt
from twin.config import default_config, load, validate
from twin.errors import EXIT_CHECK_FAILED
from twin.runs import RunDir, jsonable

app = typer.Typer(help="The quadrotor: model and controller checks.", no_args_is_help=True)


def _config(path: Path | None, seed: int | None):
    """The validated config; ``seed`` (when given) replaces vehicle.seed and is validated
    through the same model, so a bad one is a one-line input error (exit 2)."""
    from aero.config import AeroFile

    path = path or default_config("aero.yaml")
    cfg = load(path, AeroFile)
    if seed is None:
        return cfg
    data = cfg.model_dump()
    data["vehicle"]["seed"] = seed
    return validate(data, AeroFile, f"{path} with --seed {seed}")


def _le(x: float | None, bar: float) -> bool:
    return x is not None and x <= bar


@app.command("check")
def check_cmd(
    config: ConfigOpt = None, out: OutOpt = None, seed: SeedOpt = None, json_: JsonOpt = False
) -> None:
    """Hover, thrust-to-weight, attitude/velocity/load steps, forward flight and a side gust on
    the JSBSim quadrotor with the default gains (issue 3); top speed at the tilt limit, climb
    and descent at the published limits, thrust in descent, the motor time constant and a table
    against the published figures (issue 12); exit code 1 if a pass bar fails."""
    from tqdm import tqdm

    from aero import checks as C

    cfg = _config(config, seed)
    v, ch = cfg.vehicle, cfg.check
    pub = ch.published
    run = RunDir.create("aero-check", out)
    run.write_config(cfg.model_dump())
    steps = [
        "hover",
        "thrust_to_weight",
        "attitude_step",
        "velocity_step",
        "load_step",
        "forward_flight",
        "gust",
        "top_speed",
        "vertical_speed",
        "descent_thrust",
        "motor_time_constant",
    ]
    res: dict[str, Any] = {}
    series: dict[str, Any] = {}
    for name in tqdm(steps, desc="aero check", unit="check", leave=False):
        if name == "hover":
            res["hover"] = [C.hover(v, m) for m in C.hover_masses(v)]
        elif name == "thrust_to_weight":
            tw = C.thrust_to_weight(v)
            res["thrust_to_weight"] = tw["thrust_to_weight"]
            res["thrust_to_weight_detail"] = tw
        elif name == "attitude_step":
            res["attitude_step"], series["attitude_step"] = C.attitude_step(v, ch.attitude_step_deg)
        elif name == "velocity_step":
            res["velocity_step"], series["velocity_step"] = C.velocity_step(v, ch.velocity_step_mps)
        elif name == "load_step":
            res["load_step"], series["load_step"] = C.load_step(v, ch.load_step_n)
        elif name == "forward_flight":
            res["forward_flight"], series["forward_flight"] = C.forward_flight(
                v, ch.forward_speeds_mps
            )
        elif name == "gust":
            res["gust"], series["gust"] = C.gust(v, ch)
        elif name == "top_speed":
            res["top_speed"], series["top_speed"] = C.top_speed(v)
        elif name == "vertical_speed":
            res["vertical_speed"] = C.vertical_speed(v, pub.climb_mps, pub.descent_mps)
        elif name == "descent_thrust":
            res["descent_thrust"] = C.descent_thrust(v, pub.descent_mps, pub.climb_mps)
        elif name == "motor_time_constant":
            res["motor_time_constant"] = C.motor_time_constant(v)
    res["top_speed_mps"] = res["top_speed"]["top_speed_mps"]
    res["published"] = C.published_table(
        pub,
        res["hover"][0]["mass_kg"],
        res["top_speed"],
        res["vertical_speed"],
        res["hover"][0],
        res["thrust_to_weight_detail"]["max_thrust_per_rotor_n"],
        res["motor_time_constant"],
    )
    res = jsonable(res)  # JSON has no infinity: a figure that never settled is null
    bars = {
        **{
            f"hover_thrust_{h['mass_kg']:g}kg": abs(
                h["thrust_per_rotor_n"] / h["weight_per_rotor_n"] - 1
            )
            <= C.BAR_HOVER_THRUST_TOL
            for h in res["hover"]
        },
        "thrust_to_weight": C.BAR_TW_MIN <= res["thrust_to_weight"] <= C.BAR_TW_MAX,
        "attitude_rise": _le(res["attitude_step"]["rise_time_s"], C.BAR_ATT_RISE_S),
        "attitude_overshoot": _le(res["attitude_step"]["overshoot_pct"], C.BAR_ATT_OVERSHOOT_PCT),
        "velocity_settling": _le(res["velocity_step"]["settling_time_s"], C.BAR_VEL_SETTLE_S),
        "load_peak": _le(res["load_step"]["peak_height_error_m"], C.BAR_LOAD_PEAK_M),
        "load_steady": _le(res["load_step"]["steady_height_error_m"], C.BAR_LOAD_STEADY_M),
        # issue 12: against the published figures
        "top_speed": abs(res["top_speed_mps"] / pub.top_speed_mps - 1) <= C.BAR_TOP_SPEED_TOL,
        **{
            name: abs(res["vertical_speed"][name]["speed_mps"] / lim - 1)
            <= C.BAR_VERTICAL_SPEED_TOL
            for name, lim in (("climb", pub.climb_mps), ("descent", pub.descent_mps))
        },
        # a descending rotor gains thrust, with either propagation, and the two agree
        "descent_thrust": all(
            res["descent_thrust"][m]["descent_thrust_ratio"] > 1.0 for m in ("jsbsim", "host")
        )
        and math.isclose(
            res["descent_thrust"]["jsbsim"]["descent_thrust_ratio"],
            res["descent_thrust"]["host"]["descent_thrust_ratio"],
            rel_tol=1e-3,
        ),
    }
    bars["all"] = all(bars.values())
    summary = {
        "command": "aero check",
        "seed": v.seed,
        "physics_rate_hz": v.physics_rate_hz,
        **res,
        "pass": bars,
    }
    _write_series(run, series)
    pngs = _plots(run.path, series)
    summary["plots"] = [p.name for p in pngs]
    finish(run, summary, json_, _check_table(summary))
    if not bars["all"]:
        raise typer.Exit(EXIT_CHECK_FAILED)


def _write_series(run: RunDir, series: dict[str, Any]) -> None:
    flat = {k: s for k, s in series.items() if k != "forward_flight"}
    flat |= {f"forward_flight_{k}mps": s for k, s in series.get("forward_flight", {}).items()}
    for name, s in flat.items():
        cols = list(s)
        with run.series(name, cols) as w:
            for row in zip(*(s[c] for c in cols), strict=True):
                w.write([float(x) for x in row])


def _plots(folder: Path, series: dict[str, Any]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = []

    def save(fig: Any, name: str) -> None:
        p = folder / f"{name}.png"
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)

    if "attitude_step" in series:
        s = series["attitude_step"]
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(s["t"], np.degrees(s["roll_sp"]), "k--", label="setpoint")
        ax.plot(s["t"], np.degrees(s["roll"]), label="roll")
        ax.set(xlabel="time (s)", ylabel="roll (deg)", title="attitude step")
        ax.legend()
        save(fig, "attitude_step")

    def speed_and_pitch(name: str, title: str) -> None:
        s = series[name]
        fig, ax = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
        ax[0].plot(s["t"], s["vn"])
        ax[0].set(ylabel="north speed (m/s)", title=title)
        ax[1].plot(s["t"], np.degrees(s["pitch"]))
        ax[1].set(xlabel="time (s)", ylabel="pitch (deg)")
        save(fig, name)

    if "velocity_step" in series:
        speed_and_pitch("velocity_step", "velocity step 0 -> 1 -> 0 m/s")
    if "load_step" in series:
        s = series["load_step"]
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(s["t"], -(np.asarray(s["down"]) - s["down"][0]) * 100)
        ax.set(xlabel="time (s)", ylabel="height error (cm)", title="5 N load on, then off")
        save(fig, "load_step")
    if "forward_flight" in series:
        fig, ax = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
        for v, s in series["forward_flight"].items():
            t = np.asarray(s["t"]) - s["t"][0]
            ax[0].plot(t, np.degrees(s["pitch"]), label=f"{v} m/s")
            ax[1].plot(t, (np.asarray(s["down"]) - s["down"][0]) * -100)
            ax[2].plot(t, s["power_w"])
        ax[0].set(ylabel="pitch (deg)", title="forward flight")
        ax[0].legend()
        ax[1].set(ylabel="height error (cm)")
        ax[2].set(xlabel="time (s)", ylabel="battery power (W)")
        save(fig, "forward_flight")
    if "gust" in series:
        s = series["gust"]
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(s["t"], np.asarray(s["east"]) - s["east"][0], label="east")
        ax.plot(s["t"], np.asarray(s["north"]) - s["north"][0], label="north")
        ax.set(xlabel="time (s)", ylabel="deviation (m)", title="side gust")
        ax.legend()
        save(fig, "gust")
    if "top_speed" in series:
        speed_and_pitch("top_speed", "top speed at the tilt limit (airframe)")
    return out


def _check_table(s: dict[str, Any]) -> str:
    def f(x: Any, nd: int = 3) -> str:
        return "n/a" if x is None else f"{x:.{nd}f}"

    ok = s["pass"]
    lines = ["aero check"]
    for h in s["hover"]:
        e = h["expected"]
        lines.append(
            f"  hover {h['mass_kg']:.2f} kg: throttle {f(h['throttle'])} (exp {f(e['throttle'])}),"
            f" {h['rotor_speed_rpm']:.0f} rpm (exp {e['rotor_speed_rpm']:.0f}),"
            f" {f(h['thrust_per_rotor_n'])} N/rotor (weight/4 {f(h['weight_per_rotor_n'])}),"
            f" {h['power_w']:.0f} W, {h['flight_time_min']:.1f} min to empty"
        )
    tw = s["thrust_to_weight_detail"]
    lines.append(
        f"  thrust-to-weight at 1.28 kg: {f(s['thrust_to_weight'], 2)} at SOC {tw['soc']:g},"
        f" {f(tw['thrust_to_weight_full_soc'], 2)} full (calibrated in: see expected_source)"
    )
    a, v, ld, g = s["attitude_step"], s["velocity_step"], s["load_step"], s["gust"]
    lines.append(
        f"  attitude step: rise {f(a['rise_time_s'])} s, overshoot {f(a['overshoot_pct'], 1)} %,"
        f" settling {f(a['settling_time_s'])} s"
    )
    lines.append(
        f"  velocity step: rise {f(v['rise_time_s'])} s, overshoot {f(v['overshoot_pct'], 1)} %,"
        f" settling {f(v['settling_time_s'])} s, tilt {f(v['max_tilt_deg'], 1)} deg"
    )
    lines.append(
        f"  load step: peak {f(ld['peak_height_error_m'])} m,"
        f" steady {f(ld['steady_height_error_m'], 4)} m"
    )
    for ff in s["forward_flight"]:
        lines.append(
            f"  forward {ff['speed_mps']:.1f} m/s: pitch {f(ff['pitch_deg'], 2)} deg,"
            f" height error {f(ff['height_error_m'], 4)} m, power {ff['power_w']:.0f} W"
        )
    lines.append(
        f"  gust: max deviation {f(g['max_deviation_m'])} m,"
        f" recovery {f(g['recovery_time_s'], 2)} s from its start,"
        f" {f(g['recovery_after_gust_s'], 2)} s from its end"
    )
    ts = s["top_speed"]
    lines.append(
        f"  top speed at the tilt limit: {f(ts['top_speed_mps'], 2)} m/s at"
        f" {f(ts['tilt_deg'], 1)} deg (limit {ts['tilt_limit_deg']:g}), rotor drag"
        f" {100 * ts['rotor_drag_share']:.0f} % of the x drag, max duty {f(ts['max_duty'])}"
    )
    vs = s["vertical_speed"]
    lines.append(
        f"  climb {f(vs['climb']['speed_mps'], 2)} m/s (set {vs['climb']['setpoint_mps']:g}),"
        f" descent {f(vs['descent']['speed_mps'], 2)} m/s (set {vs['descent']['setpoint_mps']:g})"
    )
    dt = s["descent_thrust"]
    lines.append(
        f"  thrust at hover duty: descending {dt['descent_mps']:g} m/s x"
        f"{f(dt['jsbsim']['descent_thrust_ratio'], 4)} (host x"
        f"{f(dt['host']['descent_thrust_ratio'], 4)}), climbing {dt['climb_mps']:g} m/s x"
        f"{f(dt['jsbsim']['climb_thrust_ratio'], 4)}"
    )
    mt = s["motor_time_constant"]
    lines.append(
        f"  motor time constant (63 %): {f(mt['differential_s'])} s differential,"
        f" {f(mt['collective_s'])} s collective"
    )
    lines.append("  against the published figures (model / published):")
    for row in s["published"]:
        lines.append(
            f"    {row['figure']:<24} {row['published']:>8.3f} {row['model']:>8.3f}"
            f"  x{row['ratio']:.3f}  ({row['model_is']})"
        )
    lines.append("  pass: " + ", ".join(f"{k} {'ok' if v else 'FAIL'}" for k, v in ok.items()))
    return "\n".join(lines)


def bench_cmd(
    config: ConfigOpt = None,
    out: OutOpt = None,
    seed: SeedOpt = None,
    json_: JsonOpt = False,
    seconds: Annotated[float, typer.Option(min=0.1, help="Simulated seconds per timing.")] = 10.0,
) -> None:
    """Raw JSBSim steps/s for the model against the wrapper and the wrapper + controller."""
    from aero.controller import FlightController, Mode, Setpoint
    from aero.quadrotor import N_ROTORS, Quadrotor

    cfg = _config(config, seed).vehicle
    run = RunDir.create("bench-aero", out)
    run.write_config(cfg.model_dump())
    n = round(seconds * cfg.physics_rate_hz)
    rounds = 5  # interleaved, best of: the machine is shared, the minimum is the cost
    chunk = max(1, n // rounds)
    n = chunk * rounds

    # raw: FGFDMExec.run() on the same model, configured and spun up by a Quadrotor so that
    # it runs in the same state (payload, external load, atmosphere), hover duties written once
    quad_raw = Quadrotor(cfg)
    duty = quad_raw.hover_duty()
    quad_raw.set_esc((duty,) * N_ROTORS)
    run_raw = quad_raw.fdm.run
    quad = Quadrotor(cfg)

    def raw_loop() -> None:
        for _ in range(chunk):
            run_raw()

    # wrapper alone: readings, ESC and load writes, step (what the twin does besides control)
    d4 = (duty,) * N_ROTORS
    zero = (0.0, 0.0, 0.0)

    def wrap_loop() -> None:
        for _ in range(chunk):
            quad.fast_readings()
            quad.set_esc(d4)
            quad.set_external_load(zero, zero)
            quad.step()

    # wrapper + controller in position hold
    quad2 = Quadrotor(cfg)
    fc = FlightController(cfg.controller, quad2.params, quad2.dt)
    fc.arm(quad2.fast_readings())
    sp = Setpoint(Mode.POSITION, position_ned_m=fc.position_hold)

    def full_loop() -> None:
        for _ in range(chunk):
            r = quad2.fast_readings()
            quad2.set_esc(fc.update(r, sp))
            quad2.set_external_load(zero, zero)
            quad2.step()

    log(f"timing {n} steps each, {rounds} interleaved rounds ...")
    best = {"raw": math.inf, "wrap": math.inf, "full": math.inf}
    for _ in range(rounds):
        for key, loop in (("raw", raw_loop), ("wrap", wrap_loop), ("full", full_loop)):
            t = time.perf_counter()
            loop()
            best[key] = min(best[key], time.perf_counter() - t)
    raw_s, wrap_s, full_s = (best[k] * rounds for k in ("raw", "wrap", "full"))

    raw_us, wrap_us, full_us = (x / n * 1e6 for x in (raw_s, wrap_s, full_s))
    summary = {
        "command": "bench aero",
        "seed": cfg.seed,
        "physics_rate_hz": cfg.physics_rate_hz,
        "steps": n,
        "raw_jsbsim_steps_per_s": n / raw_s,
        "wrapper_only_steps_per_s": n / wrap_s,
        "wrapped_steps_per_s": n / full_s,
        "realtime_factor": n / full_s / cfg.physics_rate_hz,
        "raw_step_us": raw_us,
        "wrapper_overhead_us": wrap_us - raw_us,
        "controller_us": full_us - wrap_us,
        "wrapper_overhead_ratio": (wrap_us - raw_us) / raw_us,
        "pass": {
            "realtime_factor_ge_20": n / full_s / cfg.physics_rate_hz >= 20.0,
            "wrapper_overhead_le_half_raw": (wrap_us - raw_us) <= 0.5 * raw_us,
        },
    }
    table = (
        f"bench aero ({n} steps at {cfg.physics_rate_hz} Hz)\n"
        f"  raw JSBSim        {n / raw_s:10.0f} steps/s  ({raw_us:.1f} us/step)\n"
        f"  wrapper only      {n / wrap_s:10.0f} steps/s  (+{wrap_us - raw_us:.1f} us,"
        f" {(wrap_us - raw_us) / raw_us:.2f} x raw)\n"
        f"  wrapper + control {n / full_s:10.0f} steps/s  (controller {full_us - wrap_us:.1f} us)\n"
        f"  realtime factor   {n / full_s / cfg.physics_rate_hz:10.1f} x"
    )
    finish(run, summary, json_, table)
