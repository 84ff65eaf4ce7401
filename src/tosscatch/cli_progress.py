"""Progress on stderr for long commands (the library itself never prints)."""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TextIO


class Progress:
    """A one-line progress indicator: ``with Progress("catch", total=N) as p: p.update(k)``.

    On a terminal the line is redrawn in place; otherwise (CI logs, pipes) it prints at most
    one line per ``interval`` seconds and a final line, so logs stay short.
    """

    def __init__(
        self,
        label: str,
        total: float | None = None,
        *,
        stream: TextIO | None = None,
        interval: float = 1.0,
    ) -> None:
        self.label = label
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._t0 = time.perf_counter()
        self._last = -float("inf")
        self._value: float = 0.0

    def __enter__(self) -> Progress:
        self._t0 = time.perf_counter()
        return self

    def _line(self) -> str:
        elapsed = time.perf_counter() - self._t0
        if self.total:
            share = min(1.0, self._value / self.total)
            return f"{self.label}: {100 * share:5.1f} % ({elapsed:.1f} s)"
        return f"{self.label}: {self._value:g} ({elapsed:.1f} s)"

    def update(self, value: float, note: str = "") -> None:
        """Report progress ``value`` (same unit as ``total``) with an optional note."""
        self._value = value
        now = time.perf_counter()
        if now - self._last < (0.1 if self._tty else self.interval):
            return
        self._last = now
        text = self._line() + (f" {note}" if note else "")
        if self._tty:
            self.stream.write("\r" + text.ljust(70))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        status = "done" if exc_type is None else "failed"
        if self.total and exc_type is None:
            self._value = self.total
        text = f"{self._line()} {status}"
        self.stream.write(("\r" + text.ljust(70) + "\n") if self._tty else text + "\n")
        self.stream.flush()
