"""Projectile formulas of Satici Table I and the release twist of Sec. VI-A.

With the centre of mass a point mass in free fall from release height back to the same
height (Table I): time of flight ``t_f = 2 v_z / gamma``, apex height above release
``h_d = v_z^2 / (2 gamma)``, revolutions ``n_d = w_3 t_f / (2 pi)`` for a spin ``w_3`` about the
vertical body axis. Inverting: ``v_z = sqrt(2 gamma h_d)`` and, substituting ``t_f`` into
``n_d``, ``n_d = w_3 sqrt(2 h_d / gamma) / pi``, so ``w_3 = pi n_d sqrt(gamma / (2 h_d))``;
the paper's desired body twist is ``V_so,d = [0, 0, sqrt(2 gamma h_d), 0, 0,
pi n_d sqrt(gamma / (2 h_d))]`` (for ``h_d = 0.5 m``, ``n_d = 5``: 3.1321 m/s, 49.199 rad/s,
the paper's Fig. 2 shows 3.132 m/s and 49.198 rad/s).
"""

from __future__ import annotations

import math

import numpy as np

from tosscatch._validate import Array, nonnegative, positive, scalar
from tosscatch.bodies.dough import GRAVITY
from tosscatch.errors import BodyError


def time_of_flight(v0_z: float, gravity: float = GRAVITY) -> float:
    """Time [s] to return to the release height, ``2 v0_z / gamma`` (Table I).

    Args:
        v0_z: vertical release velocity [m/s], >= 0.
        gravity: gamma [m/s^2], > 0.
    """
    vz = nonnegative(v0_z, "v0_z", BodyError)
    return 2.0 * vz / positive(gravity, "gravity", BodyError)


def apex_height(v0_z: float, gravity: float = GRAVITY) -> float:
    """Apex height above release [m], ``v0_z^2 / (2 gamma)`` (Table I)."""
    vz = scalar(v0_z, "v0_z", BodyError)
    return vz * vz / (2.0 * positive(gravity, "gravity", BodyError))


def revolutions(omega_z: float, t_flight: float) -> float:
    """Revolutions during the flight, ``omega_z t_f / (2 pi)`` (Table I).

    Args:
        omega_z: spin about the vertical body axis [rad/s].
        t_flight: flight time [s], >= 0.
    """
    return (
        scalar(omega_z, "omega_z", BodyError)
        * nonnegative(t_flight, "t_flight", BodyError)
        / (2.0 * math.pi)
    )


def desired_release_twist(h_d: float, n_d: float, gravity: float = GRAVITY) -> Array:
    """Body release twist V_so,d (6,) [m/s, rad/s] for apex ``h_d`` and ``n_d`` turns.

    ``[0, 0, sqrt(2 gamma h_d), 0, 0, pi n_d sqrt(gamma / (2 h_d))]`` (Satici Sec. VI-A).

    Args:
        h_d: desired apex height above release [m], > 0.
        n_d: desired number of revolutions until back at release height, >= 0.
        gravity: gamma [m/s^2], > 0.

    Raises:
        BodyError: ``h_d <= 0``, ``n_d < 0``, ``gravity <= 0`` or non-finite input.
    """
    h = positive(h_d, "h_d", BodyError)
    n = nonnegative(n_d, "n_d", BodyError)
    g = positive(gravity, "gravity", BodyError)
    return np.array(
        [0.0, 0.0, math.sqrt(2.0 * g * h), 0.0, 0.0, math.pi * n * math.sqrt(g / (2.0 * h))]
    )
