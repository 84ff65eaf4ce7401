"""Scenario configuration: frozen dataclass defaults overridden from TOML.

A scenario's defaults are a frozen dataclass (nested dataclasses for groups). A TOML file
overrides any subset of its fields by the same names; an unknown key is an error that names
the dotted key and lists the valid ones, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import sys
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from tosscatch.errors import ConfigError

T = TypeVar("T")


#: A configuration file larger than this is refused unread [bytes] (ours are a few hundred).
MAX_CONFIG_BYTES = 2**20


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dict.

    Raises:
        ConfigError: the file does not exist, cannot be read, is larger than
            :data:`MAX_CONFIG_BYTES`, is not UTF-8 or is not valid TOML (also: integers of
            more than 4300 digits, nesting too deep for the parser); field ``--config``.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError("--config", f"no such file: {p}")
    try:
        with p.open("rb") as fh:
            data = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as err:
        raise ConfigError("--config", f"cannot read {p}: {err.strerror or err}") from err
    if len(data) > MAX_CONFIG_BYTES:
        raise ConfigError("--config", f"{p} is larger than {MAX_CONFIG_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            "--config", f"{p} is not UTF-8 text (byte {err.start}); TOML files are UTF-8"
        ) from err
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("--config", f"{p} is not valid TOML: {err}") from err
    except RecursionError as err:
        raise ConfigError("--config", f"{p} is nested too deeply to be a configuration") from err
    except ValueError as err:  # e.g. an integer beyond Python's 4300-digit conversion limit
        raise ConfigError("--config", f"{p} is not valid TOML: {err}") from err


def _short(value: Any) -> str:
    """``repr(value)``, cut to 60 characters (a value may be an integer of 4000 digits)."""
    try:
        text = repr(value)
    except ValueError:  # int.__repr__ beyond the 4300-digit limit
        return f"an integer of more than {sys.get_int_max_str_digits()} digits"
    return text if len(text) <= 60 else text[:57] + "..."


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
        raise ConfigError(key, f"has the wrong type: {_short(value)}")
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(key, f"must be a number, got {_short(value)}")
        try:
            return float(value)
        except OverflowError as err:
            raise ConfigError(key, f"is too large for a float, got {_short(value)}") from err
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, f"must be an integer, got {_short(value)}")
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(key, f"must be true or false, got {_short(value)}")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(key, f"must be a string, got {_short(value)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(key, f"must be a list, got {_short(value)}")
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

    Nested dataclass fields take nested tables; a dataclass with a ``SHORTHAND`` class
    attribute also takes a plain value for that one field (``robot = "panda"``). Values are
    coerced to the annotated field types. Range checks are the dataclass's own
    ``validate()``, called by the scenario.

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
            shorthand = getattr(current, "SHORTHAND", None)
            if shorthand is not None and not isinstance(value, Mapping):
                value = {shorthand: value}  # ``robot = "panda"`` for ``[robot] name = "panda"``
            if not isinstance(value, Mapping):
                raise ConfigError(dotted, "must be a table")
            changes[key] = apply_overrides(current, value, prefix=f"{dotted}.")
        else:
            changes[key] = _coerce(value, hints[key], dotted)
    return dataclasses.replace(defaults, **changes)


def get_key(config: Any, key: str) -> Any:
    """The value of the dotted ``key`` (``"toss.substeps"``) of a nested dataclass."""
    value = config
    for part in key.split("."):
        value = getattr(value, part)
    return value


def changed_key(config: Any, keys: tuple[str, ...]) -> str:
    """The first of the dotted ``keys`` whose value differs from its default (else the first).

    A limit on a quantity derived from several keys is reported under the key the user
    wrote, not under one they never touched. ``type(config)()`` gives the defaults.
    """
    default = type(config)()
    for key in keys:
        if get_key(config, key) != get_key(default, key):
            return key
    return keys[0]


def to_dict(config: Any) -> dict[str, Any]:
    """A JSON-friendly dict of a (nested) dataclass, for ``summary.json``."""
    return dataclasses.asdict(config)
