"""The exception hierarchy: one root, one misuse class per subpackage.

Policy: exceptions are for misuse — bad input, an unwritable folder, a solver
that cannot even be set up. Expected outcomes of a well-posed request (no admissible catch
time, limits violated, a dough that cannot be caught) are statuses inside result objects.
Errors raised by third-party back ends are re-raised as ours with ``from err``.

Every :class:`InputError` names the offending field and, where there is one, the valid range,
so that a message reads ``"alpha: must be in (0, 1], got 1.5"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


class TossCatchError(Exception):
    """Root of every exception raised by tosscatch."""


class InputError(TossCatchError, ValueError):
    """An input is malformed or out of range.

    Attributes:
        field: dotted name of the offending input (``"tool.R"``, ``"--out"``, ``"q"``).
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.detail = message
        super().__init__(f"{field}: {message}")


class LieError(InputError):
    """Misuse of :mod:`tosscatch.lie` (wrong shape, not a rotation, ...)."""


class RobotError(InputError):
    """Misuse of :mod:`tosscatch.robots` (bad model data, unknown frame, missing URDF, ...)."""


class BodyError(InputError):
    """Misuse of :mod:`tosscatch.bodies` (non-positive mass or shape, bad state, ...)."""


class EstimationError(InputError):
    """Misuse of :mod:`tosscatch.estimation` (non-finite measurement, time going back, ...)."""


class GraspError(InputError):
    """Misuse of :mod:`tosscatch.grasp` (finger layout that does not fix the dough, ...)."""


class PlanningError(InputError):
    """Misuse of :mod:`tosscatch.planning` (alpha out of range, bad tool state, ...)."""


class RedundancyError(InputError):
    """Misuse of :mod:`tosscatch.redundancy` (inconsistent limits, start out of reach, ...)."""


class ControlError(InputError):
    """Misuse of :mod:`tosscatch.control` (gains not positive definite, ...)."""


class SimulationError(InputError):
    """Misuse of :mod:`tosscatch.sim` (non-positive time step, ...)."""


class ConfigError(InputError):
    """A scenario configuration has an unknown key or a value out of range."""


class CampaignError(InputError):
    """Misuse of :mod:`tosscatch.campaigns` (bad spec, unreachable scheduler, ...)."""


class VizError(InputError):
    """A run folder cannot be visualised (missing key, unknown scenario, ...)."""


class ValidationError(InputError):
    """A run folder cannot be validated (not a tosscatch run, missing data, no MuJoCo, ...)."""


class OutputError(TossCatchError):
    """An output location cannot be written."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class SolverError(TossCatchError):
    """A solver could not be set up or failed in a way that is not an expected outcome.

    Attributes:
        problem: the problem that was being solved (for inspection).
        residuals: residuals recomputed independently of the solver, by name.
    """

    def __init__(
        self, message: str, *, problem: Any = None, residuals: Mapping[str, float] | None = None
    ) -> None:
        self.problem = problem
        self.residuals = dict(residuals or {})
        super().__init__(message)
