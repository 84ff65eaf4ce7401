r"""The least friction a grasp needs to apply a wrench: a conic feasibility problem, exactly.

:func:`~tosscatch.grasp.distribute_wrench` picks one distribution of finger forces, so its
friction ratio is an upper bound on what the wrench needs. The exact requirement is the
smallest ``mu`` for which *some* finger forces ``lambda_i = [f_x, f_y, f_z, m_z]`` (contact
frame, z into the dough) realise the body wrench ``F_o`` within the soft-finger cones
(Murray, Li and Sastry, Sec. 5.2):

    D^T Lambda = F_o,   sqrt(f_x^2 + f_y^2) <= mu f_z,   |m_z| <= gamma f_z,
    f_z >= f_min                                                            (P(mu))

``mu* = inf`` means no ``mu`` suffices: a finger would have to pull (below ``f_min``) or
twist beyond ``gamma``.

**Fixed normal forces** (``method="auto"``, the default). When no internal force (no
vector of the null space of ``D^T``) moves a normal force, the wrench fixes them: three
fingers with parallel normals, as under the pizza. Every solution then has the normal forces
``f_z,i`` of the least-norm forces ``Lambda_0 = (D^T)^+ F_o`` (one below ``f_min``: no ``mu``
suffices), the others are ``Lambda_0 + N y`` with ``N`` (4k, r) an orthonormal basis of the
null space (``r = 6`` for k = 3), and all of ``P`` is one convex problem:

    mu* = min t  over (y, t),   |f_t,i(y)| <= t f_z,i,   |m_z,i(y)| <= gamma f_z,i     (R)

(the Dinkelbach step below, at fixed normals). :mod:`~tosscatch.grasp._friction_kernels`
solves (R) by a log-barrier Newton method (per finger ``-log(t^2 - |u_i|^2) -
log(1 - tau_i^2)``, ``u_i = f_t,i / f_z,i``, ``tau_i = m_z,i / (gamma f_z,i)``: barrier
parameter 4k; damped Newton centring as the weight of ``t`` grows) and proves a lower bound
by weak duality: for any ``w`` (6,), ``c_i = D_i w = [c_t; c_z; c_m]`` and any forces that
realise ``F_o`` at friction ``t``,
``w . F_o = sum_i c_i . lambda_i <= sum_i f_z,i (t |c_t,i| + c_z,i + gamma |c_m,i|)``, so

    mu* >= (w . F_o - sum_i f_z,i (c_z,i + gamma |c_m,i|)) / sum_i f_z,i |c_t,i|.

Two dual points are tried at each late centre: the barrier's gradient in the tangential
forces and torsions mapped to ``w`` by least squares (on the central path a multiple of the
optimal dual), and the one the active constraints imply (``c_t,i`` along ``f_t,i`` on each
active cone, ``c_m,i`` along the torsion's sign on each active torsion bound, zero
elsewhere, multipliers by least squares on ``N^T c = 0``), which the rounding of
``t^2 - |u|^2`` at large barrier weights does not blur. The answer is the ratio of the
returned forces (recomputed here with NumPy): an upper bound within
:data:`~tosscatch.grasp._friction_kernels.GAP` = 1e-9 (relative) of the proven lower bound.
These forces meet every cone exactly and the equality to rounding; the bisection instead
accepts forces within :data:`FEASIBILITY_TOL`, so its answer can lie below ``mu*`` by that
tolerance's share of the tangential load (up to about 1e-5 relative at the default toss's
smallest requirements, 6.4e-7 at its worst sample) and is otherwise up to :data:`RTOL`
above it.

A trajectory is scanned in one compiled call
(:func:`~tosscatch.grasp._friction_kernels.fixed_normal_scan`): a sample whose shifted basis
(below) meets the running maximum needs nothing; otherwise (R) is solved, stopped early once
its forces meet the running maximum. A sample the compiled method leaves undecided (a normal
force below ``f_min``, no strictly feasible torsions as for one finger twisted beyond
``gamma``, ``gamma = 0``, no convergence) goes to the conic bisection, and the scan resumes
after it: infeasible wrenches are reported as before. ``method="bisection"`` uses the conic
bisection for every grasp (the reference of the tests and the benchmark); for tilted normals
it is the only method.

**The conic bisection.** For a fixed ``mu``, ``P`` is a second-order-cone feasibility
problem; the set of feasible ``mu`` is an interval ``[mu*, inf)`` (a solution for ``mu`` is
one for any larger ``mu``), so ``mu*`` follows by bisection on feasibility. Each
feasibility problem is solved by
Clarabel (an interior-point conic solver: exact cones, no polyhedral approximation); a
"feasible" answer counts only when its forces, recomputed here, meet every constraint to a
stated tolerance.

Along a trajectory the requirement is the largest per-sample ``mu*``; a sample whose wrench
is feasible at the running maximum needs no bisection (one solve), so a toss of 160 samples
costs a few hundred solves.

A bisection skips the solves its upper steps would spend: one weighted least-squares
distribution of the wrench (:func:`~tosscatch.grasp.distribute_wrenches`) that realises it
with every normal force at least ``f_min`` and every torsion within ``gamma f_z`` certifies
``P(mu)`` for every ``mu`` at or above its largest tangential ratio ``mu_c``; so the steps at
``mu >= mu_c`` (and the first solve at :data:`MU_MAX`) are answered by it, with the same
answers (these problems are feasible); each solved feasible step's forces certify the steps
above their own ratio in the same way. A sample checked at the running maximum first tries
the forces of the last sample that met it, shifted by the least-norm correction
``(D^T)^+ (F_o - D^T Lambda)`` to realise the new wrench: if they meet the cones there, no
solve is needed.

Each bisection is bracketed before its steps are solved, and only the steps inside the
bracket are solved. Above: one step of the normalised parametric (Dinkelbach-type) method,
``min t`` over forces with ``|f_t,i| <= mu f_z,i + t n_i`` (``n_i`` the normal forces of the
current forces, ``t >= -mu``), gives forces whose own ratio certifies the steps at or above
it; when the wrench fixes the normal forces (no internal force of the null space of ``D^T``
moves an ``f_z``: parallel normals, as under the pizza) that ratio is ``mu*`` itself, and
otherwise steps repeat until one gains less than :data:`DESCENT_TOL`. Below: a probe of
``P`` just under that ratio that Clarabel finds infeasible leaves a dual ray ``w`` (6,); by
Farkas' lemma, with ``c_i = D_i w`` (the ray seen by contact ``i``: ``[c_t; c_z; c_m]``),

    c_z,i - mu |c_t,i| - gamma |c_m,i| >= 0  for all i,
    w . F_o < f_min sum_i (c_z,i - mu |c_t,i| - gamma |c_m,i|)

prove ``P(mu)`` infeasible (any forces would give ``w . F_o = sum_i c_i . lambda_i`` at
least the right-hand side), and the largest such ``mu``, recomputed here from ``w``, is a
floor. Steps below the floor are infeasible without a solve, less a margin: :meth:`meets`
admits violations within :data:`FEASIBILITY_TOL`, so Clarabel's accepted forces reach below a
proven floor (by up to 0.63 of the tolerance's share of the tangential load on the default,
seed-3, paper, UR5 and Panda runs), and the steps within :data:`FLOOR_GAP` of it keep their
solves. Every step thus keeps its answer and ``mu*`` is the same to the last bit (on those
five runs' 144 requirements: no difference) for fewer solves: on the default run 1558
instead of 2604 (every solve of every requirement the run computes, counted alike, before
the compiled method took the fixed-normal grasps). Where
the tangential load is near the tolerance itself (e.g. ``mu ~ 1e-6``, :data:`RESOLVED`),
Clarabel's answers are decided by the tolerance and the bisection keeps to its solves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import GraspError
from tosscatch.grasp.contacts import Grasp
from tosscatch.grasp.forces import distribute_wrenches

__all__ = ["FrictionRequirement", "Method", "min_friction", "min_friction_along"]

Method = Literal["auto", "bisection"]
"""How :func:`min_friction_along` finds each sample's requirement (module docstring)."""

MU_MAX = 100.0
"""Largest mu searched; beyond it a wrench is reported as needing ``inf``."""
RTOL = 1e-6
"""Relative width of the final bisection bracket on mu."""
FEASIBILITY_TOL = 1e-7
"""Tolerance of the recomputed constraints, relative to the wrench's size [-]."""
PROBE_GAPS = (1e-5, 1e-3)
"""Relative distances below the descent's ratio at which P is probed for a dual ray [-]
(the nearer first; at 1e-6 Clarabel often ends without an infeasibility certificate)."""
FLOOR_GAP = 5.0
"""Margin under a proven floor within which steps are still solved, in units of the
tolerance's share ``FEASIBILITY_TOL max(1, |F_o|) / (mu f_z,min)`` of the tangential load
[-]: Clarabel's accepted forces (within that tolerance) reach up to 0.63 of it below a
proven floor on the default, seed-3, paper, UR5 and Panda runs, so steps there keep
Clarabel's answer."""
RESOLVED = 1e-3
"""Largest tolerance share (as in :data:`FLOOR_GAP`) of a descent's forces for the bracket to
be used [-]: a larger one (e.g. mu ~ 1e-6) leaves Clarabel's answers to the tolerance, and
the bisection to its solves."""
DESCENT_TOL = 1e-6
"""Relative gain below which the descent stops [-] (well under the first probe's gap)."""
_ROUNDING = 1e-12  # [-] relative slack of a floor's arithmetic (its rounding is ~1e-15)
_DESCENTS = 6  # descent steps at most (tilted normals: a few; parallel ones: one, then a check)


@dataclass(frozen=True)
class FrictionRequirement:
    """The least friction coefficient that realises one wrench, or a trajectory of wrenches.

    Attributes:
        mu: the smallest mu [-] (within the compiled method's gap, or :data:`RTOL` of the
            bisection; module docstring) for which finger forces exist; ``inf`` when none
            exists for mu up to :data:`MU_MAX`.
        status: ``"ok"`` or ``"infeasible"`` (mu is inf).
        lam: finger forces at ``mu`` (k, 4) [N, N, N, N m] (of the worst sample along a
            trajectory); nan when infeasible.
        index: the sample that needs ``mu`` (0 for a single wrench).
        solves: solves used (Clarabel's, and the compiled method's optima).
        samples: the leading wrenches scanned in order (what ``resume`` continues; 0 for a
            result that is not such a scan).
        basis: forces (k, 4) that met ``P(mu)`` at a scanned sample, which the next
            sample's check starts from (module docstring; what ``resume`` continues with);
            None for a result that is not such a scan.
    """

    mu: float
    status: Literal["ok", "infeasible"]
    lam: Array
    index: int
    solves: int
    samples: int = 0
    basis: Array | None = None


@dataclass(frozen=True)
class _Structure:
    """What the grasp's matrix fixes, once per grasp (:func:`_structure`).

    Attributes:
        Dt: ``D^T`` (6, 4k). pinv: ``(D^T)^+`` (4k, 6).
        null: orthonormal basis (4k, r) of the null space of ``D^T`` (the internal forces),
            its normal-force rows set to zero when ``normals_fixed``.
        dual_map: ``D_x^+`` (6, 4k), ``D_x`` the tangential and torsion rows of ``D`` (its
            normal-force columns zero): maps the barrier's gradient to a dual point.
        normals_fixed: no internal force moves a normal force (the wrench fixes them).
    """

    Dt: Array
    pinv: Array
    null: Array
    dual_map: Array
    normals_fixed: bool


_STRUCTURES: dict[bytes, _Structure] = {}  # by D's bytes: a run has a few grasps
_STRUCTURES_KEPT = 32  # the oldest is dropped beyond it (a campaign's runs vary the grasp)
_NULL_TOL = 1e-9  # [-] relative singular value (and normal component) counted as zero


def _structure(grasp: Grasp) -> _Structure:
    """The :class:`_Structure` of ``grasp`` (cached by its ``D``)."""
    D = np.ascontiguousarray(grasp.D, dtype=float)
    key = D.tobytes() + bytes(str(D.shape), "ascii")
    if key not in _STRUCTURES:
        Dt = np.asarray(grasp.D, dtype=float).T  # (a view: the conic path's arithmetic)
        _, sigma, Vt = np.linalg.svd(Dt)
        null = Vt[int(np.sum(sigma > sigma[0] * _NULL_TOL)) :].T.copy()  # (4k, r)
        fixed = bool(np.abs(null[2::4]).max(initial=0.0) <= _NULL_TOL)
        if fixed and null.shape[1]:
            null[2::4] = 0.0
            null = np.ascontiguousarray(np.linalg.qr(null)[0])
        free = np.ones(D.shape[0], dtype=bool)
        free[2::4] = False  # the tangential and torsion rows
        dual_map = np.zeros((6, D.shape[0]))
        dual_map[:, free] = np.linalg.pinv(D[free])
        pinv = np.linalg.pinv(Dt)  # (its values: those the conic path has always used)
        if len(_STRUCTURES) >= _STRUCTURES_KEPT:
            del _STRUCTURES[next(iter(_STRUCTURES))]
        _STRUCTURES[key] = _Structure(
            Dt, np.ascontiguousarray(pinv), np.ascontiguousarray(null), dual_map, fixed
        )
    return _STRUCTURES[key]


class _Cones:
    """The constraints of P(mu) for one grasp, checked on given forces (no solver)."""

    def __init__(self, grasp: Grasp, gamma: float, min_normal: float) -> None:
        self.k, self.gamma, self.min_normal = grasp.k, gamma, min_normal
        self.grasp = grasp
        self.structure = _structure(grasp)
        self.Dt = self.structure.Dt  # (6, 4k)
        self.normals_fixed = self.structure.normals_fixed  # one descent step is exact

    def cone_ratio(self, lam: Array, F_o: Array, residual: float | None = None) -> float:
        """The least ``mu`` for which forces ``lam`` (k, 4) meet every constraint of
        ``P(mu)`` (the tangential ones compared as the screen compares them); ``inf`` when
        they fail the equality (``residual`` ``|D^T Lambda - F_o|``, recomputed when None),
        the normal or the torsion constraints, whatever ``mu``."""
        # (ndarray methods rather than np.all: this runs once per scanned sample)
        if not np.isfinite(lam).all():
            return math.inf
        if residual is None:
            residual = float(np.linalg.norm(self.Dt @ lam.ravel() - F_o))
        scale = max(1.0, float(np.abs(F_o).max()))
        fz = lam[:, 2]
        ok = (
            residual <= FEASIBILITY_TOL * scale
            and bool((fz >= self.min_normal).all())
            and bool((fz > 0.0).all())
            and bool((np.abs(lam[:, 3]) <= self.gamma * fz).all())
        )
        if not ok:
            return math.inf
        tangential = np.hypot(lam[:, 0], lam[:, 1])
        mu_c = float((tangential / fz).max())
        while not bool((tangential <= mu_c * fz).all()):  # rounding of the division
            mu_c = math.nextafter(mu_c, math.inf)
        return mu_c

    def meets(self, lam: Array, F_o: Array, mu: float) -> bool:
        """The constraints of P(mu), recomputed from the forces."""
        scale = max(1.0, float(np.abs(F_o).max()))
        tol = FEASIBILITY_TOL * scale
        if float(np.abs(self.Dt @ lam.ravel() - F_o).max()) > tol:
            return False
        fz = lam[:, 2]
        tangential = np.hypot(lam[:, 0], lam[:, 1])
        return bool(
            (fz >= self.min_normal - tol).all()
            and (tangential <= mu * fz + tol).all()
            and (np.abs(lam[:, 3]) <= self.gamma * fz + tol).all()
        )


class _Feasibility(_Cones):
    """P(mu) for one grasp in Clarabel's form ``A x + s = b, s in K`` (x = Lambda, 4k)."""

    def __init__(self, grasp: Grasp, gamma: float, min_normal: float) -> None:
        import clarabel  # the conic solver, imported where it is used
        from scipy import sparse

        super().__init__(grasp, gamma, min_normal)
        self._clarabel, self._sparse = clarabel, sparse
        k = grasp.k
        n = 4 * k
        rows = [self.Dt]  # zero cone: D^T Lambda = F_o
        b = [np.zeros(6)]
        for i in range(k):  # nonnegative: f_z - f_min >= 0, gamma f_z -/+ m_z >= 0
            for sign in (0.0, 1.0, -1.0):
                r = np.zeros(n)
                r[4 * i + 2] = -1.0 if sign == 0.0 else -gamma
                r[4 * i + 3] = sign
                rows.append(r[None])
                b.append(np.array([-min_normal if sign == 0.0 else 0.0]))
        self._soc_row0 = sum(len(r) for r in rows)
        for i in range(k):  # second-order cone: (mu f_z, f_x, f_y); the mu entry is set later
            r = np.zeros((3, n))
            r[0, 4 * i + 2] = -1.0
            r[1, 4 * i + 0] = -1.0
            r[2, 4 * i + 1] = -1.0
            rows.append(r)
            b.append(np.zeros(3))
        self.A = np.vstack(rows)
        self.b = np.concatenate(b)
        # The sparse pattern for mu != 0, built once: only the k entries -mu change per solve
        # (the matrix equals scipy's conversion of the dense A, so the solves do not change).
        mu_rows = self._soc_row0 + 3 * np.arange(k)
        probe = self.A.copy()
        probe[mu_rows, 4 * np.arange(k) + 2] = -1.0
        self._A_csc = sparse.csc_matrix(probe)
        mu_mask = np.zeros(probe.shape, dtype=bool)
        mu_mask[mu_rows, 4 * np.arange(k) + 2] = True
        self._mu_entries = np.flatnonzero(
            mu_mask[self._A_csc.indices, np.repeat(np.arange(n), np.diff(self._A_csc.indptr))]
        )
        self.cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(3 * k)] + [
            clarabel.SecondOrderConeT(3) for _ in range(k)
        ]
        self.P = sparse.csc_matrix((n, n))
        self.q = np.zeros(n)
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self._solved = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
        self._infeasible = (
            clarabel.SolverStatus.PrimalInfeasible,
            clarabel.SolverStatus.AlmostPrimalInfeasible,
        )
        self.ray: Array | None = None
        self.solves = 0

    def solve(self, F_o: Array, mu: float) -> Array | None:
        """Finger forces (k, 4) that meet P(mu) (checked here), or None; an infeasible
        answer leaves Clarabel's dual ray in :attr:`ray` (a Farkas candidate, else None)."""
        b = self.b.copy()
        b[:6] = F_o
        solver = self._clarabel.DefaultSolver(
            self.P, self.q, self._matrix(mu), b, self.cones, self.settings
        )
        self.solves += 1
        result = solver.solve()
        self.ray = None
        if result.status not in self._solved:  # (Solved or AlmostSolved; never Infeasible)
            if result.status in self._infeasible:
                self.ray = np.asarray(result.z[:6], dtype=float)
            return None
        lam = np.asarray(result.x, dtype=float).reshape(self.k, 4)
        return lam if self.meets(lam, F_o, mu) else None

    def _matrix(self, mu: float) -> Any:
        """Clarabel's ``A`` at ``mu`` in CSC form: the stored pattern with the mu entries set
        (at ``mu = 0`` those entries vanish from the pattern, as in scipy's conversion)."""
        if mu == 0.0:
            A = self.A.copy()
            A[self._soc_row0 + 3 * np.arange(self.k), 4 * np.arange(self.k) + 2] = -mu
            return self._sparse.csc_matrix(A)
        # Clarabel copies the matrix into its own storage when a solver is built, so the
        # stored pattern is updated in place instead of copied per solve (same values).
        self._A_csc.data[self._mu_entries] = -mu
        return self._A_csc

    def descend(self, F_o: Array, mu: float, lam: Array) -> tuple[float, Array]:
        """One step of the normalised parametric method from forces ``lam`` (k, 4) of ratio
        ``mu``: ``min t`` over forces with ``|f_t,i| <= mu f_z,i + t n_i`` (``n_i`` the normal
        forces of ``lam``) and the other constraints of P; returns the ratio and forces of
        the solution (module docstring), or ``(mu, lam)`` when it does not improve them."""
        k, n = self.k, 4 * self.k
        nn = 6 + 3 * k  # rows of the zero and nonnegative cones
        A = np.zeros((nn + 1 + 3 * k, n + 1))  # columns: Lambda, t
        A[:nn, :n] = self.A[:nn]
        A[nn, n] = -1.0  # t >= -mu: keeps the problem bounded when the fingers can squeeze
        A[nn + 1 :, :n] = self.A[nn:]
        soc = nn + 1 + 3 * np.arange(k)
        A[soc, 4 * np.arange(k) + 2] = -mu
        A[soc, n] = -lam[:, 2]
        b = np.concatenate((F_o, self.b[6:nn], [mu], np.zeros(3 * k)))
        cones = [self._clarabel.ZeroConeT(6), self._clarabel.NonnegativeConeT(3 * k + 1)]
        cones += [self._clarabel.SecondOrderConeT(3) for _ in range(k)]
        q = np.zeros(n + 1)
        q[n] = 1.0
        P = self._sparse.csc_matrix((n + 1, n + 1))
        solver = self._clarabel.DefaultSolver(
            P, q, self._sparse.csc_matrix(A), b, cones, self.settings
        )
        self.solves += 1
        result = solver.solve()
        if result.status not in self._solved:
            return mu, lam
        x = np.asarray(result.x[:n], dtype=float).reshape(k, 4)
        # the optimum sits on the torsion and normal bounds: clip it onto them (the
        # equality residual this leaves is far inside the tolerance cone_ratio checks)
        x[:, 2] = np.maximum(x[:, 2], self.min_normal)
        x[:, 3] = np.clip(x[:, 3], -self.gamma * x[:, 2], self.gamma * x[:, 2])
        ratio = self.cone_ratio(x, F_o)
        return (ratio, x) if ratio < mu else (mu, lam)

    def tolerance_share(self, F_o: Array, mu: float, lam: Array) -> float:
        """How large the tolerance of :meth:`meets` is against the tangential load ``mu f_z``
        of forces ``lam`` (k, 4) of ratio ``mu`` [-] (:data:`FLOOR_GAP`)."""
        tol = FEASIBILITY_TOL * max(1.0, float(np.abs(F_o).max()))
        load = mu * float(lam[:, 2].min())
        return tol / load if load > 0.0 else math.inf

    def floor(self, F_o: Array, w: Array) -> float:
        """The largest ``mu`` below which the dual ray ``w`` (6,) proves P infeasible, by
        Farkas' lemma (module docstring); ``-inf`` when it proves nothing."""
        c = (self.Dt.T @ w).reshape(self.k, 4)  # D w: the ray seen by each contact
        a = c[:, 2] - self.gamma * np.abs(c[:, 3])  # c_z - gamma |c_m|
        tangential = np.hypot(c[:, 0], c[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            if not np.all(np.isfinite(c)) or np.any((tangential == 0.0) & (a < 0.0)):
                return -math.inf
            top = float(np.min(np.where(tangential > 0.0, a / tangential, math.inf)))
        A, B = float(a.sum()), float(tangential.sum())
        wF = float(w @ F_o)
        slack = _ROUNDING * float(np.abs(w).sum()) * max(1.0, float(np.abs(F_o).max()))
        fmin = self.min_normal
        if not top >= 0.0:
            return -math.inf
        if math.isfinite(top) and wF + slack < fmin * (A - top * B):
            sup = top
        elif fmin * B > 0.0:  # the bound on the right falls with mu: its root
            sup = min(top, (fmin * A - wF - slack) / (fmin * B))
        else:
            return -math.inf
        return sup * (1.0 - _ROUNDING) if sup > 0.0 else -math.inf

    def certificate(self, F_o: Array, mu_weight: float) -> tuple[float, Array]:
        """``(mu_c, lam)``: distributed forces (k, 4) (weights at ``mu_weight`` > 0) that
        meet ``P(mu)`` for every ``mu >= mu_c`` (module docstring); ``mu_c = inf`` when they
        fail the equality, the normal or the torsion constraints."""
        with np.errstate(all="ignore"):
            try:
                lam_all, residual = distribute_wrenches(
                    self.grasp, F_o[None], mu_weight, max(self.gamma, 1e-12)
                )
            except np.linalg.LinAlgError:  # degenerate weights: no certificate
                return math.inf, np.full((self.k, 4), np.nan)
        return self.cone_ratio(lam_all[0], F_o, float(residual[0])), lam_all[0]

    def shifted_ratio(self, basis: Array, F_o: Array) -> tuple[float, Array]:
        """``(cone_ratio, forces)`` of ``basis`` (k, 4) shifted by the least-norm correction
        that makes it realise ``F_o`` (module docstring)."""
        lam = basis.ravel()
        with np.errstate(all="ignore"):
            shifted = (lam + self.structure.pinv @ (F_o - self.Dt @ lam)).reshape(self.k, 4)
        return self.cone_ratio(shifted, F_o), shifted


def _bisect(
    problem: _Feasibility, F_o: Array, lo: float, hi_lam: Array, certified: tuple[float, Array]
) -> tuple[float, Array]:
    """mu* in (lo, MU_MAX] given forces ``hi_lam`` feasible at MU_MAX: bisection; a step at
    or above ``certified``'s ``mu_c`` takes its forces without a solve, and every solved step's
    forces lower ``mu_c`` to their own ratio; a step below the bracket's floor is infeasible
    without a solve (module docstring)."""
    mu_c, lam_c = certified
    hi, lam = MU_MAX, hi_lam
    if lo <= 0.0:
        at_zero = problem.solve(F_o, 0.0)
        if at_zero is not None:
            return 0.0, at_zero
        lo = 0.0
    if not math.isfinite(mu_c):
        mu_c, lam_c = problem.cone_ratio(hi_lam, F_o), hi_lam
    mu_c, lam_c, floor, keep = _bracket(problem, F_o, lo, (mu_c, lam_c))
    while hi - lo > RTOL * hi:
        mid = 0.5 * (lo + hi)
        if mid >= mu_c:
            found: Array | None = lam_c
        elif mid < floor:
            found = None
        else:
            found = problem.solve(F_o, mid)
            if found is None and problem.ray is not None and keep > 0.0:
                floor = max(floor, problem.floor(F_o, problem.ray) * keep)
        if found is None:
            lo = mid
        else:
            hi, lam = mid, found
            if found is not lam_c:  # a solver's forces, often well inside the cones
                ratio = problem.cone_ratio(found, F_o)
                if ratio < mu_c:
                    mu_c, lam_c = ratio, found
    return hi, lam


def _bracket(
    problem: _Feasibility, F_o: Array, lo: float, certified: tuple[float, Array]
) -> tuple[float, Array, float, float]:
    """``(mu_c, lam_c, floor, keep)``: certified forces of a lower ratio by descent, and the
    floor proven by the dual ray of a probe under ``mu_c``, times ``keep`` (one less the
    :data:`FLOOR_GAP` margin) (module docstring); the floor is ``-inf`` and ``keep`` 0 when
    none is proven or the bracket is not used (:data:`RESOLVED`)."""
    mu_c, lam_c = certified
    if not (math.isfinite(mu_c) and mu_c > lo):
        return mu_c, lam_c, -math.inf, 0.0
    mu_d, lam_d = _descent(problem, F_o, mu_c, lam_c)
    share = problem.tolerance_share(F_o, mu_d, lam_d)
    if not share <= RESOLVED:
        return mu_c, lam_c, -math.inf, 0.0
    keep = 1.0 - FLOOR_GAP * share
    for gap in PROBE_GAPS:
        probe = mu_d * (1.0 - gap)
        if probe <= lo:
            break
        found = problem.solve(F_o, probe)
        if found is not None:  # the descent stopped short of mu*: no floor from here
            ratio = problem.cone_ratio(found, F_o)
            return (ratio, found, -math.inf, 0.0) if ratio < mu_d else (mu_d, lam_d, -math.inf, 0.0)
        floor = problem.floor(F_o, problem.ray) if problem.ray is not None else -math.inf
        if floor > -math.inf:
            return mu_d, lam_d, floor * keep, keep
    return mu_d, lam_d, -math.inf, 0.0


def _descent(problem: _Feasibility, F_o: Array, mu: float, lam: Array) -> tuple[float, Array]:
    """Descent steps from forces ``lam`` of ratio ``mu`` until one gains less than
    :data:`DESCENT_TOL` of it, at most :data:`_DESCENTS` (one when the wrench fixes the
    normals: that step reaches mu* itself, module docstring)."""
    for _ in range(1 if problem.normals_fixed else _DESCENTS):
        ratio, lam_next = problem.descend(F_o, mu, lam)
        gained = mu - ratio
        mu, lam = ratio, lam_next
        if gained <= DESCENT_TOL * mu:
            break
    return mu, lam


def min_friction(
    grasp: Grasp, F_o: Array, gamma: float, min_normal: float = 0.0, *,
    method: Method = "auto",
) -> FrictionRequirement:  # fmt: skip
    """The least mu with which the fingers of ``grasp`` can apply the body wrench ``F_o``.

    Args:
        grasp: the grasp (its matrix ``D``).
        F_o: body wrench of the fingers on the dough (6,) [N, N m], ``[force; moment]``.
        gamma: torsional coefficient [m] >= 0 of each contact patch.
        min_normal: smallest admissible normal force f_min [N] >= 0.
        method: ``"auto"``: the compiled optimum where the wrench fixes the normal forces,
            else the conic bisection; ``"bisection"``: the conic bisection always (the
            reference; module docstring).

    Raises:
        GraspError: a wrench of the wrong shape or not finite, a negative ``gamma`` or
            ``min_normal``, or an unknown ``method``.
    """
    W = np.asarray(F_o, dtype=float)[None]
    return min_friction_along(grasp, W, gamma, min_normal, method=method)


def min_friction_along(
    grasp: Grasp, wrenches: Array, gamma: float, min_normal: float = 0.0, *,
    resume: FrictionRequirement | None = None, method: Method = "auto",
) -> FrictionRequirement:  # fmt: skip
    """The least mu that realises every wrench of a trajectory (N, 6) (module docstring).

    Args:
        grasp, gamma, min_normal, method: as :func:`min_friction`.
        wrenches: the trajectory's wrenches (N, 6) [N, N m].
        resume: this function's ``"ok"`` result on the first ``resume.samples`` of
            ``wrenches`` (same grasp, ``gamma``, ``min_normal`` and ``method``): the scan
            goes on from there, with the result (and solve count) of a scan from the start.

    Raises:
        GraspError: as :func:`min_friction`; ``resume`` that is not an ``"ok"`` scan of a
            prefix.
    """
    W = np.asarray(wrenches, dtype=float)
    if W.ndim != 2 or W.shape[1] != 6 or not np.all(np.isfinite(W)):
        raise GraspError("wrenches", f"must be finite, of shape (N, 6), got {W.shape}")
    if not (gamma >= 0.0 and min_normal >= 0.0):
        raise GraspError("gamma", f"and min_normal must be >= 0, got {gamma}, {min_normal}")
    if method not in ("auto", "bisection"):
        raise GraspError("method", f"must be 'auto' or 'bisection', got {method!r}")
    nan_forces = np.full((grasp.k, 4), np.nan)
    scan = _Scan(0.0, 0, nan_forces, nan_forces, 0, 0)
    if resume is not None:
        if resume.status != "ok" or not 0 < resume.samples <= len(W):
            raise GraspError("resume", "must be an 'ok' scan of a prefix of the wrenches")
        basis = resume.lam if resume.basis is None else resume.basis
        scan = _Scan(resume.mu, resume.index, resume.lam, basis, resume.samples, resume.solves)
    if method == "auto" and _structure(grasp).normals_fixed:
        return _compiled_scan(grasp, W, float(gamma), float(min_normal), scan)
    problem = _Feasibility(grasp, float(gamma), float(min_normal))
    problem.solves = scan.solves
    for i in range(scan.first, len(W)):
        if not scan.take(i, _sample(problem, W[i], i > 0, scan.mu, scan.basis)):
            return FrictionRequirement(math.inf, "infeasible", nan_forces, i, problem.solves, i)
    return scan.result(len(W), problem.solves)


@dataclass
class _Scan:
    """The state of a scan after ``first`` samples: the running maximum ``mu``, the sample
    ``worst`` that needs it and its forces ``worst_lam`` (k, 4), the ``basis`` (k, 4) the
    next sample's check starts from, the ``solves`` so far."""

    mu: float
    worst: int
    worst_lam: Array
    basis: Array
    first: int
    solves: int

    def take(self, i: int, outcome: tuple[bool, float, Array] | None) -> bool:
        """Apply sample ``i``'s :func:`_sample` outcome; False when it is infeasible."""
        if outcome is None:
            return False
        bisected, mu_i, lam_i = outcome
        if not bisected:
            self.basis = lam_i
        elif i == 0 or mu_i > self.mu:
            self.mu, self.worst, self.worst_lam, self.basis = mu_i, i, lam_i, lam_i
        return True

    def result(self, samples: int, solves: int) -> FrictionRequirement:
        return FrictionRequirement(
            self.mu, "ok", self.worst_lam, self.worst, solves, samples, self.basis
        )


def _sample(
    problem: _Feasibility, F_o: Array, checked: bool, mu: float, basis: Array
) -> tuple[bool, float, Array] | None:
    """One sample of the conic scan at the running maximum ``mu``: ``(False, mu, forces)``
    when forces meet ``P(mu)`` (the shifted basis, else a solve; only when ``checked``),
    else ``(True, mu_i, forces)`` of its bisection; None when it is infeasible."""
    if checked:
        ratio, shifted = problem.shifted_ratio(basis, F_o)
        if ratio <= mu:  # certified feasible at mu without a solve
            return False, mu, shifted
        keep = problem.solve(F_o, mu)
        if keep is not None:
            return False, mu, keep
    certified = problem.certificate(F_o, mu if mu > 0.0 else 1.0)
    at_max = certified[1] if certified[0] <= MU_MAX else problem.solve(F_o, MU_MAX)
    if at_max is None:
        return None
    return True, *_bisect(problem, F_o, mu, at_max, certified)


def _compiled_scan(
    grasp: Grasp, W: Array, gamma: float, min_normal: float, scan: _Scan
) -> FrictionRequirement:
    """:func:`min_friction_along` of a grasp whose wrench fixes the normal forces: the
    compiled scan (:func:`~tosscatch.grasp._friction_kernels.fixed_normal_scan`); a sample
    it leaves undecided goes to the conic bisection, and the scan resumes after it."""
    from tosscatch.grasp._friction_kernels import fixed_normal_scan

    st = _structure(grasp)
    Dt, W = np.ascontiguousarray(st.Dt), np.ascontiguousarray(W)
    basis, worst_lam = scan.basis.ravel().copy(), scan.worst_lam.ravel().copy()
    mu, worst = (scan.mu if scan.first > 0 else -1.0), scan.worst
    problem: _Feasibility | None = None  # built only for a sample left undecided
    solves, i = scan.solves, scan.first
    # the worst sample when the bisection decided it (a resumed worst is kept as it came)
    bisected_worst = scan.worst if scan.first > 0 else -1
    while True:
        stop, mu, worst, used = fixed_normal_scan(
            W, i, mu, worst, basis, worst_lam, Dt, st.pinv, st.null, st.dual_map,
            gamma, min_normal, FEASIBILITY_TOL,
        )  # fmt: skip
        solves += used
        if stop == len(W):
            break
        if problem is None:
            problem = _Feasibility(grasp, gamma, min_normal)
        before = problem.solves
        outcome = _sample(problem, W[stop], mu >= 0.0, max(mu, 0.0), basis.reshape(-1, 4))
        solves += problem.solves - before
        if outcome is None:
            nan_forces = np.full((grasp.k, 4), np.nan)
            return FrictionRequirement(math.inf, "infeasible", nan_forces, stop, solves, stop)
        was_bisected, mu_i, lam_i = outcome
        if not was_bisected:
            basis = lam_i.ravel().copy()
        elif mu < 0.0 or mu_i > mu:
            mu, worst, worst_lam, basis = mu_i, stop, lam_i.ravel().copy(), lam_i.ravel().copy()
            bisected_worst = stop
        i = stop + 1
    lam, mu = worst_lam.reshape(-1, 4), max(mu, 0.0)
    if len(W) and worst != bisected_worst:  # the compiled optimum's, recomputed from its forces
        ratio = _Cones(grasp, gamma, min_normal).cone_ratio(lam, W[worst])
        if not ratio <= mu * (1.0 + _ROUNDING):  # (numba's hypot may differ by an ulp)
            return min_friction_along(grasp, W, gamma, min_normal, method="bisection")
        mu = max(mu, ratio)
    return FrictionRequirement(mu, "ok", lam, worst, solves, len(W), basis.reshape(-1, 4))
