"""Bounded reading of a user's text input (a configuration file, a plan problem on stdin).

A file the user names may be huge, binary or unreadable; each case is one named error before
any parsing, whatever the format that follows (TOML, JSON).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

__all__ = ["read_utf8", "read_utf8_file"]

ErrorType = Callable[[str, str], Exception]


def read_utf8(
    read: Callable[[int], bytes], *, limit: int, name: str, field: str, error: ErrorType
) -> str:
    """At most ``limit`` bytes from ``read(n)``, decoded as UTF-8.

    Raises:
        error(field, ...): the source cannot be read, holds more than ``limit`` bytes, or is
            not UTF-8 (the message names ``name`` and the first bad byte).
    """
    try:
        raw = read(limit + 1)
    except OSError as err:
        raise error(field, f"cannot read {name}: {err.strerror or err}") from err
    if len(raw) > limit:
        raise error(field, f"{name} is larger than {limit} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(field, f"{name} is not UTF-8 text (byte {err.start})") from err


def read_utf8_file(path: str | Path, *, limit: int, name: str, field: str, error: ErrorType) -> str:
    """:func:`read_utf8` of the file at ``path``."""

    def head(n: int) -> bytes:
        with open(path, "rb") as fh:
            return fh.read(n)

    return read_utf8(head, limit=limit, name=name, field=field, error=error)
