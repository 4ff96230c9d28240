"""Options every ``twin`` command takes, and how a command reports its result.

DESIGN.md: every command takes ``--config``, ``--out``, ``--seed`` and ``--json``; exit code 0 done,
1 a check failed, 2 bad input with a one-line message.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from twin.runs import RunDir, dumps_summary

ConfigOpt = Annotated[
    Path | None, typer.Option("--config", help="YAML config (default: the one under configs/).")
]
OutOpt = Annotated[
    Path | None, typer.Option("--out", help="Run folder (default: runs/<UTC time>-<command>/).")
]
# numpy's generators and gymnasium take any seed >= 0, numpy's legacy one (SB3) < 2**32, and
# JSBSim's simulation/randomseed is a C int: every engine takes 0 .. 2**31 - 1.
SEED_MAX = 2**31 - 1


def check_seed(value: int | None) -> int | None:
    """Parse-time check of ``--seed``, so that a bad one is a usage error before any work."""
    if value is not None and not 0 <= value <= SEED_MAX:
        raise typer.BadParameter(f"must be from 0 to {SEED_MAX} (got {value})")
    return value


SeedOpt = Annotated[
    int,
    typer.Option("--seed", help="Random seed; same seed, same run.", callback=check_seed),
]
# --seed with no default: left out, the config's seed holds (twin aero check, twin bench aero)
ConfigSeedOpt = Annotated[
    int | None,
    typer.Option(
        "--seed", help="Random seed (default: vehicle.seed of the config).", callback=check_seed
    ),
]
JsonOpt = Annotated[
    bool, typer.Option("--json", help="Print one machine-readable JSON object on stdout.")
]
# how a run is looked at (configs/view.yaml): the video, the recording, the live stream
ViewConfigOpt = Annotated[
    Path | None,
    typer.Option(
        "--view-config",
        help="The video's cameras and the Rerun recording (default: configs/view.yaml).",
    ),
]
RerunUrlOpt = Annotated[
    str | None,
    typer.Option(
        "--rerun",
        help="Stream live to a Rerun viewer at this connect URL (rerun+http://HOST:PORT/proxy; "
        "needs the view extra), at configs/view.yaml's rerun.live_hz.",
    ),
]


def log(msg: str) -> None:
    """Human-readable progress and results go to stderr, so stdout stays clean for --json."""
    print(msg, file=sys.stderr, flush=True)


def finish(run: RunDir | None, summary: dict[str, Any], as_json: bool, table: str) -> None:
    """Write ``summary.json`` (when there is a run folder) and print the summary."""
    if run is not None:
        run.write_summary(summary)
    if as_json:
        print(dumps_summary(summary), flush=True)
    else:
        print(table, flush=True)
        if run is not None:
            print(f"run folder: {run.path}", flush=True)
