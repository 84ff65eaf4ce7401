"""The run's samples after the release, in the run folder's frames (shared by the catch's
numbers and the serialiser): dough poses, tool poses, fingertips, the dough's size."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from tosscatch._validate import Array
from tosscatch.scenarios.pizza.toss import TossResult

if TYPE_CHECKING:  # the flight phase reads fingers_in_tool: no import cycle at run time
    from tosscatch.scenarios.pizza.flight import FlightResult

__all__ = ["AfterRelease", "after_release", "fingers_in_tool"]


def fingers_in_tool(toss: TossResult) -> Array:
    """The fingertips' contact points in the tool frame (k, 3) [m], from the release pose."""
    R_t0 = toss.g_st[-1][:3, :3]
    return np.asarray((toss.finger_points_world[-1] - toss.g_st[-1][:3, 3]) @ R_t0)


@dataclass(frozen=True)
class AfterRelease:
    """The flight phase's samples after the release (the release itself is the toss's last).

    Attributes:
        t: times (N,) [s]. T_tool, T_dough: poses (N, 4, 4), world.
        fingers: fingertips (N, k, 3) [m], world. radius, thickness: the dough's (N,) [m].
    """

    t: Array
    T_tool: Array
    T_dough: Array
    fingers: Array
    radius: Array
    thickness: Array


def after_release(flight: FlightResult, fingers_tool: Array) -> AfterRelease:
    """The flight's arm and dough samples from the second on (the first is the release)."""
    sl = slice(1, None)
    t = flight.arm.t[sl]
    d = flight.dough_true
    T_dough = np.tile(np.eye(4), (len(d.t), 1, 1))
    T_dough[:, :3, :3] = d.R
    T_dough[:, :3, 3] = d.p
    T_tool = flight.arm.T_tool[sl]
    fingers = T_tool[:, None, :3, 3] + np.einsum("nij,kj->nki", T_tool[:, :3, :3], fingers_tool)
    return AfterRelease(
        t=t,
        T_tool=T_tool,
        T_dough=T_dough[sl],  # logged at the same instants as the arm samples
        fingers=fingers,
        radius=np.asarray(flight.shape.radius(t), dtype=float),
        thickness=np.asarray(flight.shape.thickness(t), dtype=float),
    )
