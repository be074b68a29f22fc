"""Tests of the frozen-dataclass configuration overrides (ccr_replay.config)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Literal

import pytest

from ccr_replay.config import ConfigError, config_hash, load_toml, override, to_dict


@dataclass(frozen=True)
class _Inner:
    margin_n: float = 1.0
    count: int = 64


@dataclass(frozen=True)
class _Outer:
    name: str = "a"
    mode: Literal["isam2", "fixed-lag"] = "isam2"
    directions: tuple[float, ...] = (0.0, 1.0)
    inner: _Inner = field(default_factory=_Inner)
    enabled: bool = True


def test_override_nested_and_coerces_int_to_float() -> None:
    out = override(_Outer(), {"inner": {"margin_n": 3}, "mode": "fixed-lag"})
    assert out.inner.margin_n == 3.0 and isinstance(out.inner.margin_n, float)
    assert out.inner.count == 64
    assert out.mode == "fixed-lag"
    assert _Outer().inner.margin_n == 1.0  # the default is untouched


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        ({"nope": 1}, "unknown config key 'nope'"),
        ({"inner": {"nope": 1}}, "unknown config key 'inner.nope'"),
        ({"inner": {"count": 1.5}}, "'inner.count': expected an integer"),
        ({"mode": "gauss"}, "'mode': 'gauss' is not one of"),
        ({"enabled": 1}, "'enabled': expected true/false"),
        ({"directions": "x"}, "'directions': expected an array"),
    ],
)
def test_override_refuses_bad_values_naming_the_key(overrides: dict, fragment: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(fragment)):
        override(_Outer(), overrides)


def test_hash_is_order_independent_and_sensitive() -> None:
    a = to_dict(_Outer())
    b = dict(reversed(list(a.items())))
    assert config_hash(a) == config_hash(b)
    assert config_hash(a) != config_hash(to_dict(override(_Outer(), {"name": "b"})))


def test_load_toml_errors_name_the_file(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("x = = 1\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: invalid TOML"):
        load_toml(bad)
    with pytest.raises(ConfigError, match=r"missing\.toml: config file not found"):
        load_toml(tmp_path / "missing.toml")
