"""Seeded random catch problems and independent reference computations for the catch tests."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
from numpy.polynomial.legendre import leggauss

from tosscatch.planning import CatchProblem, FlightPrediction, ToolState, Workspace

E3 = np.array([0.0, 0.0, 1.0])


def rodyman_descent_problem(robot) -> CatchProblem:  # type: ignore[no-untyped-def]
    """The API tests' flight moved so that its descent passes through ``robot``'s workspace
    (RoDyMan's, 0.15 m above its home palm), caught in ``matched`` mode."""
    from dataclasses import replace

    from test_plan_api import FLIGHT, TOOL

    from tosscatch.robots import rodyman_home_configuration

    home = robot.fk(rodyman_home_configuration())[:3, 3]
    shift = home + np.array([0.0, 0.0, 0.15]) - FLIGHT.p0
    flight = replace(FLIGHT, p0=FLIGHT.p0 + shift, v0=np.array([0.1, 0.05, 1.2]))
    tool = replace(TOOL, p=TOOL.p + shift)
    return CatchProblem(tool, flight, 0.01, l_h=0.025, t_max=2.0, mode="matched")


def random_rotation(rng: np.random.Generator, tilt: float) -> np.ndarray:
    """Random yaw times a random tilt of at most ``tilt`` [rad]."""
    yaw = pin.exp3(np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)]))
    axis = np.array([rng.normal(), rng.normal(), 0.0])
    axis /= np.linalg.norm(axis)
    return np.asarray(pin.exp3(rng.uniform(0.0, tilt) * axis) @ yaw)


def random_flight(rng: np.random.Generator) -> FlightPrediction:
    """A toss: upward speed 1.5-4 m/s, small lateral drift, spin with wobble, tilted dough."""
    mass, radius, thickness = rng.uniform(0.2, 0.6), rng.uniform(0.1, 0.2), rng.uniform(0.005, 0.02)
    a = mass * (3 * radius**2 + thickness**2) / 12
    c = 0.5 * mass * radius**2
    return FlightPrediction(
        p0=np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(0.8, 1.2)]),
        v0=np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(1.5, 4.0)]),
        R0=random_rotation(rng, 0.3),
        omega0=np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 20)]),
        gravity=9.81,
        inertia_xy=a,
        inertia_z=c,
    )


def random_tool(rng: np.random.Generator, p_dough: np.ndarray) -> ToolState:
    """A tool near below the dough, moving, tilted, rotating."""
    return ToolState(
        p=p_dough + np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), -0.1]),
        v=rng.uniform(-0.5, 0.5, 3),
        a=rng.uniform(-2.0, 2.0, 3),
        R=random_rotation(rng, 0.5),
        omega=rng.uniform(-1.0, 1.0, 3),
        omega_dot=rng.uniform(-3.0, 3.0, 3),
    )


def random_problem(rng: np.random.Generator, workspace: bool = False) -> CatchProblem:
    """A random full catch problem (alpha uniform in (0, 1))."""
    flight = random_flight(rng)
    tool = random_tool(rng, flight.p0)
    alpha = float(rng.uniform(1e-6, 1.0))
    ws = None
    if workspace:
        ws = Workspace(flight.p0 + rng.uniform(-0.3, 0.3, 3), rng.uniform(0.2, 1.0))
    return CatchProblem(tool, flight, alpha, 1.0 - alpha, float(rng.uniform(0.0, 0.1)), ws)


# -- independent translation reference: plain cosh/sinh basis, numpy 6x6 solve, quadrature


def _ref_basis(t: np.ndarray, T: float, k: float, j: int) -> np.ndarray:
    """j-th derivative of {1, t, t^2, t^3, B4, B5} at t (N, 6): B = cosh/sinh(kt) for kT < 2,
    else the decaying exponentials e^(-kt), e^(-k(T - t)) (conditioning)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    poly = [np.ones_like(t), t, t * t, t**3]
    for _ in range(j):
        poly = [np.zeros_like(t), poly[0], 2 * poly[1], 3 * poly[2]]
    if k * T < 2.0:
        ch, sh = np.cosh(k * t), np.sinh(k * t)
        b4, b5 = (ch, sh) if j % 2 == 0 else (sh, ch)
        b4, b5 = k**j * b4, k**j * b5
    else:
        b4 = (-k) ** j * np.exp(-k * t)
        b5 = k**j * np.exp(-k * (T - t))
    return np.stack([*poly, b4, b5], 1)


def reference_coefficients(
    T: float, alpha: float, beta: float, p0: np.ndarray, v0: np.ndarray, a0: np.ndarray,
    pf: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """(6, 3) coefficients in the basis of :func:`_ref_basis` (beta > 0) by a 6x6 solve."""
    k = math.sqrt(beta / alpha)
    M = np.vstack([_ref_basis(np.array([t]), T, k, j) for t in (0.0, T) for j in range(3)])
    rhs = np.vstack([p0, v0, a0, pf, np.zeros(3), np.zeros(3)])
    return np.linalg.solve(M, rhs)


def reference_cost(T: float, alpha: float, beta: float, coef: np.ndarray) -> float:
    """J by composite Gauss-Legendre quadrature (40 panels x 16 nodes)."""
    k = math.sqrt(beta / alpha)
    x, w = leggauss(16)
    edges = np.linspace(0.0, T, 41)
    total = 0.0
    for a, b in itertools.pairwise(edges):
        t = a + 0.5 * (b - a) * (x + 1.0)
        d2 = _ref_basis(t, T, k, 2) @ coef
        d3 = _ref_basis(t, T, k, 3) @ coef
        total += 0.5 * (b - a) * (w @ (alpha * np.sum(d3**2, 1) + beta * np.sum(d2**2, 1)))
    return float(total)
