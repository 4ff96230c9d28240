"""The ``twin`` command line: one entry point, grouped by package (DESIGN.md, Command line)."""

from __future__ import annotations

import sys

import typer

from twin.errors import EXIT_BAD_INPUT, InputError

app = typer.Typer(
    help="Digital twin of the quadrotor-assisted biped.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
legs_app = typer.Typer(
    help="The legs: train and evaluate the walking policy.", no_args_is_help=True
)
aero_app = typer.Typer(help="The quadrotor: model and controller checks.", no_args_is_help=True)
bench_app = typer.Typer(
    help="Speed benchmarks, as ratios against raw engines; alone, the whole twin's.",
    invoke_without_command=True,
)
app.add_typer(legs_app, name="legs")
app.add_typer(aero_app, name="aero")
app.add_typer(bench_app, name="bench")


def _register() -> None:
    # Command modules register themselves on the groups above; imported here so that
    # `twin --help` stays fast and each package's commands live next to each other.
    from twin import cli_aero, cli_legs, cli_twin  # noqa: F401


def main() -> None:
    """Console entry point: bad input is one line on stderr and exit code 2, never a traceback."""
    from twin.flights.video import prepare_offscreen_gl

    prepare_offscreen_gl()  # before anything imports mujoco: it picks its GL backend at import
    _register()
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
