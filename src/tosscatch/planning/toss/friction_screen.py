r"""The exact friction requirement of many wrenches, with a cheap screen before the exact scan.

:func:`~tosscatch.grasp.min_friction_along` solves a problem at every sample that its
running maximum and the shifted forces of the last sample do not cover: a compiled optimum
where the wrench fixes the normal forces (tens of microseconds), a Clarabel solve (about a
millisecond) otherwise; a 1.6 s toss at 1 kHz has 1600 samples. Most of them need far less
friction than the worst, and for those a sufficient certificate is cheaper still and
batched: if the weighted least-squares finger forces of
:func:`~tosscatch.grasp.distribute_wrench` (computed at the running ``mu``) realise the wrench
and lie inside every cone at that ``mu`` (normal force at least ``f_min``, tangential within
``mu f_n``, torsion within ``gamma f_n``), then ``P(mu)`` is feasible, so that sample needs at
most ``mu``. Hence

    mu* = max(mu*(worst few by a demand estimate), mu*(samples the screen does not clear)),

the same number as :func:`~tosscatch.grasp.min_friction_along` on all samples (to the
per-sample precision of its method; the tests check it); only the cost changes.

Where the wrench fixes the normal forces (fingers under the dough, :func:`normals_fixed`)
the compiled scan is cheaper than the certificate: its shifted forces clear a sample below
the running maximum in a fraction of the batched distribution's time (the default run's
planned toss: 0.4-0.7 ms for the scan of its 1600 samples after the worst four, 7-12 ms for
their certificate, at load 3-4). There the screen is that one scan, the worst few first,
then the rest in time order (a neighbour's shifted forces clear the most samples).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tosscatch._validate import Array
from tosscatch.grasp import FrictionRequirement, Grasp, distribute_wrenches, min_friction_along
from tosscatch.grasp.friction import FEASIBILITY_TOL

__all__ = ["HEAD", "normals_fixed", "screened_min_friction"]

HEAD = 4
"""Samples solved exactly first (the likeliest worst), which set the screen's ``mu``."""


def _cleared(grasp: Grasp, F_o: Array, mu: float, gamma: float, f_min: float) -> NDArray[np.bool_]:
    """Per wrench (N, 6): do the distributed forces certify ``P(mu)`` (module docstring)?

    One batched distribution for all samples; a sample whose weighting is degenerate (e.g.
    ``mu = 0``) gets no certificate.
    """
    try:
        with np.errstate(all="ignore"):
            lam, residual = distribute_wrenches(grasp, F_o, mu, max(gamma, 1e-12))
    except np.linalg.LinAlgError:  # find the degenerate samples one by one
        if len(F_o) <= 1:
            return np.zeros(len(F_o), dtype=bool)
        return np.concatenate([_cleared(grasp, F[None], mu, gamma, f_min) for F in F_o])
    scale = np.maximum(1.0, np.max(np.abs(F_o), axis=1))
    fz = lam[:, :, 2]
    with np.errstate(invalid="ignore"):  # a non-finite distribution compares False
        return np.asarray(
            np.all(np.isfinite(lam), axis=(1, 2))
            & (residual <= FEASIBILITY_TOL * scale)
            & np.all(fz >= f_min, axis=1)
            & np.all(np.hypot(lam[:, :, 0], lam[:, :, 1]) <= mu * fz, axis=1)
            & np.all(np.abs(lam[:, :, 3]) <= gamma * fz, axis=1)
        )


def screened_min_friction(
    grasp: Grasp, wrenches: Array, gamma: float, min_normal: float, order: NDArray[np.intp],
    resume: FrictionRequirement | None = None,
) -> FrictionRequirement:  # fmt: skip
    """The least mu realising every wrench (N, 6), as :func:`min_friction_along` (module
    docstring); ``order`` visits the samples worst first (a permutation of ``range(N)``);
    ``resume``: :func:`min_friction_along` of ``wrenches[order[:m]]``, ``m <= HEAD``, already
    computed (the exact scan of the head goes on from it)."""
    W = np.asarray(wrenches, dtype=float)
    if len(W) == 0:
        return min_friction_along(grasp, W.reshape(0, 6), gamma, min_normal)
    if normals_fixed(grasp):  # the compiled scan: the worst few, then in time order
        m = HEAD if resume is None else max(HEAD, resume.samples)
        visit = np.concatenate((order[:m], np.sort(order[m:]))).astype(np.intp)
        return _mapped(min_friction_along(grasp, W[visit], gamma, min_normal, resume=resume), visit)
    head = np.asarray(order[:HEAD])
    first = min_friction_along(grasp, W[head], gamma, min_normal, resume=resume)
    if first.status != "ok":
        return _mapped(first, head)
    tail = np.asarray(order[HEAD:], dtype=np.intp)
    idx = tail[~_cleared(grasp, W[tail], first.mu, gamma, min_normal)]
    if not len(idx):
        return _mapped(first, head)
    second = min_friction_along(grasp, W[idx], gamma, min_normal)
    solves = first.solves + second.solves
    if second.status != "ok" or second.mu > first.mu:
        return _mapped(second, idx, solves)
    return _mapped(first, head, solves)


_NULL_TOL = 1e-9  # [-] relative singular value (and normal component) counted as zero
_FIXED: dict[bytes, bool] = {}  # by D's bytes: a run has a grasp or two
_FIXED_KEPT = 32


def normals_fixed(grasp: Grasp) -> bool:
    """Does the wrench fix the finger's normal forces, i.e. does no internal force (no
    vector of the null space of ``D^T``) move one? Then the exact requirement of a wrench
    has a compiled method (:mod:`tosscatch.grasp.friction`), cached by ``D``."""
    D = np.ascontiguousarray(grasp.D, dtype=float)
    key = D.tobytes() + bytes(str(D.shape), "ascii")
    fixed = _FIXED.get(key)
    if fixed is None:
        _, sigma, Vt = np.linalg.svd(D.T)
        null = Vt[int(np.sum(sigma > sigma[0] * _NULL_TOL)) :]  # (r, 4k)
        fixed = bool(np.abs(null[:, 2::4]).max(initial=0.0) <= _NULL_TOL)
        if len(_FIXED) >= _FIXED_KEPT:
            _FIXED.clear()
        _FIXED[key] = fixed
    return fixed


def _mapped(
    req: FrictionRequirement, idx: NDArray[np.intp], solves: int | None = None
) -> FrictionRequirement:
    """``req`` with its sample index mapped back to the full trajectory."""
    return FrictionRequirement(
        req.mu, req.status, req.lam, int(idx[req.index]) if len(idx) else 0,
        req.solves if solves is None else solves,
    )  # fmt: skip
