"""``twin legs compare``: walkers side by side, from their ``twin legs check`` folders.

Each check's ``summary.json`` gives, for the measured loop's flights of both scenarios, every
barred segment's figures; a cell is one figure's range over the seeds flown (``0.03-0.05``, or
one value where the seeds agree to the figure's digits), a segment that a lost flight never
reached counts as lost.  The rows: the bars held by group, the paper env's return, the flights
completed, and per scenario and segment the walking and gait figures the bars read
(``twin.flights.walk_check``), in the order the table prints them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from twin.errors import InputError

# a segment's figures in a cell, as (key in a flight's segment, scale, digits, unit)
FIGURES = (
    ("airborne_frac", 1.0, 2, ""),  # both feet off
    ("airframe_pitch_max_abs_deg", 1.0, 1, " deg"),
    ("stance_foot_speed_median_mps", 1.0, 3, " m/s"),
    ("stride_vs_similarity", 1.0, 2, ""),
    ("cadence_hz", 1.0, 1, "/s"),  # steps of either foot a second
    ("swing_height_median_m", 1000.0, 0, " mm"),
)
FIGURE_TITLE = "both feet off / pitch max / stance median / stride per similarity / steps/s / swing"
SCENARIOS = (("default", "flights"), ("range", "range"))


def load_check(path: Path) -> dict[str, Any]:
    """A check's summary: ``path`` its folder (``summary.json`` in it), a pipeline's run folder
    (its export's ``check/``) or the file itself; InputError (one line) if it is not one."""
    file = path / "summary.json" if path.is_dir() else path
    if path.is_dir() and (path / "run.json").is_file():  # a pipeline's run folder
        file = path / "check" / "summary.json"
    if not file.is_file():
        raise InputError(f"{path}: no summary.json of a twin legs check")
    try:
        s = json.loads(file.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{file}: not JSON ({exc})") from None
    for key in ("groups", "flights", "paper_env"):
        if not isinstance(s, dict) or key not in s:
            raise InputError(f"{file}: {key}: missing (not a twin legs check's summary)")
    return s


def _measured(s: dict[str, Any], where: str) -> list[dict[str, Any]] | None:
    part = s.get(where)
    if where == "range":
        if not isinstance(part, dict):
            return None  # not flown (--no-range)
        part = part["flights"]
    runs = part.get("measured")
    return runs if isinstance(runs, list) else None


def span(values: list[float], digits: int) -> str:
    """``values``' range at ``digits`` decimals: ``lo-hi``, or one value where they agree."""
    lo, hi = f"{min(values):.{digits}f}", f"{max(values):.{digits}f}"
    return lo if lo == hi else f"{lo}-{hi}"


def segment_cell(runs: list[dict[str, Any]], name: str) -> str:
    """One segment's figures over the seeds' flights (FIGURE_TITLE's order)."""
    flown = [r["segments"][name] for r in runs if name in r.get("segments", {})]
    lost = len(runs) - len(flown)
    if not flown:
        return "lost"
    cells = []
    for key, scale, digits, unit in FIGURES:
        values = [scale * g[key] for g in flown if g.get(key) is not None]
        cells.append(span(values, digits) + unit if values else "-")
    text = " / ".join(cells)
    return text if not lost else f"{text} ({lost} of {len(runs)} lost before it)"


def compare(checks: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The rows of the table over ``checks`` (name -> summary): ``{"columns": names, "rows":
    [[title, cell per check], ...]}``."""
    names = list(checks)
    rows: list[list[str]] = []
    # the groups in the checks' own order (walk_check.GROUPS), any a later check adds after
    groups = list(dict.fromkeys(g for s in checks.values() for g in s["groups"]))
    for g in groups:
        cells = []
        for s in checks.values():
            x = s["groups"].get(g)
            cells.append(f"{x['held']} of {x['bars']}" if x else "-")
        rows.append([f"{g} bars held", *cells])
    rows.append(
        ["paper env return", *(f"{s['paper_env']['return_pct']:.1f} %" for s in checks.values())]
    )
    for scen, where in SCENARIOS:
        runs = {n: _measured(s, where) for n, s in checks.items()}
        if all(r is None for r in runs.values()):
            continue
        done = [
            f"{sum(r['completed'] for r in x)} of {len(x)}" if x is not None else "not flown"
            for x in runs.values()
        ]
        rows.append([f"{scen} scenario: flights completed", *done])
        segments: list[str] = []
        for x in runs.values():
            for r in x or []:
                segments += [k for k in r.get("segments", {}) if k not in segments]
        for seg in segments:
            cells = [segment_cell(x, seg) if x is not None else "not flown" for x in runs.values()]
            rows.append([f"{scen} {seg}", *cells])
    return {"columns": names, "figures": FIGURE_TITLE, "rows": rows}


def markdown(table: dict[str, Any]) -> str:
    """The table in Markdown (a segment's cell: FIGURE_TITLE)."""
    head = ["", *table["columns"]]
    lines = [
        f"segments: {table['figures']}",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    lines += ["| " + " | ".join(row) + " |" for row in table["rows"]]
    return "\n".join(lines)
