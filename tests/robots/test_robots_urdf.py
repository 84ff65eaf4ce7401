"""A 3-link arm written as URDF by the test agrees with the same arm built from screws."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tosscatch.errors import RobotError
from tosscatch.robots import LinkInertia, Robot

# (origin xyz, origin rpy, axis) of each revolute joint, relative to the parent link frame.
JOINTS = [
    ((0.0, 0.0, 0.10), (0.0, 0.0, 0.3), (0.0, 0.0, 1.0)),
    ((0.0, 0.05, 0.30), (0.4, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ((0.25, 0.0, 0.0), (0.0, -0.2, 0.1), (0.0, 0.6, 0.8)),
]
# (mass, inertial origin xyz, inertial rpy, (ixx, iyy, izz, ixy, ixz, iyz)) per link.
LINKS = [
    (1.5, (0.0, 0.0, 0.05), (0.0, 0.0, 0.0), (0.01, 0.012, 0.008, 0.001, 0.0, 0.0)),
    (2.0, (0.1, 0.0, 0.15), (0.2, 0.1, 0.0), (0.03, 0.031, 0.005, 0.0, 0.002, 0.0)),
    (0.8, (0.12, 0.01, 0.0), (0.0, 0.0, 0.5), (0.002, 0.01, 0.011, 0.0, 0.0, 0.0005)),
]
TOOL = ((0.2, 0.0, 0.02), (np.pi / 2, 0.0, 0.0))  # fixed joint link3 -> ee_link


def _urdf() -> str:
    def origin(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> str:
        return f'<origin xyz="{" ".join(map(repr, xyz))}" rpy="{" ".join(map(repr, rpy))}"/>'

    parts = ['<?xml version="1.0"?>', '<robot name="three_link">', '<link name="base_link"/>']
    for i, ((xyz, rpy, axis), (m, cxyz, crpy, I)) in enumerate(
        zip(JOINTS, LINKS, strict=True), start=1
    ):
        ixx, iyy, izz, ixy, ixz, iyz = I
        parent = "base_link" if i == 1 else f"link{i - 1}"
        parts += [
            f'<link name="link{i}"><inertial>{origin(cxyz, crpy)}<mass value="{m!r}"/>'
            f'<inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{izz!r}" ixy="{ixy!r}" ixz="{ixz!r}"'
            f' iyz="{iyz!r}"/></inertial></link>',
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="link{i}"/>{origin(xyz, rpy)}<axis xyz="{" ".join(map(repr, axis))}"/>'
            '<limit lower="-10" upper="10" effort="100" velocity="10"/></joint>',
        ]
    parts += [
        '<link name="ee_link"/>',
        '<joint name="ee_fixed" type="fixed"><parent link="link3"/><child link="ee_link"/>'
        f"{origin(*TOOL)}</joint>",
        "</robot>",
    ]
    return "\n".join(parts)


def _T(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # URDF: Rz(y) Ry(p) Rx(r)
    T[:3, 3] = xyz
    return T


def _same_arm_from_screws() -> Robot:
    """Chain the URDF origins by hand to get w_i, q_i, g_st(0) and base-frame inertias."""
    T = np.eye(4)
    omegas, points, links = [], [], []
    for (xyz, rpy, axis), (m, cxyz, crpy, I) in zip(JOINTS, LINKS, strict=True):
        T = T @ _T(xyz, rpy)
        a = np.array(axis) / np.linalg.norm(axis)
        omegas.append(T[:3, :3] @ a)
        points.append(T[:3, 3])
        ixx, iyy, izz, ixy, ixz, iyz = I
        I_c = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        T_c = T @ _T(cxyz, crpy)
        links.append(LinkInertia(m, T_c[:3, 3], T_c[:3, :3] @ I_c @ T_c[:3, :3].T))
    home = T @ _T(*TOOL)
    return Robot.from_screws(np.array(omegas), np.array(points), home, links)


@pytest.fixture
def urdf_file(tmp_path: Path) -> Path:
    path = tmp_path / "three_link.urdf"
    path.write_text(_urdf())
    return path


def test_urdf_arm_equals_screw_arm(urdf_file: Path) -> None:
    from_urdf = Robot.from_urdf(urdf_file, tool_frame="ee_link")
    from_screws = _same_arm_from_screws()
    assert from_urdf.n == 3
    assert "tool" in from_urdf.frame_names and "ee_link" in from_urdf.frame_names
    np.testing.assert_allclose(from_urdf.screws, from_screws.screws, atol=1e-12)
    np.testing.assert_allclose(from_urdf.home_pose, from_screws.home_pose, atol=1e-12)
    lo, hi = from_urdf.joint_limits
    np.testing.assert_allclose(lo, -10.0)
    np.testing.assert_allclose(hi, 10.0)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 3)
        qd = rng.normal(size=3)
        a, b = from_urdf.dynamics_terms(q, qd), from_screws.dynamics_terms(q, qd)
        for key in ("g_st", "J_body", "Jdot_body", "M", "C", "N"):
            np.testing.assert_allclose(getattr(a, key), getattr(b, key), atol=1e-12, err_msg=key)
        np.testing.assert_allclose(from_urdf.fk(q, "ee_link"), from_urdf.fk(q), atol=1e-15)


def test_urdf_errors_name_the_field(tmp_path: Path, urdf_file: Path) -> None:
    with pytest.raises(RobotError, match=r"^path: .*does not exist"):
        Robot.from_urdf(tmp_path / "missing.urdf", tool_frame="ee_link")
    with pytest.raises(RobotError, match=r"^tool_frame: .*available frames"):
        Robot.from_urdf(urdf_file, tool_frame="hand")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(RobotError, match=r"^path:"):
        Robot.from_urdf(broken, tool_frame="a")
