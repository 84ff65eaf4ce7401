"""The arm drawn from its URDF's meshes: poses against the reduced arm, normals, fallbacks."""

from __future__ import annotations

import base64
import struct

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from robot_support import needs_erd
from tosscatch.robots import CATALOGUE, example_robot_data_dir
from tosscatch.scenarios.pizza.arm import build_arm
from tosscatch.scenarios.pizza.config import RobotParams
from tosscatch.viz.animation import decode_page_data, render_html
from tosscatch.viz.arm_meshes import _with_facet_normals, arm_meshes
from tosscatch.viz.scene import scene_from_run


def _summary(name: str) -> dict:
    return {"scenario": "pizza", "params": {"gravity": 9.81, "robot": {"name": name}}}


def _joint_path(robot, count: int) -> np.ndarray:
    rng = np.random.default_rng(5)
    lo, hi = robot.position_limits
    lo, hi = np.maximum(lo, -3.0), np.minimum(hi, 3.0)
    return rng.uniform(lo, hi, size=(count, robot.n))


@needs_erd
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_every_mesh_rides_on_its_link_of_the_reduced_arm(name: str) -> None:
    # Two models of one file: the meshes are posed on Pinocchio's model of the whole URDF
    # (mounted here), the arm's frames come from the reduced, mounted model of the pipeline.
    robot = build_arm(RobotParams(name=name), 9.81)
    q = _joint_path(robot, 4)
    meshes = arm_meshes(_summary(name), q)
    assert len(meshes) >= robot.n
    path = str(example_robot_data_dir() / CATALOGUE[name].urdf)
    full = pin.buildModelFromUrdf(path)
    share = str(example_robot_data_dir().parents[1])  # package://example-robot-data/...
    geom = pin.buildGeomFromUrdf(full, path, pin.GeometryType.COLLISION, package_dirs=[share])
    by_name = {g.name: g for g in geom.geometryObjects}
    for mesh in meshes:
        g = by_name[mesh.name]
        parent = full.names[g.parentJoint]  # a geometry's placement is in its joint's frame
        for i in range(q.shape[0]):
            # The universe stays at the world origin; the base link sits at the mounting.
            T_parent = robot.T_world_base if g.parentJoint == 0 else robot.fk(q[i], parent)
            expected = T_parent @ g.placement.homogeneous
            np.testing.assert_allclose(mesh.T_world_mesh[i], expected, atol=1e-9)


def test_zero_facet_normals_are_recomputed_from_the_vertices() -> None:
    vertices = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 3.0]], dtype="<f4")
    record = struct.pack("<3f", 0.0, 0.0, 0.0) + vertices.tobytes() + b"\0\0"
    data = b"h" * 80 + struct.pack("<I", 1) + record
    fixed = _with_facet_normals(data)
    assert len(fixed) == len(data) and fixed[:84] == data[:84]
    normal = np.frombuffer(fixed, "<f4", 3, 84)
    np.testing.assert_allclose(normal, [0.0, -1.0, 0.0])  # (x) cross (z) = -y, unit
    np.testing.assert_array_equal(np.frombuffer(fixed, "<f4", 9, 96), vertices.ravel())
    assert _with_facet_normals(b"solid x\nendsolid x\n") == b"solid x\nendsolid x\n"


def test_rodyman_and_unknown_summaries_have_no_meshes() -> None:
    q = np.zeros((3, 7))
    assert arm_meshes(_summary("rodyman"), q) == []
    assert arm_meshes({"scenario": "pizza"}, q) == []
    assert arm_meshes(_summary("missing_arm.urdf"), q) == []  # not built: link shapes


@needs_erd
def test_the_page_embeds_the_meshes_instead_of_link_shapes(make_trajectories) -> None:
    traj = make_trajectories("pizza", rate_hz=200.0)
    robot = build_arm(RobotParams(name="panda"), 9.81)
    traj["q"] = _joint_path(robot, traj["t"].size)
    plain = scene_from_run({k: v for k, v in traj.items() if k != "q"}, _summary("panda"))
    drawn = scene_from_run(traj, _summary("panda"))
    kinds = [node.shape.kind for node in drawn.animated if node.shape is not None]
    assert "cylinder" not in [
        node.shape.kind for node in drawn.animated if node.path.startswith("arm/")
    ]
    meshes = [node for node in drawn.animated if node.path.startswith("arm/mesh_")]
    assert len(meshes) == kinds.count("mesh") >= robot.n
    page = render_html(drawn)
    data = decode_page_data(page)
    assert len(data["nodes"]) == len(drawn.animated)
    # Every mesh is inlined in the page's meshcat commands, byte for byte (offline).
    inlined = []
    for command in data["commands"]:
        cmd = umsgpack.unpackb(base64.b64decode(command))
        for geometry in cmd.get("object", {}).get("geometries", []):
            if geometry.get("type") == "_meshfile":
                assert geometry["format"] == "stl"
                inlined.append(bytes(geometry["data"].data))
    assert sorted(inlined) == sorted(node.shape.data for node in meshes if node.shape)
    assert len(plain.animated) != len(drawn.animated)  # the link shapes are replaced
