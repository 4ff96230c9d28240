"""The one config loader: YAML files under configs/ into the typed models the packages own.

Each package owns the pydantic model of its own configuration (``legs.config``, ``aero.config``);
this module reads the YAML, validates it and turns every problem into an ``InputError`` whose
message names the file, the key and the reason.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from twin.errors import InputError

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = REPO_ROOT / "configs"

M = TypeVar("M", bound=BaseModel)


def default_config(name: str) -> Path:
    """Path of a config file shipped under configs/ (e.g. ``legs.yaml``)."""
    return CONFIG_DIR / name


def read_yaml(path: Path, _seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Read a YAML mapping, or raise ``InputError`` naming the file and the problem.

    A file whose top level has ``base: other.yaml`` (relative to it) is that file with this
    one's keys over it, mapping by mapping (a value that is not a mapping replaces the
    base's).  Relative paths in either are read from the derived file's folder, so keep it
    beside its base."""
    path = Path(path)
    data = _read_one(path)
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise InputError(f"{path}: base: must be a file name, not {type(base).__name__}")
    base_path = path.parent / base
    if base_path.resolve() in _seen or base_path.resolve() == path.resolve():
        raise InputError(f"{path}: base: {base} includes itself")
    return _merged(read_yaml(base_path, (*_seen, path.resolve())), data)


def _merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _read_one(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise InputError(f"{path}: config file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{path}{where}: invalid YAML: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"{path}: top level must be a mapping of keys, not {type(data).__name__}")
    return data


def validate(data: dict[str, Any], model: type[M], source: str) -> M:
    """Validate ``data`` into ``model``; the first problem becomes a one-line ``InputError``."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        # A misspelt key shows up twice (unknown + missing): report the unknown one, the cause.
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        err = errors[0]
        key = ".".join(str(p) for p in err["loc"]) or "(top level)"
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
            known = _known_keys(model, err["loc"][:-1])
            close = difflib.get_close_matches(str(err["loc"][-1]), known, n=1)
            if close:
                msg += f" (did you mean {close[0]!r}?)"
        elif "input" in err and err["type"] not in ("missing",):
            msg = f"{msg} (got {err['input']!r})"
        more = f" (and {exc.error_count() - 1} more problems)" if exc.error_count() > 1 else ""
        raise InputError(f"{source}: {key}: {msg}{more}") from None


def _known_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """Field names of the (nested) model at ``loc``, for did-you-mean hints."""
    for part in loc:
        field = model.model_fields.get(str(part))
        ann = getattr(field, "annotation", None)
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
            return []
        model = ann
    return list(model.model_fields)


def load(path: Path, model: type[M]) -> M:
    """Load a YAML file into a validated model."""
    return validate(read_yaml(path), model, str(path))
