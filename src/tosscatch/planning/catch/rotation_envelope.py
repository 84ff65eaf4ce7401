"""The documented envelope of the rotational solver, and random problems inside it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from tosscatch.planning.catch.rotation_problem import RotationProblem

__all__ = ["ENVELOPE", "envelope_violation", "sample_envelope"]

_E3 = np.array([0.0, 0.0, 1.0])


ENVELOPE: Mapping[str, float] = MappingProxyType(
    {
        "spin": 60.0,  # |omega0| [rad/s]
        "tumble": 10.0,  # |omega0 x e3|, the rate about axes normal to the tool's z-axis [rad/s]
        "omega_dot": 50.0,  # |omega_dot0| [rad/s^2]
        "tilt": math.radians(45.0),  # angle between the tool's z-axis and the normal [rad]
        "T": 1.0,  # catch time [s]
        "kT": 6.0,  # stiffness k T, k = sqrt(beta / alpha): exp(k T) modes of the shooting
    }
)
"""The documented envelope of :func:`solve_rotation`: inside it every problem converges (the
random sets of ``tests/planning/test_rotation_envelope.py`` hold it to that); outside it a
failure is reported as ``"outside_envelope"`` with the offending quantity."""


def envelope_violation(problem: RotationProblem) -> str:
    """'' inside :data:`ENVELOPE`, else the quantities outside it with their values ("; ")."""
    w, dw, alpha = problem.omega0, problem.omega_dot0, problem.alpha
    tilt = math.acos(min(1.0, max(-1.0, float(problem.R0[:, 2] @ problem.n))))
    values = {
        "spin": math.sqrt(float(w @ w)),
        "tumble": math.hypot(float(w[0]), float(w[1])),
        "omega_dot": math.sqrt(float(dw @ dw)),
        "tilt": tilt,
        "T": problem.T,
        "kT": math.sqrt(problem.beta / alpha) * problem.T if alpha > 0.0 else math.inf,
    }
    units = {"spin": "rad/s", "tumble": "rad/s", "omega_dot": "rad/s^2", "tilt": "rad", "T": "s"}
    out = []
    for key, value in values.items():
        if not value <= ENVELOPE[key]:
            unit = f" {units[key]}" if key in units else ""
            out.append(f"{key} = {value:.4g}{unit} > {ENVELOPE[key]:.4g}{unit}")
    return "; ".join(out)


def sample_envelope(rng: np.random.Generator) -> RotationProblem:
    """A random problem inside :data:`ENVELOPE`
    (for tests and benchmarks): a random R0; a spin about the tool's z-axis uniform in
    [-60, 60] rad/s plus a tumbling rate uniform in magnitude up to 10 rad/s; an initial
    angular acceleration of random direction, magnitude uniform up to 50 rad/s^2; the normal
    tilted from the tool's z-axis by up to 45 degrees; T uniform in [0.1, ENVELOPE T]; alpha
    0.01 (the pizza scenario's) or uniform in [0.01, 0.95]; redrawn until inside the envelope.
    """
    while True:
        R0 = np.asarray(pin.exp3(rng.normal(size=3) * 2.0))
        tumble = rng.normal(size=2)
        tumble *= rng.uniform(0.0, ENVELOPE["tumble"]) / math.sqrt(float(tumble @ tumble))
        w0 = np.array([tumble[0], tumble[1], rng.uniform(-1.0, 1.0) * ENVELOPE["spin"]])
        dw0 = rng.normal(size=3)
        dw0 *= rng.uniform(0.0, ENVELOPE["omega_dot"]) / math.sqrt(float(dw0 @ dw0))
        tilt, azimuth = rng.uniform(0.0, ENVELOPE["tilt"]), rng.uniform(0.0, 2.0 * math.pi)
        axis = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        n = R0 @ np.asarray(pin.exp3(tilt * axis)) @ _E3
        alpha = float(rng.choice([0.01, rng.uniform(0.01, 0.95)]))
        T = float(rng.uniform(0.1, ENVELOPE["T"]))
        problem = RotationProblem(R0, w0, dw0, n, T, alpha, 1.0 - alpha)
        if not envelope_violation(problem):
            return problem
