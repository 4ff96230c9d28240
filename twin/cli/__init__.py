"""The ``twin`` command line: one entry point, grouped by package (DESIGN.md, Command line)."""

from __future__ import annotations

import sys

import typer

# Each command module defines its commands and imports nothing from here; this module only
# composes them. They import their heavy modules (mujoco, JSBSim, SB3) inside the command
# functions, so that `twin --help` stays fast and `main` can prepare GL before mujoco loads.
from twin.cli import aero, bridge, estimator, fly, legs, pipeline, sitl
from twin.errors import EXIT_BAD_INPUT, InputError

app = typer.Typer(
    help="Digital twin of the quadrotor-assisted biped.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
bench_app = typer.Typer(
    help="Speed benchmarks, as ratios against raw engines; alone, the whole twin's.",
    invoke_without_command=True,
)
bench_app.callback()(fly.bench_cmd)
bench_app.command("aero")(aero.bench_cmd)
bench_app.command("legs")(legs.bench_cmd)
bench_app.command("sitl")(sitl.bench_cmd)
bench_app.command("ardupilot")(sitl.bench_ardupilot_cmd)
bench_app.command("train")(legs.bench_train_cmd)
bench_app.command("rates")(fly.bench_rates_cmd)
bench_app.command("bridge")(bridge.bench_cmd)
app.command("fly")(fly.fly_cmd)
app.command("sitl")(sitl.sitl_cmd)
app.command("bridge")(bridge.bridge_cmd)
legs.app.command("sweep")(pipeline.sweep_cmd)
app.add_typer(legs.app, name="legs")
app.add_typer(aero.app, name="aero")
app.add_typer(bench_app, name="bench")
app.add_typer(estimator.app, name="estimator")


def main() -> None:
    """Console entry point: bad input is one line on stderr and exit code 2, never a traceback."""
    from twin.flights.video import prepare_offscreen_gl

    prepare_offscreen_gl()  # before anything imports mujoco: it picks its GL backend at import
    try:
        code = app(standalone_mode=False)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except Exception as exc:
        # click's usage errors (unknown option, bad value), duck-typed: typer vendors click.
        if not (hasattr(exc, "format_message") and hasattr(exc, "exit_code")):
            raise
        if type(exc).__name__ == "NoArgsIsHelpError":
            exc.show()  # the group's help, as a bare `twin legs` should print
        else:
            ctx = getattr(exc, "ctx", None)
            where = f"{ctx.command_path}: " if ctx is not None else ""
            print(f"error: {where}{exc.format_message()}", file=sys.stderr)
        sys.exit(exc.exit_code)
    sys.exit(code if isinstance(code, int) else 0)
