"""Soft-finger grasp constraints (Satici Sec. II): ``B_ci``, the Pfaffian ``A`` and ``chi``.

Frames: ``s`` world, ``t`` tool (hand), ``o`` dough (centre of mass, z = disc normal),
``c_i`` contact frame fixed on the dough, ``f_i`` finger frame fixed on the hand; at contact
``f_i`` and ``c_i`` coincide. All twists are body twists ``[v; w]``.

Constraint (Satici eq. (1)). With ``g_fc = g_sf^-1 g_sc``, ``g_sf = g_st g_tf`` and
``g_sc = g_so g_oc``, the body velocity of ``c_i`` relative to ``f_i`` is

    V_fc = -Ad_{g_ct} V_st + Ad_{g_co} V_so,     g_ct = g_tc^-1 = g_oc^-1 g_so^-1 g_st,

where ``V_st = J qdot`` is the body twist of the tool and ``V_so`` that of the dough. A soft
finger transmits three forces and the torque about the contact normal, so
``B_c^T V_fc = 0`` with ``B_c = [[I3, 0], [0, e3]]`` (6x4). Stacking the ``k`` fingers gives
the Pfaffian form ``A V = 0`` with ``V = [V_so; qdot]`` and the 4k x (6 + n) matrix

    A_i = B_c^T [Ad_{g_co_i},  -Ad_{g_ct_i} J].

Because ``g_oc_i`` is constant, ``A = D [I6, -Ad_{g_ot} J]`` with the constant 4k x 6
matrix ``D_i = B_c^T Ad_{g_co_i}``. The rows of ``A`` are dependent exactly where the rows of
``D`` are; ``rank D = 6`` means the fingers fix the dough to the hand.

Derivative of the constraint (Satici eqs. (2)-(3), garbled in the source text; derived here
and checked against finite differences of ``A V`` in the tests). ``d/dt Ad_g = Ad_g ad(V_g)``
for the body velocity ``V_g`` of ``g``; ``g_ct = g_sc^-1 g_st`` has
``V_ct = V_st - Ad_{g_to} V_so``. Hence, with ``V`` held fixed,

    chi_i = (dA_i/dt) V = B_c^T ( [Ad_{g_co_i} V_so, Ad_{g_ct_i} V_st] - Ad_{g_ct_i} Jdot qdot ),

using ``ad(V_st - Ad_{g_to} V_so) V_st = -[Ad_{g_to} V_so, V_st]`` and that ``Ad`` is a Lie
algebra automorphism. This is the paper's eq. (3) with ``[x, y] = ad(x) y`` and
``Ad^-1_{g_tc} = Ad_{g_ct}``. The acceleration constraint is ``A Vdot + chi = 0``.

Wrenches: the body wrench on the dough from finger forces ``lambda_i`` (in ``c_i``,
``[f_x, f_y, f_z, m_z]``) is ``F_o = sum Ad_{g_co_i}^T B_c lambda_i = D^T Lambda`` (the
paper's ``Ad^T_{g_oc}`` read as the wrench map from ``c_i`` to ``o``); this is the object part
of ``A^T Lambda`` in Satici eq. (11).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import GraspError
from tosscatch.lie.fast import adjoint_transform, bracket, inverse_se3

__all__ = [
    "SOFT_FINGER_BASIS",
    "Grasp",
    "constraint_bias",
    "constraint_matrix",
    "contact_frames_under_disc",
    "make_grasp",
    "object_contact_map",
    "select_independent_rows",
]

#: Satici Sec. II: soft finger, 3 forces + torque about the contact normal (6x4).
SOFT_FINGER_BASIS: Array = np.zeros((6, 4))
SOFT_FINGER_BASIS[:3, :3] = np.eye(3)
SOFT_FINGER_BASIS[5, 3] = 1.0
SOFT_FINGER_BASIS.setflags(write=False)

_RANK_TOL = 1e-9  # [-] relative to the largest pivot of the QR of D^T


def object_contact_map(g_oc: Array) -> Array:
    """The constant matrix ``D`` (4k x 6): rows ``B_c^T Ad_{g_oc_i}^-1`` stacked.

    Args:
        g_oc: contact frames in the dough frame, shape (k, 4, 4).
    """
    k = g_oc.shape[0]
    D = np.zeros((4 * k, 6))
    for i in range(k):
        D[4 * i : 4 * i + 4] = SOFT_FINGER_BASIS.T @ adjoint_transform(inverse_se3(g_oc[i]))
    return D


def select_independent_rows(D: Array, tol: float = _RANK_TOL) -> tuple[int, ...]:
    """A maximal set of linearly independent rows of ``D``, by QR with column pivoting.

    Satici Sec. VII keeps all rows of finger 1 and the z rows of fingers 2 and 3; any maximal
    independent set spans the same constraint space, which is what matters. The pivoted QR
    of ``D^T`` picks the best-conditioned set greedily; the result is returned sorted.

    Args:
        D: constraint rows, shape (m, 6).
        tol: rank tolerance relative to the largest pivot.
    """
    _, R, piv = scipy.linalg.qr(D.T, pivoting=True, mode="economic")
    diag = np.abs(np.diag(R))
    if diag.size == 0 or diag[0] == 0.0:
        return ()
    rank = int(np.sum(diag > tol * diag[0]))
    return tuple(sorted(int(i) for i in piv[:rank]))


@dataclass(frozen=True)
class Grasp:
    """A soft-finger grasp of the dough by the hand.

    Attributes:
        g_oc: contact frames ``c_i`` in the dough frame, shape (k, 4, 4); z = contact normal
            pointing into the dough.
        g_to: the fixed grasp offset, pose of the dough frame in the tool frame, (4, 4).
        D: the constant matrix of :func:`object_contact_map`, shape (4k, 6).
        rows: indices of the independent constraint rows used by the dynamics (rank 6).
    """

    g_oc: Array
    g_to: Array
    D: Array
    rows: tuple[int, ...]

    @property
    def k(self) -> int:
        """Number of fingers."""
        return int(self.g_oc.shape[0])

    @property
    def g_tf(self) -> Array:
        """Finger frames in the tool frame, ``g_to g_oc_i``, shape (k, 4, 4)."""
        return np.einsum("ab,kbc->kac", self.g_to, self.g_oc)


def contact_frames_under_disc(
    radius: float,
    thickness: float,
    *,
    count: int = 3,
    radius_fraction: float = 0.6,
    phase: float = 0.0,
) -> Array:
    """Fingers evenly spaced on a circle under the dough, normals along the dough z-axis.

    Finger ``i`` touches the lower face at ``(rho r cos a_i, rho r sin a_i, -thickness / 2)``
    in the dough frame with ``a_i = phase + 2 pi i / count``; its contact frame has the dough's
    axes (z up into the dough).

    Args:
        radius: dough radius r [m], > 0.
        thickness: dough thickness [m], > 0.
        count: number of fingers, >= 1.
        radius_fraction: rho in (0, 1].
        phase: angle of finger 0 from the dough x-axis [rad].

    Returns:
        ``g_oc``, shape (count, 4, 4).
    """
    r = v.positive(radius, "dough.radius", GraspError)
    h = v.positive(thickness, "dough.thickness", GraspError)
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise GraspError("fingers.count", f"must be an integer >= 1, got {count!r}")
    rho = v.in_range(radius_fraction, 0.0, 1.0, "fingers.radius_fraction", GraspError)
    if rho <= 0.0:
        raise GraspError("fingers.radius_fraction", f"must be in (0, 1], got {rho}")
    phi0 = v.scalar(phase, "fingers.phase", GraspError)
    g = np.tile(np.eye(4), (count, 1, 1))
    for i in range(count):
        a = phi0 + 2.0 * np.pi * i / count
        g[i, :3, 3] = [rho * r * np.cos(a), rho * r * np.sin(a), -0.5 * h]
    return g


def make_grasp(
    g_oc: Any,
    g_to: Any,
    *,
    dough_radius: float | None = None,
    rows: Sequence[int] | None = None,
) -> Grasp:
    """Validate a finger layout and build the :class:`Grasp`.

    Args:
        g_oc: contact frames in the dough frame, shape (k, 4, 4).
        g_to: dough pose in the tool frame (the grasp offset), shape (4, 4).
        dough_radius: if given, every contact must lie within this distance of the dough
            axis [m].
        rows: explicit constraint rows to use (e.g. Satici's ``(0, 1, 2, 3, 6, 10)``);
            default: chosen by :func:`select_independent_rows`.

    Raises:
        GraspError: malformed frames; a contact outside the dough (``fingers``); a layout
            whose constraints do not fix the dough (rank < 6, ``fingers``); ``rows`` not a
            set of 6 independent rows.
    """
    G = v.matrix(g_oc, (None, 4, 4), "fingers.g_oc", GraspError)
    if G.shape[0] == 0:
        raise GraspError("fingers.g_oc", "needs at least one finger")
    for i in range(G.shape[0]):
        v.transform(G[i], f"fingers.g_oc[{i}]", GraspError)
    T = v.transform(g_to, "g_to", GraspError)
    if dough_radius is not None:
        r = v.positive(dough_radius, "dough.radius", GraspError)
        radial = np.linalg.norm(G[:, :2, 3], axis=1)
        outside = [i for i in range(G.shape[0]) if radial[i] > r * (1.0 + 1e-12)]
        if outside:
            raise GraspError(
                "fingers",
                f"fingers {outside} lie outside the dough: radial distance "
                f"{[round(float(radial[i]), 6) for i in outside]} m > radius {r} m",
            )
    D = object_contact_map(G)
    chosen = select_independent_rows(D)
    if len(chosen) < 6:
        raise GraspError(
            "fingers",
            f"the {G.shape[0]} soft-finger contacts do not fix the dough to the hand: their "
            f"constraints have rank {len(chosen)} < 6 (use at least 3 non-collinear fingers)",
        )
    if rows is not None:
        picked = tuple(int(i) for i in rows)
        bad = [i for i in picked if not 0 <= i < D.shape[0]]
        if bad or len(picked) != 6 or len(set(picked)) != 6:
            raise GraspError(
                "rows", f"must be 6 distinct indices in [0, {D.shape[0]}), got {list(rows)}"
            )
        if np.linalg.matrix_rank(D[list(picked)]) < 6:
            raise GraspError("rows", f"rows {list(picked)} are not independent")
        chosen = tuple(sorted(picked))
    G.setflags(write=False)
    T.setflags(write=False)
    D.setflags(write=False)
    return Grasp(g_oc=G, g_to=T, D=D, rows=chosen)


def constraint_matrix(grasp: Grasp, g_so: Array, g_st: Array, J_body: Array) -> Array:
    """The Pfaffian matrix ``A`` of Satici Sec. II, all 4k rows, shape (4k, 6 + n).

    Computed as ``A = D [I6, -Ad_{g_ot} J]`` (``Ad_{g_ct_i} = Ad_{g_co_i} Ad_{g_ot}``); the
    tests compare it with the finger-by-finger form of the paper.

    Args:
        grasp: the grasp.
        g_so: dough pose, (4, 4). g_st: tool pose, (4, 4).
        J_body: body Jacobian of the tool, (6, n).
    """
    n = J_body.shape[1]
    A = np.empty((grasp.D.shape[0], 6 + n))
    A[:, :6] = grasp.D
    A[:, 6:] = -grasp.D @ (adjoint_transform(inverse_se3(g_so) @ g_st) @ J_body)
    return A


def constraint_bias(
    grasp: Grasp, g_so: Array, V_so: Array, g_st: Array, V_st: Array, Jdot_qdot: Array
) -> Array:
    """``chi = (dA/dt) V`` (Satici eq. (3), derivation in the module docstring), shape (4k,).

    Computed as ``chi = D ([V_so, Ad_{g_ot} V_st] - Ad_{g_ot} Jdot qdot)``, which equals the
    finger-by-finger form because ``Ad_{g_co_i}`` is a Lie algebra automorphism.

    Args:
        grasp: the grasp.
        g_so: dough pose, (4, 4). V_so: dough body twist, (6,) [m/s, rad/s].
        g_st: tool pose, (4, 4). V_st: tool body twist ``J qdot``, (6,).
        Jdot_qdot: ``Jdot_body qdot``, (6,) [m/s^2, rad/s^2].
    """
    Ad_ot = adjoint_transform(inverse_se3(g_so) @ g_st)
    return grasp.D @ (bracket(V_so, Ad_ot @ V_st) - Ad_ot @ Jdot_qdot)
