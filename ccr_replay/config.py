"""Frozen parameter dataclasses, overridable from TOML tables.

Each stage keeps its parameters in one frozen dataclass with documented defaults and units
(DESIGN §1). `override` applies a mapping (typically one TOML table) to such a dataclass,
recursing into nested dataclasses, and refuses unknown keys and wrongly typed values with a
`ConfigError` that names the offending key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from ccr_replay.errors import CcrReplayError

T = TypeVar("T")


class ConfigError(CcrReplayError):
    """A configuration file or override that cannot be applied."""


def _coerce(value: Any, annotation: Any, key: str) -> Any:
    origin = typing.get_origin(annotation)
    if dataclasses.is_dataclass(annotation) and isinstance(annotation, type):
        if not isinstance(value, Mapping):
            raise ConfigError(f"config key '{key}': expected a table, got {value!r}")
        return value
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"config key '{key}': expected a number, got {value!r}")
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{key}': expected an integer, got {value!r}")
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{key}': expected true/false, got {value!r}")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"config key '{key}': expected a string, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"config key '{key}': expected an array, got {value!r}")
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], key) for v in value)
        if len(args) != len(value):
            raise ConfigError(f"config key '{key}': expected {len(args)} values, got {value!r}")
        return tuple(_coerce(v, a, key) for v, a in zip(value, args, strict=True))
    if origin is typing.Literal:
        if value not in typing.get_args(annotation):
            allowed = ", ".join(repr(a) for a in typing.get_args(annotation))
            raise ConfigError(f"config key '{key}': {value!r} is not one of {allowed}")
        return value
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if value is None:
            return None
        errors = []
        for a in args:
            try:
                return _coerce(value, a, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0])
    return value


def override(params: T, overrides: Mapping[str, Any], prefix: str = "") -> T:
    """Return a copy of the frozen dataclass `params` with `overrides` applied.

    Nested dataclass fields take nested tables. Unknown keys raise `ConfigError`.
    """
    if not dataclasses.is_dataclass(params):
        raise TypeError("override() needs a dataclass instance")
    hints = typing.get_type_hints(type(params))
    fields = {f.name: f for f in dataclasses.fields(params)}
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        full = f"{prefix}{key}"
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise ConfigError(f"unknown config key '{full}' (known: {known})")
        current = getattr(params, key)
        value = _coerce(value, hints[key], full)
        if dataclasses.is_dataclass(current) and isinstance(value, Mapping):
            changes[key] = override(current, value, prefix=f"{full}.")
        else:
            changes[key] = value
    return dataclasses.replace(params, **changes)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning a missing file or a syntax error into a `ConfigError`."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: config file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML ({exc})") from None


def to_dict(params: Any) -> dict[str, Any]:
    """The dataclass as plain JSON-compatible data (tuples become lists)."""
    return json.loads(json.dumps(dataclasses.asdict(params)))


def config_hash(resolved: Mapping[str, Any]) -> str:
    """A short, stable hash of a resolved configuration (sorted-key JSON, SHA-256, 12 hex)."""
    blob = json.dumps(resolved, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:12]
