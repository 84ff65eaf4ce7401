"""The dough model: Satici eq. (6) as written, eq. (7), eq. (9), the disc inertia and shapes.

Contracts: eq. (6) equals d/dt(I w) + w x I w (algebraically and by finite differences of
I(t) w(t)); the disc inertia equals a quadrature of the solid cylinder; inertia rates equal
finite differences of the shape law; M_o^-1 (F - phi_o) equals the body accelerations; eq.
(7) in the body frame equals Newton in the world frame; bad input names its field.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.bodies import (
    ConstantShape,
    Dough,
    DoughState,
    MeasuredShape,
    SpinStretchShape,
    body_dynamics,
    euler_poincare_lhs,
)
from tosscatch.errors import BodyError
from tosscatch.lie import hat, vee


def _random_spd(rng: np.random.Generator) -> np.ndarray:
    A = rng.normal(size=(3, 3))
    return A @ A.T + 0.5 * np.eye(3)


def _random_sym(rng: np.random.Generator) -> np.ndarray:
    B = rng.normal(size=(3, 3))
    return B + B.T


@pytest.mark.parametrize("seed", range(20))
def test_vee_identity_behind_eq6(seed: int) -> None:
    # (w^ S + S^T w^)^v = (tr(S) 1 - S) w for S = I^-1 dI/dt (not symmetric in general).
    rng = np.random.default_rng(seed)
    I, I_dot, w = _random_spd(rng), _random_sym(rng), rng.normal(size=3)
    S = np.linalg.solve(I, I_dot)
    M = hat(w) @ S + S.T @ hat(w)
    assert np.allclose(vee(M), (np.trace(S) * np.eye(3) - S) @ w, atol=1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_eq6_as_written_equals_rate_of_body_momentum(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    I, I_dot = _random_spd(rng), _random_sym(rng)
    w, w_dot = rng.normal(size=3), rng.normal(size=3)
    lhs = euler_poincare_lhs(I, I_dot, w, w_dot)
    # Algebraic: I w' + dI/dt w + w x I w.
    assert np.allclose(lhs, I @ w_dot + I_dot @ w + np.cross(w, I @ w), rtol=1e-12, atol=1e-12)
    # Finite differences of L(t) = I(t) w(t) with I(t) = I + t dI/dt, w(t) = w + t w'.
    eps = 1e-6

    def L(s: float) -> np.ndarray:
        return (I + s * I_dot) @ (w + s * w_dot)

    dL = (L(eps) - L(-eps)) / (2 * eps)
    assert np.allclose(lhs, dL + np.cross(w, I @ w), rtol=1e-8, atol=1e-8)


def _disc_inertia_quadrature(m: float, r: float, h: float) -> np.ndarray:
    """Solid cylinder inertia by Gauss-Legendre in (rho, phi, z), independent of the model."""
    x, wq = np.polynomial.legendre.leggauss(12)
    rho = 0.5 * r * (x + 1.0)
    w_rho = 0.5 * r * wq
    phi = np.pi * (x + 1.0)
    w_phi = np.pi * wq
    z = 0.5 * h * x
    w_z = 0.5 * h * wq
    R_, P_, Z_ = np.meshgrid(rho, phi, z, indexing="ij")
    W = w_rho[:, None, None] * w_phi[None, :, None] * w_z[None, None, :] * R_  # dV = rho
    X, Y = R_ * np.cos(P_), R_ * np.sin(P_)
    density = m / (np.pi * r * r * h)
    pts = np.stack([X, Y, Z_], axis=-1)
    I = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            I[i, j] = density * np.sum(
                W * ((i == j) * np.sum(pts**2, -1) - pts[..., i] * pts[..., j])
            )
    return I


@pytest.mark.parametrize(("m", "r", "h"), [(0.4, 0.15, 0.01), (1.0, 0.1, 0.2), (0.2, 0.3, 0.05)])
def test_disc_inertia_matches_volume_quadrature(m: float, r: float, h: float) -> None:
    I = Dough(mass=m, radius=r, thickness=h).inertia(0.0)
    assert np.allclose(I, _disc_inertia_quadrature(m, r, h), rtol=1e-10, atol=1e-14)


def _measured() -> MeasuredShape:
    t = np.linspace(0.0, 0.8, 17)
    return MeasuredShape(t=t, r=0.15 + 0.02 * np.sin(3 * t), h=0.01 + 0.002 * np.cos(2 * t))


@pytest.mark.parametrize(
    "shape",
    [
        SpinStretchShape(r0=0.15, h0=0.01),
        SpinStretchShape(r0=0.12, h0=0.02, r_inf=0.1, tau=0.2, t0=-0.1),
        _measured(),
    ],
)
def test_inertia_rate_is_finite_difference_of_inertia(shape: object) -> None:
    dough = Dough(mass=0.4, shape=shape)  # type: ignore[arg-type]
    eps = 1e-6
    for t in (0.05, 0.33, 0.61):
        fd = (dough.inertia(t + eps) - dough.inertia(t - eps)) / (2 * eps)
        assert np.allclose(dough.inertia_rate(t), fd, rtol=1e-6, atol=1e-10)


def test_spin_stretch_shape_conserves_volume_and_relaxes() -> None:
    shape = SpinStretchShape(r0=0.15, h0=0.01, tau=0.3)
    t = np.linspace(0.0, 3.0, 50)
    r, h = shape.radius(t), shape.thickness(t)
    assert np.allclose(np.pi * r**2 * h, np.pi * 0.15**2 * 0.01, rtol=1e-14)
    assert np.all(np.diff(r) > 0)
    assert abs(float(shape.radius(30.0)) - 0.165) < 1e-12
    assert float(shape.radius(-1.0)) == pytest.approx(0.15)
    assert float(shape.radius_rate(-1.0)) == 0.0


def test_measured_shape_interpolates_samples_and_holds_outside() -> None:
    shape = _measured()
    assert np.allclose(shape.radius(shape.t), shape.r, atol=1e-15)
    assert np.allclose(shape.thickness(shape.t), shape.h, atol=1e-15)
    assert float(shape.radius(5.0)) == pytest.approx(float(shape.r[-1]))
    assert float(shape.radius_rate(5.0)) == 0.0


def _random_state(rng: np.random.Generator, t: float = 0.0) -> DoughState:
    return DoughState(
        p=rng.normal(size=3),
        v=rng.normal(size=3),
        R=pin.exp3(rng.normal(size=3)),
        omega=rng.normal(size=3) * 5,
        t=t,
    )


@pytest.mark.parametrize("seed", range(10))
def test_mass_matrix_and_bias_wrench_reproduce_body_dynamics(seed: int) -> None:
    # Satici eq. (9): M_o V' + phi_o = F_o.
    rng = np.random.default_rng(200 + seed)
    dough = Dough(mass=0.4, shape=SpinStretchShape(r0=0.15, h0=0.01, tau=0.2))
    state = _random_state(rng, t=0.1)
    F = rng.normal(size=6)
    M = dough.mass_matrix(state.t)
    phi = dough.bias_wrench(state.R, state.twist_body, state.t)
    accel = body_dynamics(dough, state, F)
    assert np.allclose(M @ accel + phi, F, rtol=1e-12, atol=1e-12)
    assert np.allclose(np.linalg.solve(M, F - phi), accel, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_eq7_in_body_frame_is_newton_in_world_frame(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    dough = Dough(mass=0.7, radius=0.2, thickness=0.02)
    state = _random_state(rng)
    F = rng.normal(size=6)
    dv_body = body_dynamics(dough, state, F)[:3]
    # d/dt (R v_b) = R (v_b' + w x v_b) must equal R f / m - gamma e3.
    a_world = state.R @ (dv_body + np.cross(state.omega, state.v_body))
    assert np.allclose(a_world, state.R @ F[:3] / 0.7 - np.array([0, 0, 9.81]), atol=1e-12)


def test_dough_defaults_and_rigid_flag() -> None:
    d = Dough(mass=0.4, radius=0.15, thickness=0.01)
    assert d.is_rigid
    assert d.principal_inertia() == pytest.approx(
        (0.4 * (3 * 0.15**2 + 0.01**2) / 12, 0.2 * 0.15**2)
    )
    assert isinstance(d.shape, ConstantShape)
    assert np.allclose(d.inertia_rate(1.0), 0.0)
    s = Dough(mass=0.4, shape=SpinStretchShape(r0=0.15, h0=0.01))
    assert not s.is_rigid
    assert s.radius == pytest.approx(0.15)
    assert s.thickness == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mass": 0.0, "radius": 0.1, "thickness": 0.01}, "mass"),
        ({"mass": -1.0, "radius": 0.1, "thickness": 0.01}, "mass"),
        ({"mass": math.nan, "radius": 0.1, "thickness": 0.01}, "mass"),
        ({"mass": 0.4, "radius": 0.0, "thickness": 0.01}, "radius"),
        ({"mass": 0.4, "radius": 0.1, "thickness": -0.01}, "thickness"),
        ({"mass": 0.4, "radius": math.inf, "thickness": 0.01}, "radius"),
        ({"mass": 0.4, "thickness": 0.01}, "radius"),
        (
            {"mass": 0.4, "radius": 0.2, "shape": SpinStretchShape(r0=0.15, h0=0.01)},
            "shape",
        ),
        ({"mass": 0.4, "shape": object()}, "shape"),
    ],
)
def test_bad_dough_parameters_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(BodyError) as info:
        Dough(**kwargs)
    assert info.value.field == field
    assert field in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"r0": 0.0, "h0": 0.01}, "r0"),
        ({"r0": 0.1, "h0": -1.0}, "h0"),
        ({"r0": 0.1, "h0": 0.01, "tau": 0.0}, "tau"),
        ({"r0": 0.1, "h0": 0.01, "r_inf": -0.2}, "r_inf"),
    ],
)
def test_bad_spin_stretch_parameters_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(BodyError) as info:
        SpinStretchShape(**kwargs)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("t", "r", "h", "field"),
    [
        ([0.0], [0.1], [0.01], "t"),
        ([0.0, 0.0], [0.1, 0.1], [0.01, 0.01], "t"),
        ([0.0, 1.0], [0.1, -0.1], [0.01, 0.01], "r"),
        ([0.0, 1.0], [0.1, 0.1], [0.01, 0.0], "h"),
        ([0.0, 1.0], [0.1, math.nan], [0.01, 0.01], "r"),
        ([0.0, 1.0], [0.1, 0.1, 0.1], [0.01, 0.01], "r"),
    ],
)
def test_bad_measured_shape_names_the_field(t: list, r: list, h: list, field: str) -> None:
    with pytest.raises(BodyError) as info:
        MeasuredShape(t=np.array(t), r=np.array(r), h=np.array(h))
    assert info.value.field == field


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"p": [0.0, math.nan, 0.0]}, "p"),
        ({"v": [0.0, 0.0]}, "v"),
        ({"R": np.diag([1.0, 1.0, 1.1])}, "R"),
        ({"R": np.diag([1.0, 1.0, -1.0])}, "R"),
        ({"omega": [0.0, 0.0, math.inf]}, "omega"),
        ({"t": math.nan}, "t"),
    ],
)
def test_bad_state_names_the_field(overrides: dict, field: str) -> None:
    kwargs = {"p": np.zeros(3), "v": np.zeros(3), "R": np.eye(3), "omega": np.zeros(3)}
    kwargs.update(overrides)
    with pytest.raises(BodyError) as info:
        DoughState(**kwargs)
    assert info.value.field == field


def test_state_arrays_are_read_only_copies() -> None:
    p = np.zeros(3)
    s = DoughState(p=p, v=np.zeros(3), R=np.eye(3), omega=np.zeros(3))
    p[0] = 1.0
    assert s.p[0] == 0.0
    with pytest.raises(ValueError):
        s.p[0] = 2.0


def test_dataclass_replace_keeps_the_dough_consistent() -> None:
    d = Dough(mass=0.4, radius=0.15, thickness=0.01)
    wider = dataclasses.replace(d, radius=0.2)
    assert wider.inertia()[2, 2] == pytest.approx(0.5 * 0.4 * 0.2**2)
    s = Dough(mass=0.4, shape=SpinStretchShape(r0=0.15, h0=0.01))
    heavier = dataclasses.replace(s, mass=0.8)
    assert np.allclose(heavier.inertia(0.3), 2 * s.inertia(0.3))
