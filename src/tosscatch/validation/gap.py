"""The fingertips' gap below the dough: in the run's record and in MuJoCo's scene.

Ours: a fingertip's gap is the distance of its contact point (the run's point finger,
``finger_points_tool``) below the dough's lower face along the dough's normal,
``n . (c - p) - h / 2`` (:func:`tosscatch.grasp.hand_clearance`), negative inside the
dough. MuJoCo's: the signed distance between that fingertip's sphere (its top at the same
point, :mod:`.scene`) and the dough's cylinder (``mj_geomDistance``). With the dough's normal
at an angle ``theta`` to the tool's z-axis MuJoCo's is ``r_tip (1 - cos theta)`` shorter (the
sphere's point nearest the face is not its top): 0.03 micrometres at the default run's 0.19
degrees.

The run models no contact before its contact sample, so its recorded hand may reach the
dough's face earlier and move on inside it (:func:`first_touch`); a replay restarted there
would start in penetration and MuJoCo would push the dough out in one step. The catch
replay therefore restarts where the record's fingertips are still clear of the dough
(:func:`catch_start_index`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tosscatch._validate import Array
from tosscatch.grasp import hand_clearance
from tosscatch.validation.record import RunRecord

__all__ = ["FirstTouch", "catch_start_index", "first_touch", "mujoco_gaps", "record_gaps"]

_ROUNDING = 1e-9  # [m] a fingertip this close counts as on the face, not inside the dough


def _fingertips_world(record: RunRecord, indices: Array) -> Array:
    """The fingertip points (n, k, 3) [m], world, at the samples ``indices``."""
    T = record.T_world_tool[indices]
    return np.einsum("nij,kj->nki", T[:, :3, :3], record.finger_points_tool) + T[:, None, :3, 3]


def record_gaps(record: RunRecord, indices: ArrayLike) -> Array:
    """Each fingertip's gap (n, k) [m] below the recorded dough at the samples ``indices``
    (``inf`` where a fingertip is not under the disc)."""
    idx = np.asarray(indices, dtype=int).reshape(-1)
    pts = _fingertips_world(record, idx)
    T_d, r, h = record.T_world_dough[idx], record.dough_radius[idx], record.dough_thickness[idx]
    return np.stack(
        [hand_clearance(T_d, r, h, pts[:, i : i + 1]).per_sample for i in range(pts.shape[1])],
        axis=1,
    )


def mujoco_gaps(mujoco: Any, scene: Any, max_distance: float = 0.05) -> Array:
    """MuJoCo's signed distance (k,) [m] of each fingertip sphere to the dough cylinder at the
    scene's current state (``mj_forward`` done); ``max_distance`` caps the search [m]."""
    scratch = np.zeros(6)
    return np.array(
        [
            mujoco.mj_geomDistance(
                scene.model, scene.data, scene.dough_geom, g, max_distance, scratch
            )
            for g in scene.hand_geoms[: scene.fingers]
        ]
    )


@dataclass(frozen=True)
class FirstTouch:
    """Where the record's hand first reaches the dough's face before the contact sample.

    Attributes:
        time: the first instant [s] a fingertip's gap reaches 0 after the last sample before
            the contact at which every fingertip is clear (linear between samples); ``None``
            when the fingertips stay clear until the contact sample.
        lead: the contact time minus ``time`` [s] (0 without a touch).
        overlap: the deepest recorded fingertip inside the dough from ``time`` to the
            contact [m] (>= 0).
        normal_speed: the touching fingertip's approach speed [m/s] into the dough along
            the tool's z-axis at ``time``; slip_speed: its tangential speed relative to the
            dough's material point there [m/s] (both linear between samples).
    """

    time: float | None
    lead: float
    overlap: float
    normal_speed: float
    slip_speed: float


def _relative_velocity(record: RunRecord, k: int, finger: int) -> tuple[float, float]:
    """Approach speed and slip [m/s] of ``finger`` against the dough at sample ``k``."""
    T_t, T_d = record.T_world_tool[k], record.T_world_dough[k]
    V_t, V_d = record.V_tool_body[k], record.V_dough_body[k]
    x = T_t[:3, :3] @ record.finger_points_tool[finger] + T_t[:3, 3]
    v_t = T_t[:3, :3] @ (V_t[:3] + np.cross(V_t[3:], T_t[:3, :3].T @ (x - T_t[:3, 3])))
    v_d = T_d[:3, :3] @ (V_d[:3] + np.cross(V_d[3:], T_d[:3, :3].T @ (x - T_d[:3, 3])))
    rel, z = v_d - v_t, T_t[:3, 2]
    return float(-(rel @ z)), float(np.linalg.norm(rel - (rel @ z) * z))


def first_touch(record: RunRecord) -> FirstTouch:
    """The record's first touch before its contact sample (:class:`FirstTouch`)."""
    ri, ci = record.release_index, record.contact_index
    idx = np.arange(ri + 1, ci + 1)
    if idx.size == 0:
        return FirstTouch(None, 0.0, 0.0, 0.0, 0.0)
    gaps = record_gaps(record, idx)
    least = gaps.min(axis=1)
    inside = np.flatnonzero(least < -_ROUNDING)
    if inside.size == 0 or inside[-1] < idx.size - 1:
        return FirstTouch(None, 0.0, 0.0, 0.0, 0.0)  # clear at the contact sample itself
    clear = np.flatnonzero(least >= -_ROUNDING)
    j = int(clear[-1]) + 1 if clear.size else 0  # the first sample of the final overlap
    finger = int(np.argmin(gaps[j]))
    if j == 0:  # inside from the first sample after the release: no crossing to interpolate
        k0, s = int(idx[0]), 0.0
        normal, slip = _relative_velocity(record, k0, finger)
    else:
        k0 = int(idx[j - 1])
        s = float(least[j - 1] / (least[j - 1] - least[j]))
        (n0, t0), (n1, t1) = (_relative_velocity(record, k, finger) for k in (k0, k0 + 1))
        normal, slip = (1.0 - s) * n0 + s * n1, (1.0 - s) * t0 + s * t1
    time = float(record.t[k0] + s * (record.t[min(k0 + 1, ci)] - record.t[k0]))
    return FirstTouch(
        time=time,
        lead=float(record.t[ci]) - time,
        overlap=float(-np.min(least[j:])),
        normal_speed=normal,
        slip_speed=slip,
    )


def catch_start_index(record: RunRecord, lead: float, clearance: float) -> int:
    """The latest sample at least ``lead`` [s] before the contact at which every recorded
    fingertip is at least ``clearance`` [m] below the dough (the release sample when none)."""
    ci, ri = record.contact_index, record.release_index
    t_c = float(record.t[ci])
    latest = int(np.searchsorted(record.t, t_c - lead, side="right")) - 1
    latest = min(max(latest, ri), ci)
    idx = np.arange(ri, latest + 1)
    clear = np.flatnonzero(record_gaps(record, idx).min(axis=1) >= clearance)
    return int(idx[clear[-1]]) if clear.size else ri
