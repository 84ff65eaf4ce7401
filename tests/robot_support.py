"""Shared helpers of the tests on URDF arms: whether the catalogue's URDFs are installed, and
limit usage recomputed from logged samples (independently of ``tosscatch.robots``)."""

from __future__ import annotations

import importlib.metadata

import numpy as np
import pytest

try:
    importlib.metadata.distribution("example-robot-data")
    HAVE_ERD = True
except importlib.metadata.PackageNotFoundError:
    HAVE_ERD = False

#: Skip a test (or a module, as ``pytestmark``) without the ``robots`` extra.
needs_erd = pytest.mark.skipif(not HAVE_ERD, reason="needs tosscatch[robots]")


def usage_from_samples(
    robot, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> dict[str, np.ndarray]:  # type: ignore[no-untyped-def]
    """Per-joint peak |value| / limit from samples (position: from the range's centre)."""
    lo, hi = robot.position_limits
    finite = np.isfinite(lo) & np.isfinite(hi)
    centre = np.where(finite, 0.5 * (lo + hi), 0.0)
    half = np.where(finite, 0.5 * (hi - lo), np.inf)
    return {
        "position": np.max(np.abs(q - centre) / half, axis=0),
        "velocity": np.max(np.abs(qd) / robot.velocity_limits, axis=0),
        "torque": np.max(np.abs(tau) / robot.torque_limits, axis=0),
    }
