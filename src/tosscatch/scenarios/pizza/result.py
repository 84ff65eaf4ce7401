"""The result of a pizza run: the phases' frozen results side by side."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from tosscatch._validate import Array
from tosscatch.robots import Robot
from tosscatch.scenarios.pizza.absorb import AbsorbResult
from tosscatch.scenarios.pizza.catch import CatchResult
from tosscatch.scenarios.pizza.config import PizzaConfig
from tosscatch.scenarios.pizza.flight import FlightResult
from tosscatch.scenarios.pizza.serialise import (
    differences_of,
    series_of,
    summary_of,
    trajectories_of,
)
from tosscatch.scenarios.pizza.statuses import RunStatus
from tosscatch.scenarios.pizza.toss import TossResult

__all__ = ["PizzaResult", "Timing"]


@dataclass(frozen=True)
class Timing:
    """Wall-clock accounting of a run (the only numbers that differ between two executions).

    ``wall_s`` and ``simulated_s`` [s]; ``seconds`` and ``shares`` per section (``toss``,
    ``flight``, ``sensing``, ``planning``, ``control``, ``dynamics``, and ``other`` in the
    shares); ``control_rate_hz`` and ``integrator`` of the catch loop.
    """

    wall_s: float
    simulated_s: float
    real_time_factor: float
    seconds: dict[str, float]
    shares: dict[str, float]
    control_rate_hz: float
    integrator: str


@dataclass(frozen=True)
class PizzaResult:
    """Outcome of :func:`~tosscatch.scenarios.pizza.run_pizza`.

    Attributes:
        status: the headline (:mod:`~tosscatch.scenarios.pizza.statuses`): ``"caught"`` only
            when every phase stayed within its model's assumptions.
        reason: a sentence explaining the status.
        config: the resolved configuration.
        robot: the arm the run used.
        toss: the toss phase's result.
        flight: the flight phase's (None when the toss did not release the dough).
        catch: the catch phase's (None when the run ended before t_f).
        timing: wall time, simulated time, real-time factor and shares per section.
        absorb: the absorb phase's executed ticks (None when it did not run; its numbers are
            ``catch.absorb``).

    The run folder's content is written from these by :mod:`~tosscatch.scenarios.pizza.serialise`
    (:meth:`summary`, :attr:`trajectories`, :attr:`series`); :meth:`write` writes the folder.
    :attr:`status` and :attr:`ok` read as on the paddle's result.
    """

    status: RunStatus
    reason: str
    config: PizzaConfig
    robot: Robot
    toss: TossResult
    flight: FlightResult | None
    catch: CatchResult | None
    timing: Timing
    absorb: AbsorbResult | None = None

    @property
    def ok(self) -> bool:
        """True when every phase succeeded and the dough was caught within the tolerances."""
        return self.status == "caught"

    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` content (without the fields the run-folder writer adds)."""
        return summary_of(self)

    @cached_property
    def trajectories(self) -> dict[str, Array]:
        """The run's time series (pizza contract of the run folder)."""
        return trajectories_of(self)

    @cached_property
    def series(self) -> dict[str, Array]:
        """The figures' time series (Satici Fig. 2a and 2b)."""
        return series_of(self)

    def write(self, folder: str | Path, *, animation: bool = True) -> Path:
        """Write the run folder (``summary.json``, ``trajectories.npz``, figures, animation).

        Returns:
            The run folder's path.

        Raises:
            OutputError: ``folder`` is not writable, or holds files that are not a tosscatch
                run folder's (they are never replaced).
        """
        from tosscatch.io.run_folder import check_writable, write_run
        from tosscatch.scenarios.pizza.serialise import figure_names, write_figures

        summary = self.summary()
        summary["figures"] = figure_names(self)
        return write_run(
            check_writable(folder, "folder"),
            scenario="pizza",
            summary=summary,
            trajectories=self.trajectories,
            figures=lambda out: write_figures(self, out),
            animation=animation,
        )

    @property
    def differences(self) -> list[str]:
        """Where and why this run differs from the paper (``differences_from_paper``)."""
        return differences_of(self)
