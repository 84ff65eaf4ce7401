"""Wall-clock accounting of a simulation loop by section (planning, control, dynamics, ...)."""

from __future__ import annotations

import time
from collections.abc import Iterable


class SectionClock:
    """Accumulates wall time per named section.

    Usage in a hot loop (no context manager, to keep the overhead at two clock reads)::

        t0 = clock.now(); ...; clock.add("control", t0)
    """

    def __init__(self, sections: Iterable[str]) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(sections, 0.0)
        self._start = time.perf_counter()

    @staticmethod
    def now() -> float:
        """The current wall-clock reading [s]."""
        return time.perf_counter()

    def add(self, section: str, since: float) -> float:
        """Charge ``now - since`` to ``section`` and return ``now``."""
        now = time.perf_counter()
        self.seconds[section] = self.seconds.get(section, 0.0) + (now - since)
        return now

    def total(self) -> float:
        """Wall time since the clock was created [s]."""
        return time.perf_counter() - self._start

    def shares(self) -> dict[str, float]:
        """Each section's share of :meth:`total` (the rest is ``"other"``)."""
        total = max(self.total(), 1e-12)
        out = {name: s / total for name, s in self.seconds.items()}
        out["other"] = max(0.0, 1.0 - sum(out.values()))
        return out
