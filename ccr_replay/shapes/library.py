"""The bundled shape library (JSON package data) and user shape files."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

from ccr_replay.shapes.errors import ShapeError
from ccr_replay.shapes.shape import Shape, shape_from_dict

__all__ = ["list_shapes", "load_shape", "load_shape_file"]

_cache: dict[str, Shape] = {}


def _data_dir():
    return resources.files("ccr_replay.shapes").joinpath("data")


def list_shapes() -> list[str]:
    """Names of the bundled shapes, sorted."""
    return sorted(p.name[:-5] for p in _data_dir().iterdir() if p.name.endswith(".json"))


def _parse(text: str, origin: str) -> Shape:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ShapeError(f"{origin}: invalid JSON ({exc.msg} at line {exc.lineno})") from None
    return shape_from_dict(data, origin=origin)


def load_shape_file(path: str | Path) -> Shape:
    """Load and validate a user shape JSON file (format: `ccr_replay.shapes.shape`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ShapeError(f"{path}: shape file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ShapeError(f"{path}: cannot read shape file ({exc})") from None
    return _parse(text, str(path))


def load_shape(name: str) -> Shape:
    """A bundled shape by name, or — if ``name`` ends in ``.json`` or is an existing file —
    a user shape file. Raises `ShapeError` listing the known names when not found."""
    if name.endswith(".json") or Path(name).is_file():
        return load_shape_file(name)
    if name in _cache:
        return _cache[name]
    res = _data_dir().joinpath(f"{name}.json")
    if not res.is_file():
        raise ShapeError(f"unknown shape '{name}' (known: {', '.join(list_shapes())})")
    shape = _parse(res.read_text(encoding="utf-8"), f"shapes/data/{name}.json")
    if shape.name != name:
        raise ShapeError(f"shapes/data/{name}.json: field 'name' is {shape.name!r}, expected "
                         f"{name!r}")
    _cache[name] = shape
    return shape
