"""Finger forces behind a wrench on the dough, and the soft-finger friction check.

The motion fixes only the net body wrench ``F_o = D^T Lambda`` that the fingers apply to the
dough (Satici eqs. (9)-(11)); ``D^T`` is 6 x 4k, so for k = 3 a 6-dimensional family of
internal forces does not change the motion. Which member the fingers realise is a choice.
We take the one that spreads friction use evenly: the weighted minimum-norm solution

    min  sum_i |f_t,i|^2 / (mu n_i)^2 + f_n,i^2 / n_i^2 + m_z,i^2 / (gamma n_i)^2
    s.t. D^T Lambda = F_o,

with ``n_i`` the normal force of the previous iterate (iteratively reweighted least squares,
three rounds from the uniform guess ``F_z / k``). Each round is a closed-form weighted
pseudo-inverse. With every finger under the dough (normals parallel) the normal forces are
essentially fixed by ``F_o`` (net force along the normal and the two tilting moments), so no
choice can turn a pulling finger into a pushing one: a negative normal force is a physical
failure of the toss, reported as such.

Soft-finger friction model (Murray, Li and Sastry, Sec. 5.2): with ``lambda_i = [f_x, f_y,
f_z, m_z]`` in the contact frame (z = normal into the dough),
``sqrt(f_x^2 + f_y^2) <= mu f_z``, ``|m_z| <= gamma f_z``, ``f_z >= 0``; ``gamma`` [m] is
the torsional coefficient of the contact patch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.grasp.contacts import Grasp

__all__ = [
    "FingerForces",
    "FingerForcesAlong",
    "distribute_wrench",
    "distribute_wrench_along",
    "distribute_wrenches",
    "finger_forces_along",
]

_ROUNDS = 3  # IRLS rounds; the weights settle after two on the toss of Satici Sec. VII
_MIN_NORMAL_SCALE = 1e-3  # [-] floor of n_i relative to the mean normal force in the weights


@dataclass(frozen=True)
class FingerForces:
    """Contact forces of each finger on the dough.

    Attributes:
        lam: per finger ``[f_x, f_y, f_z, m_z]`` in its contact frame, (k, 4) [N, N, N, N m].
        normal: normal forces ``f_z``, (k,) [N]; > 0 pushes (compressive).
        tangential_ratio: ``|f_t| / f_z`` per finger (inf where ``f_z <= 0``), (k,).
        torsion_ratio: ``|m_z| / f_z`` per finger [m] (inf where ``f_z <= 0``), (k,).
        wrench_residual: ``|D^T Lambda - F_o|`` [N, N m] (checks the distribution).
    """

    lam: Array
    normal: Array
    tangential_ratio: Array
    torsion_ratio: Array
    wrench_residual: float

    def friction_ok(self, mu: float, gamma: float) -> bool:
        """True when every finger pushes and stays inside its soft-finger friction cone."""
        return bool(
            np.all(self.normal > 0.0)
            and np.all(self.tangential_ratio <= mu)
            and np.all(self.torsion_ratio <= gamma)
        )


@dataclass(frozen=True)
class FingerForcesAlong:
    """The :class:`FingerForces` of every sample of a trajectory, as arrays with a leading
    sample axis (N): ``lam`` (N, k, 4), ``normal``, ``tangential_ratio``, ``torsion_ratio``
    (N, k), ``wrench_residual`` (N,) (units as :class:`FingerForces`)."""

    lam: Array
    normal: Array
    tangential_ratio: Array
    torsion_ratio: Array
    wrench_residual: Array

    def __len__(self) -> int:
        return len(self.lam)

    def at(self, i: int) -> FingerForces:
        """Sample ``i`` as a :class:`FingerForces`."""
        return FingerForces(
            self.lam[i], self.normal[i].copy(), self.tangential_ratio[i],
            self.torsion_ratio[i], float(self.wrench_residual[i]),
        )  # fmt: skip


def distribute_wrench(grasp: Grasp, F_o: Array, mu: float, gamma: float) -> FingerForces:
    """Finger forces that realise the body wrench ``F_o`` (6,) [N, N m] (module docstring).

    Args:
        grasp: the grasp (its matrix ``D``).
        F_o: body wrench of the fingers on the dough, (6,).
        mu: Coulomb coefficient (> 0) used in the weights.
        gamma: torsional coefficient [m] (> 0) used in the weights.
    """
    lam, residual = distribute_wrenches(grasp, np.asarray(F_o, dtype=float)[None], mu, gamma)
    return _finger_forces(lam[0], float(residual[0]))


def distribute_wrench_along(
    grasp: Grasp, F_o: Array, mu: float, gamma: float
) -> list[FingerForces]:
    """:func:`distribute_wrench` of every wrench (N, 6) of a trajectory, in one batch."""
    if len(F_o) == 0:
        return []
    lam, residual = distribute_wrenches(grasp, F_o, mu, gamma)
    return [_finger_forces(per, float(r)) for per, r in zip(lam, residual, strict=True)]


def finger_forces_along(grasp: Grasp, F_o: Array, mu: float, gamma: float) -> FingerForcesAlong:
    """:func:`distribute_wrench_along` as arrays: the ratios of all samples in one pass (the
    list of :func:`distribute_wrench_along` is its reference)."""
    W = np.asarray(F_o, dtype=float).reshape(-1, 6)
    if len(W) == 0:
        lam, residual = np.zeros((0, grasp.k, 4)), np.zeros(0)
    else:
        lam, residual = distribute_wrenches(grasp, W, mu, gamma)
    return FingerForcesAlong(lam, lam[..., 2].copy(), *_ratios(lam), residual)


def _ratios(lam: Array) -> tuple[Array, Array]:
    """``|f_t| / f_n`` and ``|m_z| / f_n`` of forces ``lam`` (..., 4), inf where ``f_n <= 0``."""
    n = lam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        tang = np.where(n > 0.0, np.hypot(lam[..., 0], lam[..., 1]) / n, np.inf)
        tors = np.where(n > 0.0, np.abs(lam[..., 3]) / n, np.inf)
    return tang, tors


def _finger_forces(per: Array, residual: float) -> FingerForces:
    """The :class:`FingerForces` of the forces ``per`` (k, 4)."""
    tang, tors = _ratios(per)
    return FingerForces(
        lam=per,
        normal=per[:, 2].copy(),
        tangential_ratio=tang,
        torsion_ratio=tors,
        wrench_residual=residual,
    )


def distribute_wrenches(grasp: Grasp, F_o: Array, mu: float, gamma: float) -> tuple[Array, Array]:
    """:func:`distribute_wrench` for many wrenches at once (one batched solve per round).

    Args:
        grasp: the grasp. F_o: body wrenches (N, 6) [N, N m].
        mu, gamma: the weights' coefficients (as :func:`distribute_wrench`).

    Returns:
        ``(lam, residual)``: finger forces (N, k, 4) and ``|D^T Lambda - F_o|`` (N,).

    Raises:
        numpy.linalg.LinAlgError: degenerate weights (e.g. ``mu = 0``) at some sample.
    """
    W = np.asarray(F_o, dtype=float).reshape(-1, 6)
    k = grasp.k
    Dt = grasp.D.T  # (6, 4k)
    # D^T W^-1 D = sum_j w_inv_j d_j d_j^T (d_j column j of D^T): all samples' Gram
    # matrices as one product (N, 4k) @ (4k, 36) instead of N small ones
    outer = (Dt[:, None, :] * Dt[None, :, :]).reshape(36, 4 * k).T
    coef = np.array([mu * mu, mu * mu, 1.0, gamma * gamma])  # W^-1 per unit scale^2
    mean_normal = np.maximum(np.abs(W[:, 2]) / k, 1e-9)  # (N,)
    normals = np.repeat(mean_normal[:, None], k, axis=1)
    lam = np.zeros((len(W), 4 * k))
    for _ in range(_ROUNDS):
        scale = np.maximum(np.abs(normals), _MIN_NORMAL_SCALE * mean_normal[:, None])
        w_inv = ((scale**2)[:, :, None] * coef).reshape(len(W), 4 * k)  # W^-1 per sample
        gram = (w_inv @ outer).reshape(len(W), 6, 6)
        y = np.linalg.solve(gram, W[:, :, None])[:, :, 0]
        lam = w_inv * (y @ Dt)
        normals = lam[:, 2::4]
    residual = np.linalg.norm(lam @ Dt.T - W, axis=1)
    return lam.reshape(len(W), k, 4), residual
