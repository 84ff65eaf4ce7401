"""The approach without collision: the hand's clearance below the dough before contact.

On the plan's samples from its start to ``contact_window`` before t_f, every hand point (the
fingertips and points of the palm disc, given in the tool frame) is placed by the planned tool
pose and its clearance below the predicted dough's lower face along the dough's normal is
measured (:func:`tosscatch.grasp.hand_clearance`: ``n . (c - p) - h / 2`` while the point is
under the disc). The plan's ``min_clearance_before_contact`` is the least of them; a plan
whose clearance is below ``margin`` collides with the dough on its way (the planner then
looks for another admissible t_f, :func:`.plan.plan_catch`). The final ``contact_window`` is
left out: there the hand is meant to meet the dough (the fingertips reach its lower face at
t_f by design).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from tosscatch._validate import Array, nonnegative, positive
from tosscatch.errors import PlanningError
from tosscatch.grasp import hand_clearance

if TYPE_CHECKING:
    from tosscatch.planning.catch.plan import CatchPlan

__all__ = ["Approach", "ApproachClearance", "approach_clearance"]

_PALM_RIM_POINTS = 12


@dataclass(frozen=True)
class Approach:
    """The hand, the dough's disc and the margin of the approach check.

    Attributes:
        fingertips_tool: fingertip points (k, 3) [m] in the tool frame (as the catch
            scenario's ``finger_points_tool``).
        palm_radius: radius [m] >= 0 of the palm disc in the tool's xy-plane about its
            origin (checked at its centre and 12 points of its rim).
        dough_radius: the dough disc's radius [m] > 0.
        dough_thickness: its thickness [m] > 0.
        margin: the least clearance [m] >= 0 the hand must keep before contact.
        contact_window: the final approach [s] >= 0 before t_f left out of the check.
        start_window: the first seconds [s] >= 0 of the plan left out (0: checked from its
            start; at a release the fingers still touch the dough's face and leave it).
        samples: number of plan samples checked, 2 <= samples <= 10,000.

    Raises:
        PlanningError: naming ``approach.<field>``.
    """

    fingertips_tool: Array
    palm_radius: float
    dough_radius: float
    dough_thickness: float
    margin: float = 0.005
    contact_window: float = 0.02
    samples: int = 101
    start_window: float = 0.0

    def __post_init__(self) -> None:
        tips = np.array(self.fingertips_tool, dtype=float)
        if tips.ndim != 2 or tips.shape[1] != 3 or not np.all(np.isfinite(tips)):
            raise PlanningError(
                "approach.fingertips_tool", f"must be finite (k, 3), got {tips.shape}"
            )
        tips.flags.writeable = False
        set_ = object.__setattr__
        set_(self, "fingertips_tool", tips)
        set_(
            self,
            "palm_radius",
            nonnegative(self.palm_radius, "approach.palm_radius", PlanningError),
        )
        for name in ("dough_radius", "dough_thickness"):
            set_(self, name, positive(getattr(self, name), f"approach.{name}", PlanningError))
        set_(self, "margin", nonnegative(self.margin, "approach.margin", PlanningError))
        window = nonnegative(self.contact_window, "approach.contact_window", PlanningError)
        set_(self, "contact_window", window)
        start = nonnegative(self.start_window, "approach.start_window", PlanningError)
        set_(self, "start_window", start)
        if not isinstance(self.samples, int) or not 2 <= self.samples <= 10_000:
            raise PlanningError(
                "approach.samples", f"must be an int in [2, 10000], got {self.samples!r}"
            )

    def points_tool(self) -> Array:
        """The checked hand points (P, 3) [m], tool frame: fingertips, palm centre, palm rim."""
        phi = np.linspace(0.0, 2.0 * math.pi, _PALM_RIM_POINTS, endpoint=False)
        rim = self.palm_radius * np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
        return np.concatenate([self.fingertips_tool, np.zeros((1, 3)), rim])


@dataclass(frozen=True)
class ApproachClearance:
    """The hand's clearance below the dough on a plan's approach.

    Attributes:
        minimum: the least clearance [m] from the plan's start (after ``start_window``) to
            ``contact_window`` before t_f (+inf: no hand point ever under the disc, or a plan
            shorter than ``contact_window``: all of it is the final approach).
        time: when [s] (plan clock; nan for +inf).
        point: which point: ``"finger <i>"`` (1-based), ``"palm"`` or ``"palm rim"`` (``""``).
        margin: the required clearance [m].
    """

    minimum: float
    time: float
    point: str
    margin: float

    @property
    def ok(self) -> bool:
        """The hand keeps at least the margin."""
        return self.minimum >= self.margin

    def to_dict(self) -> dict[str, object]:
        finite = math.isfinite(self.minimum)
        return {
            "min_clearance_before_contact": self.minimum if finite else None,
            "time": self.time if finite else None,
            "point": self.point,
            "margin": self.margin,
            "ok": self.ok,
        }


def approach_clearance(plan: CatchPlan, approach: Approach) -> ApproachClearance:
    """The clearance of the hand on ``plan``'s samples against its predicted flight.

    Raises:
        PlanningError: the plan failed (it has no samples).
    """
    t_end = plan.t_f - approach.contact_window
    if t_end < 0.0:  # the whole plan is in the contact window: nothing before it to check
        return ApproachClearance(math.inf, math.nan, "", approach.margin)
    times = np.linspace(min(approach.start_window, t_end), t_end, approach.samples)
    s = plan.sample_many(times)
    pts = approach.points_tool()
    points_world = s.p_world[:, None, :] + np.einsum("nij,kj->nki", s.R_world_tool, pts)
    flight = plan.problem.flight
    T_dough = np.zeros((len(times), 4, 4))
    T_dough[:, :3, 3] = flight.p_many(times)
    T_dough[:, :3, :3] = np.stack([flight.R(float(t)) for t in times])
    T_dough[:, 3, 3] = 1.0
    n = len(times)
    r, h = np.full(n, approach.dough_radius), np.full(n, approach.dough_thickness)
    c = hand_clearance(T_dough, r, h, points_world)
    if c.index < 0:
        return ApproachClearance(math.inf, math.nan, "", approach.margin)
    k = len(approach.fingertips_tool)
    name = f"finger {c.point + 1}" if c.point < k else ("palm" if c.point == k else "palm rim")
    return ApproachClearance(c.minimum, float(times[c.index]), name, approach.margin)
