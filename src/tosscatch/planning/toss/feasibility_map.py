"""What can this arm toss? The planned toss over a grid of apex heights and revolutions.

Each cell plans the toss to ``desired_release_twist(h_d, n_d) + perturbation``
(:func:`~tosscatch.bodies.projectile.desired_release_twist`) with :func:`~.plan.plan_toss`
and records its verdict: feasible (status ``ok``) or not, ``mu_required``, the limiting
constraint and the planned duration.

A cell is planned as the pizza run plans its toss (``scenarios.pizza.planned_toss``): at the
control rate (``rate``, 1 kHz, every constraint checked at every tick), with the run's search
(``search_samples`` 24 per phase, ``duration_rtol`` 0.05) and from cold. So a cell marked
feasible is a plan the run makes and finds within its limits, not a neighbour of one. Why
not a cheaper map: the search evaluates durations on a few samples and the final plan is
checked densely; a different search (more samples, a tighter tolerance, a warm start from
the neighbouring cell) stops at other durations, and at a cell near the boundary those
differ in their verdict. Measured on RoDyMan with the default noise at (0.05 m, 1.5 rev):
the former map (250 Hz, 40 samples, tolerance 0.02, warm-started) found a plan at 0.976 of
joint 3's speed limit, the run's search a plan at 1.056 of it (1.056 at 250 Hz too: the rate
was not the cause). The cost on the 54-cell default grid of ``examples/arm_table.py``: 29 s
before, 36 s now (one run each on a loaded 2-core machine). ``warm_start=True`` brackets
each cell's search with the previous cell's durations (cells in snake order; 30 s on that
grid): cheaper, but then a cell's verdict is no longer the run's.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from tosscatch import _validate as v
from tosscatch.bodies.dough import Dough
from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.errors import PlanningError
from tosscatch.grasp import Grasp
from tosscatch.planning.toss.plan import TossPlan, plan_toss
from tosscatch.planning.toss.problem import TossProblem
from tosscatch.planning.toss.release import BRAKE_MARGIN, FINGER_OPENING_TIME
from tosscatch.robots import Robot

__all__ = ["MapRow", "toss_feasibility_map"]

_MAX_CELLS = 400  # a bound on the map's run time (each cell is a plan of a few tenths of a second)


@dataclass(frozen=True)
class MapRow:
    """One cell of the map.

    Attributes:
        h_d: apex height above the release [m]. n_d: revolutions [-].
        feasible: the plan's status is ``ok``. status: the plan's status.
        limiting: the constraint nearest to (or beyond) its limit.
        mu_required: [-] (None when no finger forces exist).
        duration: planned toss duration [s]. spin_duration, launch_duration: [s].
        usage_friction, usage_position, usage_velocity, usage_torque: peak ratios [-].
        min_clearance_after_release: [m].
    """

    h_d: float
    n_d: float
    feasible: bool
    status: str
    limiting: str
    mu_required: float | None
    duration: float
    spin_duration: float
    launch_duration: float
    usage_friction: float
    usage_position: float
    usage_velocity: float
    usage_torque: float
    min_clearance_after_release: float

    @classmethod
    def of(cls, h_d: float, n_d: float, plan: TossPlan) -> MapRow:
        u = plan.usage
        mu = plan.mu_required
        return cls(
            h_d=h_d, n_d=n_d, feasible=plan.status == "ok", status=plan.status,
            limiting=plan.limiting, mu_required=mu if math.isfinite(mu) else None,
            duration=plan.duration, spin_duration=plan.spin_duration,
            launch_duration=plan.launch_duration, usage_friction=u["friction"],
            usage_position=u["position"], usage_velocity=u["velocity"],
            usage_torque=u["torque"],
            min_clearance_after_release=plan.release.min_clearance_after_release,
        )  # fmt: skip


def toss_feasibility_map(
    robot: Robot,
    heights: Sequence[float],
    revolutions: Sequence[float],
    *,
    dough: Dough,
    grasp: Grasp,
    q0: Any,
    mu: float,
    torsional_friction: float,
    perturbation: Any = (0.0,) * 6,
    min_normal_force: float = 0.0,
    gravity: float = 9.81,
    rate: float = 1000.0,
    search_samples: int = 24,
    duration_rtol: float = 0.05,
    brake_margin: float = BRAKE_MARGIN,
    finger_opening_time: float = FINGER_OPENING_TIME,
    warm_start: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> list[MapRow]:
    """Plan the toss at every ``(h_d, n_d)`` (module docstring); rows in grid order.

    ``rate``, ``search_samples``, ``duration_rtol``, ``brake_margin`` and
    ``finger_opening_time`` are the plan's (:class:`~.problem.TossProblem`); their defaults
    are the pizza run's (module docstring), so a caller whose run changes one passes it.
    ``warm_start``: start each cell's search from the previous cell's durations (cheaper; the
    verdict of a boundary cell may then differ from the run's). ``progress(done, cells)`` is
    called after each cell.

    Raises:
        PlanningError: an empty grid, more than 400 cells, a height <= 0 or revolutions < 0,
            or any problem field out of range (named as in :class:`~.problem.TossProblem`).
    """
    hs = [v.positive(h, "heights", PlanningError) for h in heights]
    ns = [v.nonnegative(n, "revolutions", PlanningError) for n in revolutions]
    if not hs or not ns or len(hs) * len(ns) > _MAX_CELLS:
        raise PlanningError(
            "heights", f"and revolutions must give 1-{_MAX_CELLS} cells, got {len(hs) * len(ns)}"
        )
    dV = v.vector(perturbation, 6, "perturbation", PlanningError)
    base = TossProblem(
        robot, dough, grasp, q0, desired_release_twist(hs[0], ns[0], gravity) + dV, mu=mu,
        torsional_friction=torsional_friction, min_normal_force=min_normal_force,
        gravity=gravity, rate=rate, search_samples=search_samples,
        duration_rtol=duration_rtol, brake_margin=brake_margin,
        finger_opening_time=finger_opening_time,
    )  # fmt: skip
    rows: dict[tuple[int, int], MapRow] = {}
    previous: TossPlan | None = None
    for i, h in enumerate(hs):
        order = range(len(ns)) if i % 2 == 0 else range(len(ns) - 1, -1, -1)
        for j in order:
            V = desired_release_twist(h, ns[j], gravity) + dV
            problem = dataclasses.replace(base, V_release=V)
            ok = warm_start and previous is not None and previous.status == "ok"
            warm = previous if ok else None
            plan = plan_toss(problem, warm_start=warm)
            rows[(i, j)] = MapRow.of(h, ns[j], plan)
            previous = plan
            if progress is not None:
                progress(len(rows), len(hs) * len(ns))
    return [rows[(i, j)] for i in range(len(hs)) for j in range(len(ns))]
