"""Shared input validation: every rejection names the field and the valid range."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch import _validate as v
from tosscatch.errors import InputError, PlanningError


def test_accepts_and_copies() -> None:
    src = [1, 2, 3]
    out = v.vector(src, 3, "x")
    assert out.dtype == np.float64 and out.tolist() == [1.0, 2.0, 3.0]
    R = np.eye(3)
    assert v.rotation(R, "R") is not R
    assert v.spd(np.diag([1.0, 2.0]), "K").shape == (2, 2)
    assert v.transform(np.eye(4), "T").shape == (4, 4)
    assert v.in_range(0.5, 0.0, 1.0, "a") == 0.5
    assert v.matrix(np.zeros((2, 5)), (2, None), "A").shape == (2, 5)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: v.vector([1.0, 2.0], 3, "x"), r"x: must have shape \(3,\)"),
        (lambda: v.vector([1.0, np.inf, 0.0], 3, "x"), "x: must be finite"),
        (lambda: v.vector(["a", "b", "c"], 3, "x"), "x: must be numeric"),
        (lambda: v.scalar("1", "s"), "s: must be a number"),
        (lambda: v.scalar(True, "s"), "s: must be a number"),
        (lambda: v.positive(0.0, "m"), r"m: must be > 0, got 0.0"),
        (lambda: v.nonnegative(-1.0, "l_h"), "l_h: must be >= 0"),
        (lambda: v.in_range(2.0, 0.0, 1.0, "alpha"), r"alpha: must be in \[0.0, 1.0\]"),
        (lambda: v.rotation(2 * np.eye(3), "R"), "R: must be orthonormal"),
        (lambda: v.rotation(-np.eye(3), "R"), r"R: must have det\(R\) = \+1"),
        (lambda: v.spd([[1.0, 2.0], [0.0, 1.0]], "K_d"), "K_d: must be symmetric"),
        (lambda: v.spd(np.diag([1.0, -1.0]), "K_d"), "K_d: must be positive definite"),
        (lambda: v.matrix(np.zeros((2, 2)), (3, None), "A"), r"A: must have shape \(3, \*\)"),
    ],
)
def test_rejections_name_the_field(call, message: str) -> None:
    with pytest.raises(InputError, match=message):
        call()


def test_the_requested_error_class_is_raised() -> None:
    with pytest.raises(PlanningError) as info:
        v.positive(-1.0, "alpha", PlanningError)
    assert info.value.field == "alpha"
