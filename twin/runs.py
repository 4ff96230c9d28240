"""The one run-folder writer: ``runs/<UTC time>-<command>/`` with config, summary, series, plots.

Everything is written as it goes (time series are flushed row by row), so a run killed half-way
still leaves a readable folder.
"""

from __future__ import annotations

import csv
import datetime as dt
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from twin.errors import InputError

DEFAULT_RUNS_DIR = Path("runs")


def jsonable(obj: Any, *, finite: bool = True) -> Any:
    """Plain Python for json and yaml: numpy scalars and arrays to numbers and lists, paths to
    strings and, with ``finite``, any NaN or +-inf (a figure that never settled) to ``None``:
    JSON has neither, so a summary says ``null``."""
    if hasattr(obj, "tolist"):
        obj = obj.tolist()  # numpy: scalars to Python numbers, arrays to nested lists
    if isinstance(obj, float):
        return None if finite and not math.isfinite(obj) else obj
    if isinstance(obj, dict):
        return {str(k): jsonable(v, finite=finite) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v, finite=finite) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    return obj


class RunDir:
    """A run folder. Create with :meth:`create`; files go in ``self.path``."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)

    @classmethod
    def create(cls, command: str, out: Path | None = None) -> RunDir:
        """``out`` if given, else ``runs/<UTC time>-<command>/`` (a suffix keeps names unique).

        An ``out`` that is a file, or a folder with something in it, is refused: a run never
        overwrites what an earlier one wrote.
        """
        if out is not None:
            out = Path(out)
            if out.exists() and not out.is_dir():
                raise InputError(f"--out: {out}: is a file, not a folder")
            if out.is_dir() and any(out.iterdir()):
                raise InputError(f"--out: {out}: folder is not empty; choose a new one")
            try:
                return cls(out)
            except OSError as exc:
                raise InputError(f"--out: {out}: cannot create ({exc.strerror})") from None
        stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
        base = DEFAULT_RUNS_DIR / f"{stamp}-{command.replace(' ', '-')}"
        path, n = base, 1
        while path.exists():
            n += 1
            path = base.with_name(f"{base.name}-{n}")
        return cls(path)

    def write_config(self, config: dict[str, Any], name: str = "config.yaml") -> Path:
        """The resolved config, as the run used it.

        YAML has ``.inf`` and ``.nan``, so non-finite values stay: the file loads back as the
        same config (null would mean "not set", or fail validation).
        """
        p = self.path / name
        p.write_text(yaml.safe_dump(jsonable(config, finite=False), sort_keys=False))
        return p

    def write_summary(self, summary: dict[str, Any]) -> Path:
        """``summary.json``: the same object that ``--json`` prints."""
        return self.write_json("summary", summary)

    def write_json(self, name: str, obj: dict[str, Any]) -> Path:
        """``<name>.json``: strict JSON (NaN and infinities as null)."""
        p = self.path / f"{name}.json"
        p.write_text(json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")
        return p

    def write_arrays(self, name: str, **arrays: Any) -> Path:
        """``<name>.npz``, compressed: whole arrays at the end of a run (the physics record)."""
        p = self.path / f"{name}.npz"
        np.savez_compressed(p, **arrays)
        return p

    def series(self, name: str, columns: list[str]) -> SeriesWriter:
        """A CSV time series that is flushed after every row."""
        return SeriesWriter(self.path / f"{name}.csv", columns)


class SeriesWriter:
    """Line-buffered CSV writer; use as a context manager or call :meth:`close`."""

    def __init__(self, path: Path, columns: list[str]):
        self.path = path
        self._fh = open(path, "w", newline="", buffering=1)  # noqa: SIM115 - closed in close()
        self._w = csv.writer(self._fh)
        self._w.writerow(columns)
        self._n = len(columns)

    def write(self, row: list[float] | tuple[float, ...]) -> None:
        if len(row) != self._n:
            raise ValueError(f"{self.path.name}: row has {len(row)} values, expected {self._n}")
        self._w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> SeriesWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def dumps_summary(summary: dict[str, Any]) -> str:
    """One JSON object on one line, for ``--json`` on stdout."""
    return json.dumps(jsonable(summary), allow_nan=False)
