"""Scenario configuration: frozen dataclass defaults overridden from TOML.

A scenario's defaults are a frozen dataclass (nested dataclasses for groups). A TOML file
overrides any subset of its fields by the same names; an unknown key is an error that names
the dotted key and lists the valid ones, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import textwrap
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from tosscatch.errors import ConfigError
from tosscatch.io.text import read_utf8_file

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
    text = read_utf8_file(
        p, limit=MAX_CONFIG_BYTES, name=str(p), field="--config", error=ConfigError
    )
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
    coerced to the annotated field types. A number where a square gain matrix is expected
    (``[toss] K_d = 80``) means that number times the identity. Range checks are the
    dataclass's own ``validate()``, called by the scenario.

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
        elif _is_square_matrix(current) and _is_number(value):
            # a scalar gain means that scalar times identity, as control libraries read it
            n = len(current)
            scale = _coerce(value, float, dotted)
            changes[key] = tuple(
                tuple(scale if i == j else 0.0 for j in range(n)) for i in range(n)
            )
        else:
            changes[key] = _coerce(value, hints[key], dotted)
    return dataclasses.replace(defaults, **changes)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_square_matrix(value: Any) -> bool:
    """True for a tuple of equally long tuples (a gain matrix field such as ``toss.K_d``)."""
    return (
        isinstance(value, tuple)
        and len(value) > 0
        and all(isinstance(row, tuple) and len(row) == len(value) for row in value)
    )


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


def check_sections(config: Any, prefix: str = "") -> None:
    """Every nested section of ``config`` must be its dataclass, not a dict.

    ``dataclasses.replace(config, toss={"h_d": 0.6})`` puts a dict where a section belongs;
    without this check the first use of the section fails with a bare ``AttributeError``.

    Raises:
        ConfigError: naming the section, the type found and the way to override some keys.
    """
    for f in dataclasses.fields(config):
        if not callable(f.default_factory):
            continue
        expected = type(f.default_factory())
        if not dataclasses.is_dataclass(expected):
            continue
        value = getattr(config, f.name)
        dotted = f"{prefix}{f.name}"
        if not isinstance(value, expected):
            root = type(config).__name__ if not prefix else "config"
            raise ConfigError(
                dotted,
                f"must be a {expected.__name__}, got {type(value).__name__}; to change some of "
                f"its keys use apply_overrides({root}(), {{{f.name!r}: {{...}}}})",
            )
        check_sections(value, prefix=f"{dotted}.")


@dataclasses.dataclass(frozen=True)
class KeyDoc:
    """The documentation of one configuration key (one row of a scenario's table).

    Attributes:
        meaning: what the key sets, in a sentence.
        unit: its SI unit (``"-"`` for a pure number, ``""`` for a name or a flag).
        source: the paper's section it comes from, or ``"assumed: <reasoning>"`` (or
            ``"numerics: ..."`` for a solver setting).
        range: the valid values, when the scenario's range table does not hold the key.
    """

    meaning: str
    unit: str
    source: str
    range: str = ""

    @property
    def assumed(self) -> bool:
        """True when the paper does not give this value."""
        return not self.source.startswith(("Satici", "Schill"))


def config_keys(config: Any, prefix: str = "") -> list[str]:
    """The dotted names of every leaf key of a (nested) configuration dataclass."""
    keys: list[str] = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            keys += config_keys(value, f"{prefix}{f.name}.")
        else:
            keys.append(f"{prefix}{f.name}")
    return keys


def undocumented(config: Any, docs: Mapping[str, KeyDoc]) -> list[str]:
    """The keys of ``config`` that ``docs`` has no row for (must be empty)."""
    return [key for key in config_keys(config) if key not in docs]


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)  # Python's shortest round-trip repr is valid TOML (1e-05, -3.4e-05)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # an inline table, keys quoted (joint names may hold dots)
        items = ", ".join(f"{json.dumps(str(k))} = {_toml_value(v)}" for k, v in value.items())
        return "{" + (f" {items} " if items else "") + "}"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def _scalar_gain(value: Any) -> float | None:
    """``s`` when ``value`` is the square matrix ``s I``, else None."""
    if not _is_square_matrix(value):
        return None
    s = value[0][0]
    n = len(value)
    ok = all(value[i][j] == (s if i == j else 0.0) for i in range(n) for j in range(n))
    return float(s) if ok else None


def _comment_lines(key: str, doc: KeyDoc, ranges: Mapping[str, tuple[Any, Any, str]]) -> list[str]:
    span = doc.range
    if key in ranges and (not span or span.startswith("and ")):
        lo, hi, _ = ranges[key]
        whole = isinstance(lo, int) and isinstance(hi, int)
        span = (f"{lo} ... {hi}" if whole else f"[{lo:g}, {hi:g}]") + (f" {span}" if span else "")
    tag = "assumption" if doc.assumed else "paper"
    text = [
        doc.meaning + ".",
        f"unit: {doc.unit or 'none'}; valid: {span or 'see above'}.",
        f"{tag}; source: {doc.source}.",
    ]
    return [
        line
        for part in text
        for line in textwrap.wrap(part, width=96, initial_indent="# ", subsequent_indent="#   ")
    ]


def to_commented_toml(
    config: Any,
    docs: Mapping[str, KeyDoc],
    header: tuple[str, ...] = (),
    ranges: Mapping[str, tuple[Any, Any, str]] | None = None,
) -> str:
    """``config`` as a TOML document, every key preceded by its meaning, unit, range, source.

    Reading the text back with :func:`apply_overrides` onto the defaults gives ``config``
    again (floats are written in their shortest round-trip form). A square gain matrix equal
    to ``s I`` is written as the scalar ``s``.

    Raises:
        KeyError: a key of ``config`` has no row in ``docs``.
    """
    missing = undocumented(config, docs)
    if missing:
        raise KeyError(f"configuration keys without documentation: {', '.join(missing)}")
    ranges = ranges or {}
    lines = [f"# {h}" if h else "#" for h in header]

    def section(obj: Any, prefix: str) -> None:
        nested = []
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value) and not isinstance(value, type):
                nested.append((f.name, value))
                continue
            key = f"{prefix}{f.name}"
            lines.append("")
            lines.extend(_comment_lines(key, docs[key], ranges))
            gain = _scalar_gain(value)
            if value is None:  # TOML has no null: left out, the key keeps its default
                lines.append(f"# {f.name} = (not set)")
            elif gain is not None:
                lines.append("#   (a number here means that number times the identity)")
                lines.append(f"{f.name} = {_toml_value(gain)}")
            else:
                lines.append(f"{f.name} = {_toml_value(value)}")
        for name, value in nested:
            lines.extend(["", f"[{prefix}{name}]"])
            section(value, f"{prefix}{name}.")

    section(config, "")
    return "\n".join(lines) + "\n"
