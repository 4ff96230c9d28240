"""OptiTrack Motive's CSV export of a take (Data Export: CSV), read into the twin's mocap frames
and written back: the one reader for the estimator's recorded sources (``twin.estimation``) and
the bridge's replayed take (``twin.hardware.mocap_in``).  Motive's frame to the twin's world is
``aero.frames.motive_to_world``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from aero.frames import (
    motive_to_world,
    quat_motive_to_world,
    quat_world_to_motive,
    quat_yaw,
    world_to_motive,
)
from twin.errors import InputError
from twin.onboard.mocap import MocapFrame

_US_PER_S = 1_000_000
# Motive's length units (its CSV header's "Length Units") in metres
_MOTIVE_UNITS = {"meters": 1.0, "centimeters": 0.01, "millimeters": 0.001}


def read_motive_csv(path: Path, body: str | None = None) -> list[MocapFrame]:
    """A Motive CSV export (Data Export: CSV; rigid bodies, quaternion rotation, global
    coordinates): the metadata row (``Format Version, ..., Length Units, Meters, ...``), a blank
    row, the ``Type``, ``Name``, ``ID`` rows, the quantity row (``Rotation``/``Position``),
    the column row (``Frame, Time (Seconds), X, Y, Z, W, X, Y, Z``), then one row per frame.
    Blank cells are frames where the body was not tracked: invalid frames.  ``body``: the
    rigid body's name (default: the first).  Its frames, in capture order, in the twin's world,
    the heading only (an invalid frame repeats the last valid pose)."""
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows or not rows[0] or rows[0][0] != "Format Version":
        raise InputError(f"{path}: not a Motive CSV export (first cell is not 'Format Version')")
    meta = {rows[0][i]: rows[0][i + 1] for i in range(0, len(rows[0]) - 1, 2)}
    rot_type = meta.get("Rotation Type", "Quaternion")
    if rot_type != "Quaternion":
        raise InputError(f"{path}: Rotation Type: {rot_type}; export with Quaternion rotation")
    units = meta.get("Length Units", "Meters").lower()
    if units not in _MOTIVE_UNITS:
        raise InputError(f"{path}: Length Units: {units!r} (expected Meters, Centimeters or"
                         " Millimeters)")  # fmt: skip
    if meta.get("Coordinate Space", "Global") != "Global":
        raise InputError(f"{path}: Coordinate Space: {meta['Coordinate Space']}; export Global")
    scale = _MOTIVE_UNITS[units]
    try:
        head = next(i for i, r in enumerate(rows) if r and r[0] == "Frame")
    except StopIteration:
        raise InputError(f"{path}: no 'Frame, Time (Seconds), ...' column row") from None
    labelled = {r[1]: r for r in rows[1:head] if len(r) > 1 and r[1] in ("Type", "Name", "ID")}
    quantity = rows[head - 1]
    if "Type" not in labelled or "Name" not in labelled:
        raise InputError(f"{path}: the Type and Name header rows are missing")
    types, names, axes = labelled["Type"], labelled["Name"], rows[head]
    bodies = [names[i] for i in range(2, len(types)) if types[i] == "Rigid Body"]
    if not bodies:
        raise InputError(f"{path}: no rigid body columns")
    body = body or bodies[0]
    if body not in bodies:
        raise InputError(f"{path}: rigid body {body!r} not found (have {', '.join(set(bodies))})")

    def col(q: str, axis: str) -> int:
        for i in range(2, len(axes)):
            if (
                types[i] == "Rigid Body"
                and names[i] == body
                and quantity[i] == q
                and axes[i] == axis
            ):
                return i
        raise InputError(f"{path}: rigid body {body!r}: no {q} {axis} column")

    pc = [col("Position", a) for a in "XYZ"]
    qc = [col("Rotation", a) for a in "XYZW"]
    frames: list[MocapFrame] = []
    last_pos, last_yaw = np.zeros(3), 0.0
    for r in rows[head + 1 :]:
        if not r or not r[0].strip():
            continue
        try:
            t_us = round(float(r[1]) * _US_PER_S)
            cells = [r[i].strip() if i < len(r) else "" for i in pc + qc]
            valid = all(cells)
            if valid:
                v = [float(c) for c in cells]
                pos = motive_to_world(np.array(v[:3]) * scale)
                qx, qy, qz, qw = v[3:]
                last_pos, last_yaw = pos, quat_yaw(*quat_motive_to_world((qw, qx, qy, qz)))
        except ValueError:
            raise InputError(f"{path}: frame {r[0]}: not a number in {r[:10]}") from None
        frames.append(MocapFrame(t_us, t_us, last_pos.copy(), last_yaw, valid, False))
    if len(frames) < 3:
        raise InputError(f"{path}: fewer than 3 frames")
    return frames


def write_motive_csv(path: Path, times_s, positions_m, quats_wxyz, valid, body="robot") -> None:
    """Write frames (twin world, quaternion body to world) as Motive exports a take, the
    inverse of :func:`read_motive_csv` (for the project's sample take and tests)."""
    n = len(times_s)
    rate = (n - 1) / (times_s[-1] - times_s[0]) if n > 1 else 0.0
    meta = ["Format Version", "1.23", "Take Name", Path(path).stem, "Capture Frame Rate",
            f"{rate:.6f}", "Export Frame Rate", f"{rate:.6f}", "Capture Start Time",
            "2026-12-15 12.00.00.000 PM", "Total Frames in Take", str(n),
            "Total Exported Frames", str(n), "Rotation Type", "Quaternion", "Length Units",
            "Meters", "Coordinate Space", "Global"]  # fmt: skip
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(meta)
        w.writerow([])
        w.writerow(["", "Type"] + ["Rigid Body"] * 7)
        w.writerow(["", "Name"] + [body] * 7)
        w.writerow(["", "ID"] + ["1"] * 7)
        w.writerow(["", ""] + ["Rotation"] * 4 + ["Position"] * 3)
        w.writerow(["Frame", "Time (Seconds)", "X", "Y", "Z", "W", "X", "Y", "Z"])
        for k in range(n):
            if not valid[k]:
                w.writerow([k, f"{times_s[k]:.6f}"] + [""] * 7)
                continue
            x, y, z = world_to_motive(positions_m[k])
            qw, qx, qy, qz = quat_world_to_motive(quats_wxyz[k])
            w.writerow([k, f"{times_s[k]:.6f}", f"{qx:.6f}", f"{qy:.6f}", f"{qz:.6f}",
                        f"{qw:.6f}", f"{x:.6f}", f"{y:.6f}", f"{z:.6f}"])  # fmt: skip
