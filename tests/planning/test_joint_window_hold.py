"""The catch window that leaves room for a landing (``JointReach.hold``).

A catch time ``T`` is admissible with a hold ``h`` when the catch pose is reached at ``T`` and
at ``T + h``. Checked against the brute-force admissibility of ``test_joint_window`` (IK from
many seeds, thresholds recomputed there) on a grid, away from the window's edges by twice
the distance within which ``test_joint_window`` allows the two to disagree.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from test_joint_window import REACH, _admissible, problem, robot  # noqa: F401 (fixtures)

from tosscatch.planning.catch.joint_window import joint_window
from tosscatch.robots import rodyman_home_configuration

HOLD = 0.04  # [s] half the test window (82 ms, its upper edge the joint velocity)


def _inside(intervals, T: float, pad: float) -> bool:  # type: ignore[no-untyped-def]
    return any(lo + pad <= T <= hi - pad for lo, hi in intervals)


def _near_edge(intervals, T: float, pad: float) -> bool:  # type: ignore[no-untyped-def]
    return any(abs(T - e) < pad for iv in intervals for e in iv)


def test_a_held_window_needs_the_pose_after_the_hold(robot, problem) -> None:  # type: ignore[no-untyped-def]  # noqa: F811
    held = joint_window(robot, problem, rodyman_home_configuration(), replace(REACH, hold=HOLD))
    free = joint_window(robot, problem, rodyman_home_configuration(), REACH)
    assert free.intervals and held.intervals
    pad = REACH.step / 5  # twice test_joint_window's bound of a disagreement near an edge
    lo, hi = free.intervals[0][0], free.intervals[-1][1]  # from the descent (by design)
    checked = {True: 0, False: 0}
    for T in np.linspace(lo, hi, 21):
        if _near_edge(held.intervals, float(T), pad):
            continue
        both = _admissible(robot, problem, float(T)) and _admissible(robot, problem, T + HOLD)
        assert both == _inside(held.intervals, float(T), 0.0), T
        checked[both] += 1
    assert checked[True] >= 2 and checked[False] >= 2, checked  # both kinds of catch time
    # the hold only removes catch times
    for a, b in held.intervals:
        assert any(c - 1e-9 <= a and b <= d + 1e-9 for c, d in free.intervals)


def test_a_hold_that_depends_on_the_catch_time(robot, problem) -> None:  # type: ignore[no-untyped-def]  # noqa: F811
    """``hold`` as a function of ``T`` (the landing's room from the estimate at ``T``): the
    pose must be reached at ``T + hold(T)``, against the same brute force."""
    free = joint_window(robot, problem, rodyman_home_configuration(), REACH)
    lo, hi = free.intervals[0][0], free.intervals[-1][1]

    def hold(T: float) -> float:  # from HOLD / 2 at the window's start to 3 HOLD / 2 at its end
        return HOLD * (0.5 + (T - lo) / (hi - lo))

    held = joint_window(robot, problem, rodyman_home_configuration(), replace(REACH, hold=hold))
    assert held.intervals
    pad = REACH.step / 5
    checked = {True: 0, False: 0}
    for T in np.linspace(lo, hi, 21):
        if _near_edge(held.intervals, float(T), pad):
            continue
        both = _admissible(robot, problem, float(T)) and _admissible(
            robot, problem, T + hold(float(T))
        )
        assert both == _inside(held.intervals, float(T), 0.0), T
        checked[both] += 1
    assert checked[True] >= 2 and checked[False] >= 2, checked
