r"""The exact friction requirement of many wrenches, with a cheap screen before the conic solves.

:func:`~tosscatch.grasp.min_friction_along` costs one Clarabel solve per sample once its
running maximum covers the sample, about a millisecond each; a 1.6 s toss at 1 kHz has 1600
samples. Most of them need far less friction than the worst, and for those a sufficient
certificate is much cheaper: if the weighted least-squares finger forces of
:func:`~tosscatch.grasp.distribute_wrench` (computed at the running ``mu``) realise the wrench
and lie inside every cone at that ``mu`` (normal force at least ``f_min``, tangential within
``mu f_n``, torsion within ``gamma f_n``), then ``P(mu)`` is feasible, so that sample needs at
most ``mu``. Hence

    mu* = max(mu*(worst few by a demand estimate), mu*(samples the screen does not clear)),

exactly the same number as :func:`~tosscatch.grasp.min_friction_along` on all samples (the
tests check it); only the cost changes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tosscatch._validate import Array
from tosscatch.grasp import FrictionRequirement, Grasp, distribute_wrench, min_friction_along
from tosscatch.grasp.friction import FEASIBILITY_TOL

__all__ = ["HEAD", "screened_min_friction"]

HEAD = 4
"""Samples solved exactly first (the likeliest worst), which set the screen's ``mu``."""


def _cleared(grasp: Grasp, F_o: Array, mu: float, gamma: float, f_min: float) -> bool:
    """True when the distributed forces certify ``P(mu)`` for ``F_o`` (module docstring)."""
    try:
        with np.errstate(all="ignore"):
            forces = distribute_wrench(grasp, F_o, mu, max(gamma, 1e-12))
    except np.linalg.LinAlgError:  # degenerate weights (e.g. mu = 0): no certificate
        return False
    if not np.all(np.isfinite(forces.lam)):
        return False
    scale = max(1.0, float(np.max(np.abs(F_o))))
    lam = forces.lam
    fz = lam[:, 2]
    return bool(
        forces.wrench_residual <= FEASIBILITY_TOL * scale
        and np.all(fz >= f_min)
        and np.all(np.hypot(lam[:, 0], lam[:, 1]) <= mu * fz)
        and np.all(np.abs(lam[:, 3]) <= gamma * fz)
    )


def screened_min_friction(
    grasp: Grasp, wrenches: Array, gamma: float, min_normal: float, order: NDArray[np.intp]
) -> FrictionRequirement:
    """The least mu realising every wrench (N, 6), as :func:`min_friction_along` (module
    docstring); ``order`` visits the samples worst first (a permutation of ``range(N)``)."""
    W = np.asarray(wrenches, dtype=float)
    if len(W) == 0:
        return min_friction_along(grasp, W.reshape(0, 6), gamma, min_normal)
    head = np.asarray(order[:HEAD])
    first = min_friction_along(grasp, W[head], gamma, min_normal)
    if first.status != "ok":
        return _mapped(first, head)
    rest = [int(i) for i in order[HEAD:] if not _cleared(grasp, W[i], first.mu, gamma, min_normal)]
    if not rest:
        return _mapped(first, head)
    idx = np.array(rest, dtype=np.intp)
    second = min_friction_along(grasp, W[idx], gamma, min_normal)
    solves = first.solves + second.solves
    if second.status != "ok" or second.mu > first.mu:
        return _mapped(second, idx, solves)
    return _mapped(first, head, solves)


def _mapped(
    req: FrictionRequirement, idx: NDArray[np.intp], solves: int | None = None
) -> FrictionRequirement:
    """``req`` with its sample index mapped back to the full trajectory."""
    return FrictionRequirement(
        req.mu, req.status, req.lam, int(idx[req.index]) if len(idx) else 0,
        req.solves if solves is None else solves,
    )  # fmt: skip
