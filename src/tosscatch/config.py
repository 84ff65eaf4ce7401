"""Scenario configuration: frozen dataclass defaults overridden from TOML.

A scenario's defaults are a frozen dataclass (nested dataclasses for groups). A TOML file
overrides any subset of its fields by the same names; an unknown key is an error that names
the dotted key and lists the valid ones, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from tosscatch.errors import ConfigError

T = TypeVar("T")


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dict.

    Raises:
        ConfigError: the file does not exist or is not valid TOML (field ``--config``).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError("--config", f"no such file: {p}")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("--config", f"{p} is not valid TOML: {err}") from err


def _coerce(value: Any, annotation: Any, key: str) -> Any:
    """Coerce a TOML value to a field's annotated type (ints to floats, lists to tuples)."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if value is None:
            return None
        for arg in args:
            try:
                return _coerce(value, arg, key)
            except ConfigError:
                continue
        raise ConfigError(key, f"has the wrong type: {value!r}")
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(key, f"must be a number, got {value!r}")
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, f"must be an integer, got {value!r}")
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(key, f"must be true or false, got {value!r}")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(key, f"must be a string, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(key, f"must be a list, got {value!r}")
        entry_types = typing.get_args(annotation)
        if len(entry_types) == 2 and entry_types[1] is Ellipsis:
            return tuple(_coerce(v, entry_types[0], f"{key}[{i}]") for i, v in enumerate(value))
        if entry_types and len(entry_types) != len(value):
            raise ConfigError(key, f"must have {len(entry_types)} entries, got {len(value)}")
        pairs = zip(value, entry_types, strict=True)
        return tuple(_coerce(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(pairs))
    return value


def apply_overrides(defaults: T, overrides: Mapping[str, Any], prefix: str = "") -> T:
    """Return a copy of the frozen dataclass ``defaults`` with ``overrides`` applied.

    Nested dataclass fields take nested tables. Values are coerced to the annotated field
    types. Range checks are the dataclass's own ``validate()``, called by the scenario.

    Raises:
        ConfigError: an unknown key (the message lists the valid keys) or a value of the
            wrong type.
    """
    if not dataclasses.is_dataclass(defaults) or isinstance(defaults, type):
        raise TypeError("defaults must be a dataclass instance")
    fields = {f.name: f for f in dataclasses.fields(defaults)}
    hints = typing.get_type_hints(type(defaults))
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        dotted = f"{prefix}{key}"
        if key not in fields:
            valid = ", ".join(sorted(fields))
            raise ConfigError(dotted, f"unknown key; valid keys here are: {valid}")
        current = getattr(defaults, key)
        if dataclasses.is_dataclass(current) and not isinstance(current, type):
            if not isinstance(value, Mapping):
                raise ConfigError(dotted, "must be a table")
            changes[key] = apply_overrides(current, value, prefix=f"{dotted}.")
        else:
            changes[key] = _coerce(value, hints[key], dotted)
    return dataclasses.replace(defaults, **changes)


def to_dict(config: Any) -> dict[str, Any]:
    """A JSON-friendly dict of a (nested) dataclass, for ``summary.json``."""
    return dataclasses.asdict(config)
