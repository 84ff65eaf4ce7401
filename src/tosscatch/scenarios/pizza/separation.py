"""The hand's separation from a dough it has just released (before the first catch plan).

A planned toss brakes the hand at ``-(1 + brake_margin) g`` along the dough's normal right
after the release (:mod:`tosscatch.planning.toss.release`); relative to the ballistic dough
the hand then falls away at ``brake_margin g``. The flight phase keeps that brake, as a
reference for the catching controller, until the hand is the approach margin below the
dough,

    s = sqrt(2 margin / (brake_margin g))                 [s]   (0.071 s for 5 mm at 0.2),

and the first catch plan starts from the brake's state at ``t_r + s``, so that its approach
check (:mod:`tosscatch.planning.catch.approach`) can hold the margin from its first sample
on. That time is the **start window** of the executed clearance check
(:mod:`.catch`): the fingertips leave the release on the dough's lower face (clearance 0), and
no brake the toss planned opens the margin sooner, so within it the hand must only stay out
of the dough (clearance >= 0), and from its end on keep the margin.

The brake's position is ``p0 + v0 tau + a tau^2 / 2``. Its orientation turns with the dough,
``R_tool(tau) = R_dough(tau) R_dough(0)^T R_tool(0)`` on the torque-free closed form through
the release state (:class:`~tosscatch.planning.FlightPrediction`), so the palm stays
parallel to the dough's lower face. Why: the dough's normal precesses (a flat disc at
49 rad/s precesses at about 98 rad/s about its momentum) while a hand spinning on at the
release's constant body angular velocity turns its z-axis about another axis; on the default
run the two drifted 1.3 degrees apart in 37 ms, which at the fingertips' 90 mm radius is
2.1 mm, more than the brake's 1.3 mm of separation by then (finger 3 was 0.75 mm inside the
dough, 50 ticks; the tracking error was below 0.01 mm). Spinning with the dough also keeps
its spin on the hand, where the matched catch needs it at contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.control.catch import CatchReference
from tosscatch.lie import fast
from tosscatch.planning import FlightPrediction, ToolState

__all__ = ["SeparationBrake", "separation_time"]


def separation_time(margin: float, gravity: float, brake_margin: float) -> float:
    """``sqrt(2 margin / (brake_margin g))`` [s] (module docstring)."""
    return math.sqrt(2.0 * margin / (brake_margin * gravity))


@dataclass(frozen=True)
class SeparationBrake:
    """The hand's constant-acceleration brake from the release (module docstring).

    Attributes:
        start: the tool at the release (world position, velocity, acceleration; body spin).
        t_release: the release time [s]. duration: ``s`` [s].
        dough: the dough's torque-free flight from the release (its ``t = 0``).
        R_dough_tool: the tool's orientation in the dough's frame at the release (3, 3).
    """

    start: ToolState
    t_release: float
    duration: float
    dough: FlightPrediction
    R_dough_tool: Array

    @staticmethod
    def of(
        tool: ToolState, dough: FlightPrediction, t_release: float, gravity: float,
        brake_margin: float, margin: float,
    ) -> SeparationBrake:  # fmt: skip
        """The brake along the dough's release normal from ``tool``, turning with ``dough``
        (its prediction from the release, ``t = 0`` there)."""
        a = -(1.0 + brake_margin) * gravity * dough.normal(0.0)
        start = ToolState(tool.p, tool.v, a, tool.R, tool.omega, np.zeros(3))
        duration = separation_time(margin, gravity, brake_margin)
        return SeparationBrake(start, t_release, duration, dough, dough.R0.T @ tool.R)

    def _motion(self, tau: float) -> tuple[Array, Array, Array, Array, Array]:
        """Position, velocity, orientation, body angular velocity and its rate at ``tau``."""
        s, f, X = self.start, self.dough, self.R_dough_tool
        p = s.p + s.v * tau + 0.5 * s.a * tau * tau
        w = f.omega(tau)  # the dough's body rate turns by -beta(tau) about body z
        rate = (1.0 - f.inertia_z / f.inertia_xy) * float(f.omega0[2])  # d beta / d tau
        dw = rate * np.array([w[1], -w[0], 0.0])
        return p, s.v + s.a * tau, f.R(tau) @ X, X.T @ w, X.T @ dw

    def reference(self, t: float) -> CatchReference:
        """The controller's reference at scenario time ``t`` [s] (pose, body twist, its rate)."""
        p, v, R, w, dw = self._motion(t - self.t_release)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        v_body = R.T @ v
        dv_body = R.T @ self.start.a - fast.cross(w, v_body)  # d(R^T v)/dt
        return CatchReference(T, np.concatenate((v_body, w)), np.concatenate((dv_body, dw)))

    def end_state(self) -> ToolState:
        """The tool at the brake's end, the first catch plan's initial state."""
        p, v, R, w, dw = self._motion(self.duration)
        return ToolState(p, v, self.start.a, R, w, dw)
