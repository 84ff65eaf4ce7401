"""The dough: a variable-inertia rigid body and its free flight (Satici Sec. IV-A, IV-B).

- :class:`Dough`, :class:`DoughState` and the shape laws (:class:`ConstantShape`,
  :class:`SpinStretchShape`, :class:`MeasuredShape`).
- Dynamics: :func:`body_dynamics` (eqs. (6)-(7)), :meth:`Dough.mass_matrix` and
  :meth:`Dough.bias_wrench` (eq. (9)), :func:`euler_poincare_lhs`.
- Free flight: :func:`predict` / :func:`predict_many` (closed form) and
  :func:`simulate_flight` (RKMK4 on SO(3) x R^3).
- Air: :class:`DiscAerodynamics` (drag, lift and moment of a thin spinning disc) and
  :func:`aero_wrench` (its body wrench for :func:`simulate_flight`).
- Table I: :func:`time_of_flight`, :func:`apex_height`, :func:`revolutions`,
  :func:`desired_release_twist`.
"""

from tosscatch.bodies.aero import DiscAerodynamics, aero_wrench
from tosscatch.bodies.dough import (
    GRAVITY,
    Dough,
    DoughState,
    body_dynamics,
    euler_poincare_lhs,
)
from tosscatch.bodies.flight import (
    DoughTrajectory,
    FlightTrajectory,
    InertialBody,
    predict,
    predict_many,
    predict_unchecked,
    simulate_flight,
)
from tosscatch.bodies.projectile import (
    apex_height,
    desired_release_twist,
    revolutions,
    time_of_flight,
)
from tosscatch.bodies.shape import ConstantShape, MeasuredShape, ShapeLaw, SpinStretchShape

__all__ = [
    "GRAVITY",
    "ConstantShape",
    "DiscAerodynamics",
    "Dough",
    "DoughState",
    "DoughTrajectory",
    "FlightTrajectory",
    "InertialBody",
    "MeasuredShape",
    "ShapeLaw",
    "SpinStretchShape",
    "aero_wrench",
    "apex_height",
    "body_dynamics",
    "desired_release_twist",
    "euler_poincare_lhs",
    "predict",
    "predict_many",
    "predict_unchecked",
    "revolutions",
    "simulate_flight",
    "time_of_flight",
]
