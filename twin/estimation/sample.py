"""Make the project's sample OptiTrack Motive take (``tests/data/motive_sample_take.csv``) from
a ``twin fly`` run: the airframe CG's path over a window of the flight, through the run's mocap
model (noise, dropouts as blank cells, outliers) with its seed, written as Motive exports a take.

    python -m twin.estimation.sample runs/<fly run> tests/data/motive_sample_take.csv

The take made so is what `twin estimator tune` reads as recorded data: no truth in it (its
figures are against the RTS-smoothed reference), no latency (a recorded take's frames are all
known).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from aero.frames import euler_to_quat
from twin.estimation.sources import load_twin_run
from twin.motive import write_motive_csv


def make(run: Path, out: Path, start_s: float, seconds: float) -> int:
    """Write the take; returns its number of frames."""
    rec = load_twin_run(run)
    frames = [
        f for f in rec.frames if start_s * 1e6 <= f.capture_time_us < (start_s + seconds) * 1e6
    ]
    t = np.array([f.capture_time_us for f in frames]) / 1e6 - start_s
    pos = np.array([f.position_m for f in frames])
    quat = [euler_to_quat(0.0, 0.0, f.yaw_rad) for f in frames]
    write_motive_csv(out, t, pos, quat, [f.valid for f in frames], body="quadbiped")
    return len(frames)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--start", type=float, default=7.0, help="s into the flight (walk 0.50)")
    ap.add_argument("--seconds", type=float, default=12.0)
    a = ap.parse_args()
    n = make(a.run, a.out, a.start, a.seconds)
    print(f"wrote {a.out}: {n} frames")


if __name__ == "__main__":
    main()
