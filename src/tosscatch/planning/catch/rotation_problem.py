"""The rotational catch problem at a fixed catch time, input of :func:`.solve_rotation`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import PlanningError

__all__ = ["RotationProblem"]


def _array(value: object, shape: tuple[int, ...], name: str) -> Array:
    out = np.asarray(value, dtype=float)
    if out.shape != shape:
        raise PlanningError(f"rotation.{name}", f"must have shape {shape}, got {out.shape}")
    return out


@dataclass(frozen=True)
class RotationProblem:
    """Rotate the tool from its state at t = 0 to align its z-axis with the dough's normal at T.

    The planner builds it from validated inputs (:func:`tosscatch.planning.plan_catch`); the
    checks here are shapes and the weights only, as the problem is built on every replan.

    Attributes:
        R0: tool rotation at t = 0 (3, 3), tool-to-world.
        omega0: body angular velocity at t = 0 (3,) [rad/s].
        omega_dot0: body angular acceleration at t = 0 (3,) [rad/s^2].
        n: the dough's normal at the catch (3,), world, unit.
        T: catch time [s] > 0.
        alpha: jerk weight, 0 < alpha <= 1.
        beta: acceleration weight [1/s^2 relative to alpha], beta = 1 - alpha.
        omega_end_z: the tool's body angular velocity about its z-axis at T [rad/s]: 0 stops
            the tool (``stop`` mode), the dough's spin about its normal matches it
            (``matched``).
        omega_end_xy: the tool's body angular velocity across its z-axis at T (2,) [rad/s],
            in the tool's end frame (whose yaw about the normal is free): zero in ``stop``
            mode; the dough's tilt rates in its end frame for a full match
            (:func:`.rotation_matched.solve_rotation_matched` finds the yaw that makes them so).

    Raises:
        PlanningError: a wrong shape (``rotation.<field>``), T <= 0 or alpha outside (0, 1].
    """

    R0: Array
    omega0: Array
    omega_dot0: Array
    n: Array
    T: float
    alpha: float
    beta: float
    omega_end_z: float = 0.0
    omega_end_xy: Array = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "R0", _array(self.R0, (3, 3), "R0"))
        set_(self, "omega0", _array(self.omega0, (3,), "omega0"))
        set_(self, "omega_dot0", _array(self.omega_dot0, (3,), "omega_dot0"))
        set_(self, "n", _array(self.n, (3,), "n"))
        if not float(self.T) > 0.0:
            raise PlanningError("rotation.T", f"must be > 0 [s], got {self.T}")
        if not 0.0 < float(self.alpha) <= 1.0:
            raise PlanningError("rotation.alpha", f"must be in (0, 1], got {self.alpha}")
        set_(self, "T", float(self.T))
        set_(self, "alpha", float(self.alpha))
        set_(self, "beta", float(self.beta))
        set_(self, "omega_end_z", float(self.omega_end_z))
        if not math.isfinite(self.omega_end_z):
            raise PlanningError("rotation.omega_end_z", f"must be finite, got {self.omega_end_z}")
        set_(self, "omega_end_xy", _array(self.omega_end_xy, (2,), "omega_end_xy"))
        if not (math.isfinite(self.omega_end_xy[0]) and math.isfinite(self.omega_end_xy[1])):
            raise PlanningError("rotation.omega_end_xy", f"must be finite, got {self.omega_end_xy}")
