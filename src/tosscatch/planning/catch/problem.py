"""The catch problem (the planner's input) and the records a plan reports about itself."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

from tosscatch._validate import Array, in_range, nonnegative, positive, scalar
from tosscatch.errors import PlanningError
from tosscatch.planning.catch.approach import Approach
from tosscatch.planning.catch.flight import FlightPrediction, ToolState, Workspace

__all__ = [
    "CATCH_MODES",
    "STATUSES",
    "BoundSide",
    "CatchMode",
    "CatchProblem",
    "FailedCheck",
    "PlanStatus",
    "ReachWindow",
    "TfBound",
]

PlanStatus = Literal[
    "ok",
    "no_admissible_time",
    "unreachable",
    "solver_failed",
    "outside_envelope",
    "approach_collides",
]
STATUSES: tuple[PlanStatus, ...] = (
    "ok",
    "no_admissible_time",
    "unreachable",
    "solver_failed",
    "outside_envelope",
    "approach_collides",
)
"""Possible values of :attr:`CatchPlan.status`."""

BoundSide = Literal["none", "lower", "upper"]
CatchMode = Literal["stop", "matched"]
CATCH_MODES: tuple[CatchMode, ...] = ("stop", "matched")
"""``stop``: the tool at rest at t_f (Satici's). ``matched``: at t_f the palm moves with the
dough (velocity and acceleration of the dough's point at the tool, spin about the normal)."""


@dataclass(frozen=True)
class ReachWindow:
    """The catch times at which the arm reaches the catch pose (from its joints).

    Attributes:
        intervals: closed intervals ``(lo, hi)`` [s] on the problem's clock (``t = 0`` is
            now), increasing and disjoint.
        lower, upper: what sets each interval's lower and upper edge (one name per interval:
            ``"joint_limits"``, ``"manipulability"``, ``"joint_velocity"``, ``"torque"``;
            ``"descends"`` for the start of the sampled span, where the dough starts to fall,
            ``"span"`` for its end).
    """

    intervals: tuple[tuple[float, float], ...]
    lower: tuple[str, ...]
    upper: tuple[str, ...]

    def shifted(self, elapsed: float) -> ReachWindow:
        """The same window on a clock whose ``t = 0`` is ``elapsed`` [s] later."""
        return ReachWindow(
            tuple((lo - elapsed, hi - elapsed) for lo, hi in self.intervals),
            self.lower,
            self.upper,
        )

    def edge(self, t: float, side: str, tol: float = 1e-9) -> str:
        """The constraint of the ``side`` (``"lower"``/``"upper"``) edge at ``t``, or ``""``."""
        for (lo, hi), a, b in zip(self.intervals, self.lower, self.upper, strict=True):
            if side == "lower" and abs(t - lo) <= tol:
                return a
            if side == "upper" and abs(t - hi) <= tol:
                return b
        return ""


@dataclass(frozen=True)
class CatchProblem:
    """Everything the catch planner needs (build it, inspect it, then :func:`plan_catch`).

    Attributes:
        tool: the tool state at t = 0.
        flight: the dough's predicted flight, t = 0 is now.
        alpha: jerk weight, 0 < alpha <= 1.
        beta: acceleration weight, ``1 - alpha`` (None, the default, means exactly that; a
            value given must equal it to 1e-9).
        l_h: distance [m] >= 0 of the tool below the dough's centre of mass along its normal
            at the catch (default 0: the tool frame's origin at the centre of mass).
        workspace: optional reach ball for the catch point (None: no reach constraint).
        t_min: earliest catch time [s] > 0.
        t_max: latest catch time [s] > t_min.
        mode: the end conditions at t_f, ``"stop"`` or ``"matched"`` (:data:`CATCH_MODES`).
        approach: the hand and margin of the collision check of the approach (None: not
            checked; see :mod:`.approach`).
        reach: the catch times the arm reaches from its joints (None: not restricted;
            :mod:`.joint_window`); intersected with the other constraints' window.

    Raises:
        PlanningError: naming the field (``alpha``, ``beta``, ``l_h``, ``t_min``, ...).
    """

    tool: ToolState
    flight: FlightPrediction
    alpha: float
    beta: float | None = None
    l_h: float = 0.0
    workspace: Workspace | None = None
    t_min: float = 1e-3
    t_max: float = 3.0
    mode: CatchMode = "stop"
    approach: Approach | None = None
    reach: ReachWindow | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.tool, ToolState):
            raise PlanningError("tool", f"must be a ToolState, got {type(self.tool).__name__}")
        if not isinstance(self.flight, FlightPrediction):
            raise PlanningError(
                "dough", f"must be a FlightPrediction, got {type(self.flight).__name__}"
            )
        alpha = scalar(self.alpha, "alpha", PlanningError)
        if not 0.0 < alpha <= 1.0:
            raise PlanningError("alpha", f"must be in (0, 1], got {alpha}")
        if self.beta is not None:
            beta = in_range(self.beta, 0.0, 1.0, "beta", PlanningError)
            if abs(alpha + beta - 1.0) > 1e-9:
                raise PlanningError(
                    "beta", f"must be 1 - alpha (or left out), got {alpha} + {beta} != 1"
                )
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "beta", 1.0 - alpha)
        object.__setattr__(self, "l_h", nonnegative(self.l_h, "l_h", PlanningError))
        if self.workspace is not None and not isinstance(self.workspace, Workspace):
            raise PlanningError("workspace", "must be a Workspace (center, radius) or None")
        t_min = positive(self.t_min, "t_min", PlanningError)
        t_max = positive(self.t_max, "t_max", PlanningError)
        if t_max <= t_min:
            raise PlanningError("t_max", f"must be > t_min = {t_min}, got {t_max}")
        object.__setattr__(self, "t_min", t_min)
        object.__setattr__(self, "t_max", t_max)
        if self.mode not in CATCH_MODES:
            raise PlanningError("mode", f"must be one of {list(CATCH_MODES)}, got {self.mode!r}")
        if self.approach is not None and not isinstance(self.approach, Approach):
            raise PlanningError("approach", "must be an Approach or None")
        if self.reach is not None and not isinstance(self.reach, ReachWindow):
            raise PlanningError("reach", "must be a ReachWindow or None")

    @property
    def weights(self) -> tuple[float, float]:
        """(alpha, beta) as floats (``beta = 1 - alpha``)."""
        return self.alpha, 1.0 - self.alpha

    def catch_point(self, t: float) -> Array:
        """g(t) = p_d(t) - l_h n(t) (3,) [m], world: where the tool must be at a catch at t."""
        return self.flight.p(t) - self.l_h * self.flight.normal(t)

    def catch_velocity(self, t: float) -> Array:
        """g'(t) (3,) [m/s], world."""
        return self.flight.v(t) - self.l_h * self.flight.normal_rate(t)

    def catch_acceleration(self, t: float) -> Array:
        """g''(t) (3,) [m/s^2], world."""
        out = -self.l_h * self.flight.normal_acceleration(t)
        out[2] -= self.flight.gravity
        return out

    def end_spin(self, t: float) -> float:
        """The dough's angular velocity about its normal at t [rad/s] (its body z-rate)."""
        return float(self.flight.omega(t)[2])


@dataclass(frozen=True)
class FailedCheck:
    """Why a plan failed: the check, the value it found and the tolerance it needed.

    Attributes:
        check: the check's name (a residual key of :func:`plan_catch`, or ``"descends"``,
            ``"workspace"``, ``"rotation_end_residual"``, ``"translation_finite"``,
            ``"clearance"``).
        value: what was found (units of the check; nan when not a number).
        tolerance: the limit it had to meet (same units).
        detail: one sentence with both, in words.
    """

    check: str
    value: float
    tolerance: float
    detail: str

    def __str__(self) -> str:
        return self.detail


@dataclass(frozen=True)
class TfBound:
    """Which constraint, if any, holds the catch time at an edge of the admissible window.

    Attributes:
        side: ``"none"`` (t_f is a stationary point of J inside the window), ``"lower"`` or
            ``"upper"`` (t_f is that edge of its window interval).
        constraint: what sets that edge: ``"t_min"``, ``"descends"`` (the dough's vertical
            velocity changes sign: before it the dough rises), ``"workspace"`` (the catch point
            crosses the reach ball's surface), ``"t_max"``, ``"clearance"`` (the approach's
            collision check, :mod:`.approach`, cuts off the times beyond); ``""`` for
            ``"none"``.
        t_f_stationary: the stationary point [s] of J(t_f) on [t_min, t_max] with the descent
            and reach constraints left out (equal to t_f for ``"none"``; nan when J has no
            stationary minimum there).
    """

    side: BoundSide
    constraint: str
    t_f_stationary: float

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (nan as None)."""
        t = self.t_f_stationary
        return {
            "side": self.side,
            "constraint": self.constraint,
            "t_f_stationary": float(t) if math.isfinite(t) else None,
        }


_T = TypeVar("_T")


def frozen_record(cls: type[_T], fields: dict[str, Any]) -> _T:
    """An instance of the frozen dataclass ``cls`` holding ``fields`` (every field, defaults
    included), built without its ``__init__``.

    A frozen dataclass sets each field through ``object.__setattr__`` (about 0.1 us a field):
    for the planner's results (a dozen fields each, four per plan) that is a tenth of a
    translation plan's time. For the solver's own values only (nothing is checked or
    converted); ``tests/planning/test_fast_planners.py`` checks that the records of a plan
    have exactly their class's fields.
    """
    record = object.__new__(cls)
    object.__setattr__(record, "__dict__", fields)
    return record
