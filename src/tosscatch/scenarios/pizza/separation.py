"""The hand's separation from a dough it has just released (before the first catch plan).

A planned toss brakes the hand at ``-(1 + brake_margin) g`` along the dough's normal right
after the release (:mod:`tosscatch.planning.toss.release`); relative to the ballistic dough
the hand then falls away at ``brake_margin g``. The flight phase keeps that brake, as a
reference for the catching controller, until the hand is the approach margin below the
dough,

    s_m = sqrt(2 margin / (brake_margin g))               [s]   (0.071 s for 5 mm at 0.2),

and on to ``DEPTH`` margins below, ``s = sqrt(DEPTH) s_m`` (0.076 s); the first catch plan
starts from the brake's state at ``t_r + s``, so that its approach check
(:mod:`tosscatch.planning.catch.approach`) holds the margin from its first sample on.
``s`` is the **start window** of the executed clearance check (:mod:`.catch`): the
fingertips leave the release on the dough's lower face (clearance 0), and no brake the toss
planned opens the margin sooner than ``s_m``, so within it the hand must only stay out of the
dough (clearance >= 0), and from its end on keep the margin. (From ``s_m`` to ``s`` the
executed brake is the margin below less its tracking error: 4.97 mm on seeds 0-9.)

Measured under perturbed releases (runs 0-19 of ``examples/campaign_robustness.toml``):
against the dough's flight integrated from the tracked release at 0.1 ms steps with its air,
the executed hand is out of the dough on every tick of the start window, 2.69-2.87 um below
at the first tick, and falls behind at the margin within its tracking error
(``tests/scenarios/test_brake_release_gap.py``); the hand's acceleration along the normal is
-11.75 m/s^2 (-(1 + 0.2) g) from the first tick. The overlaps the catch phase judged there
(down to -0.12 mm, 13 of the 20 runs) were its logged dough between camera instants, first
order in orientation, which is up to 0.2 mm off at the rim of the spinning, tilting disc.

Why ``DEPTH = 1.15`` with the landing (:mod:`.landing`, the default). The landing moves the
contact after the plan's end: the plan ends matched a gap below the dough and the hand then
closes it, so the plan's cubic approach no longer ends at the dough and the deep start it
needed (below) only shortens the plan. The window from the joints ends at the arm's speed
limits, so every millisecond of brake is taken from the plan, which must bring the hand from
the brake to the dough's full motion: at 1.6 it had 34 ms on the default run and the wrist
was not yet on the dough's spin when the fingertips touched (relative spin -1.15 rad/s on seed
0 and 2.6 rad/s on seed 8, slip at the touch 0.13 and 0.20 m/s). Measured over seeds 0-9 with
the landing: at ``DEPTH = 1.0`` the brake ends 4.97 mm below (its tracking error), inside the
5 mm margin, and every seed is ``collided``; at 1.15 the same six seeds are caught as at 1.6,
the relative spin at contact is -0.14 to -0.84 rad/s on every seed (1.6: two seeds beyond 1
rad/s), the slip at the first touch 0.016-0.100 m/s (1.6: up to 0.22) and the relative
velocity 0.048-0.103 m/s (1.6: 0.038-0.10); the other four seeds exceed the joint speed
limits in a long landing at both depths.

Why brake past the margin without the landing (``catch.landing = "off"``:
``DEPTH_NO_LANDING = 1.6``, chosen from the measurements below). The matched
approach ends with the tool's position, velocity and acceleration relative to the catch point
all zero, and the catch point's jerk is about zero (ballistic), so the gap closes like a
cubic in the time to contact ``tau`` and is set by where the plan starts: from the margin
itself (``DEPTH = 1``), the plan's relative motion is close to the quintic from ``(-margin,
-b g s_m, -b g)`` to rest in the remaining 98 ms, which is never more than about 7 mm below
and 5.1 mm below at ``tau = 50 ms`` (``catch.contact_window``); the fingertips 90 mm out
lose about 2 mm more to the tilt between the planned rotation and the dough's normal, so the
default run's executed clearance was 3.10 mm at the window's edge. A deeper start scales that
cubic. On the default run (seed 0) the executed clearance from the brake's end until the
window is 7.84 mm at ``DEPTH = 1.6`` (8.83 mm at 1.8, 9.77 mm at 2.0), the relative velocity
at contact 0.0601 m/s (0.0603 at 1.0, 0.0603 at 1.8, 0.0605 at 2.0), the relative spin
-0.26 rad/s (-0.14 at 1.0, -0.41 at 2.0). Over seeds 0-9 at 1.6 the clearance is 7.83-7.96
mm (2.65-4.55 mm at 1.0, 5.04-6.41 mm at 1.3), the relative velocity changes by -0.0004 to
+0.0010 m/s, the relative spin is -0.24 to -0.36 rad/s (-0.12 to -0.24 at 1.0), the peak
joint velocity from release to contact stays 0.936 of its limit (the toss's) and the peak
torque rises from 0.07-0.09 to 0.12-0.15 of its limit. 1.6 holds the margin with 2.8 mm to
spare (the fingertips' tilt varies with the seed) for at most 0.001 m/s of relative velocity.

The alternatives. A stated relative approach acceleration ``a_n`` along the normal at
contact cannot open the gap from below: with ``e(T) = e'(T) = 0`` the gap before contact is
``-a_n tau^2 / 2`` along the normal, below the dough only for ``a_n < 0``, i.e. a hand that
falls away from the dough at contact (a pulling, negative normal force when the absorb
starts); with ``a_n > 0`` the hand comes from above, through the dough. An approach waypoint
needs a two-piece solution of the free-final-time problem, which the deeper start makes
unnecessary here.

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

__all__ = ["DEPTH", "DEPTH_NO_LANDING", "SeparationBrake", "separation_time"]

DEPTH = 1.15  # [margins] the brake's depth below the dough (module docstring: measured)
DEPTH_NO_LANDING = 1.6  # [margins] the same without the landing (module docstring)


def separation_time(margin: float, gravity: float, brake_margin: float) -> float:
    """``sqrt(2 margin / (brake_margin g))`` [s] (module docstring)."""
    return math.sqrt(2.0 * margin / (brake_margin * gravity))


@dataclass(frozen=True)
class SeparationBrake:
    """The hand's constant-acceleration brake from the release (module docstring).

    Attributes:
        start: the tool at the release (world position, velocity, acceleration; body spin).
        t_release: the release time [s]. duration: ``s`` [s] (to ``DEPTH`` margins).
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
        brake_margin: float, margin: float, depth: float = DEPTH,
    ) -> SeparationBrake:  # fmt: skip
        """The brake along the dough's release normal from ``tool``, turning with ``dough``
        (its prediction from the release, ``t = 0`` there), to ``depth`` margins below."""
        a = -(1.0 + brake_margin) * gravity * dough.normal(0.0)
        start = ToolState(tool.p, tool.v, a, tool.R, tool.omega, np.zeros(3))
        duration = separation_time(depth * margin, gravity, brake_margin)
        return SeparationBrake(start, t_release, duration, dough, dough.R0.T @ tool.R)

    def _motion(self, tau: float) -> tuple[Array, Array, Array, Array, Array]:
        """Position, velocity, orientation, body angular velocity and its rate at ``tau``."""
        s, f, X = self.start, self.dough, self.R_dough_tool
        p = s.p + s.v * tau + 0.5 * s.a * tau * tau
        w = f.omega(tau)  # the dough's body rate turns by -beta(tau) about body z
        return p, s.v + s.a * tau, f.R(tau) @ X, X.T @ w, X.T @ f.omega_rate(tau)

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
