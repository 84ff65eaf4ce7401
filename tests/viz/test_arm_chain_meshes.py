"""The animation draws each catalogue arm's chain only (``viz.arm_meshes``).

The expected links are read from the URDF's XML here (ElementTree, no Pinocchio): the links
whose nearest moving joint is a kept joint or one the chain hangs from (none: the root),
that carry a collision mesh, and that are not the shipped hand (at or below ``ee_frame``'s
link, when that is not the last joint's own link).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from robot_support import needs_erd
from tosscatch.robots import CATALOGUE, example_robot_data_dir
from tosscatch.scenarios.pizza.arm import build_arm
from tosscatch.scenarios.pizza.config import RobotParams
from tosscatch.viz.animation import render_html
from tosscatch.viz.arm_meshes import arm_meshes
from tosscatch.viz.scene import scene_from_run

pytestmark = needs_erd


def _summary(name: str) -> dict:
    return {"scenario": "pizza", "params": {"gravity": 9.81, "robot": {"name": name}}}


def _expected_links(name: str, kept: list[str]) -> set[str]:
    root = ET.parse(example_robot_data_dir() / CATALOGUE[name].urdf).getroot()
    parent_of = {}  # child link -> (parent link, joint name, joint type)
    for j in root.findall("joint"):
        child, parent = j.find("child").get("link"), j.find("parent").get("link")
        parent_of[child] = (parent, j.get("name"), j.get("type"))

    def moving_joint(link: str) -> str | None:
        while link in parent_of:
            parent, joint, kind = parent_of[link]
            if kind != "fixed":
                return joint
            link = parent
        return None

    def path_joints(link: str) -> list[str]:
        out = []
        while link in parent_of:
            parent, joint, kind = parent_of[link]
            if kind != "fixed":
                out.append(joint)
            link = parent
        return out

    child_of_joint = {joint: child for child, (_, joint, _) in parent_of.items()}
    first_parent = parent_of[child_of_joint[kept[0]]][0]
    chain = set(kept) | set(path_joints(first_parent)) | {None}
    ee_link = CATALOGUE[name].ee_frame
    own_link = ee_link == child_of_joint[kept[-1]]

    def below_ee(link: str) -> bool:
        while True:
            if link == ee_link:
                return True
            if link not in parent_of:
                return False
            link = parent_of[link][0]

    out = set()
    for link in root.findall("link"):
        n = link.get("name")
        meshes = [m for c in link.iter("collision") for m in c.iter("mesh")]
        if not meshes or moving_joint(n) not in chain or (not own_link and below_ee(n)):
            continue
        out.add(n)
    return out


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_only_the_arm_chain_is_drawn(name: str) -> None:
    robot = build_arm(RobotParams(name=name), 9.81)
    meshes = arm_meshes(_summary(name), robot.home_configuration[None])
    drawn = {m.name.rsplit("_", 1)[0] for m in meshes}  # Pinocchio names them <link>_<i>
    assert drawn == _expected_links(name, robot.joint_names)
    if name == "talos_left_arm":
        # The humanoid's other bodies and the gripper are not in the page.
        assert not any(n.startswith(("leg_", "head_", "arm_right_", "gripper_")) for n in drawn)
        assert {"base_link", "torso_2_link", "arm_left_7_link"} <= drawn


def test_the_talos_scene_draws_the_chain_posed_by_the_run(make_trajectories) -> None:
    traj = make_trajectories("pizza", rate_hz=200.0)
    robot = build_arm(RobotParams(name="talos_left_arm"), 9.81)
    rng = np.random.default_rng(2)
    lo, hi = robot.position_limits
    traj["q"] = rng.uniform(lo, hi, size=(traj["t"].size, robot.n))
    scene = scene_from_run(traj, _summary("talos_left_arm"))
    nodes = [n for n in scene.animated if n.path.startswith("arm/mesh_")]
    meshes = arm_meshes(_summary("talos_left_arm"), traj["q"])
    assert len(nodes) == len(meshes) == len(_expected_links("talos_left_arm", robot.joint_names))
    # The last link rides on the arm's flange: its pose follows q through the reduced arm.
    last = next(m for m in meshes if m.name.startswith("arm_left_7_link"))
    for i in (0, traj["t"].size // 2, traj["t"].size - 1):
        T_flange = robot.fk(traj["q"][i], "arm_left_7_joint")
        T_rel = np.linalg.inv(T_flange) @ last.T_world_mesh[i]
        T_rel0 = np.linalg.inv(robot.fk(traj["q"][0], "arm_left_7_joint")) @ last.T_world_mesh[0]
        np.testing.assert_allclose(T_rel, T_rel0, atol=1e-9)
    page = render_html(scene)
    fetches = r"<(script|link|img|iframe|source|video|audio)\b[^>]*\b(src|href)\s*="
    assert re.search(fetches, page, re.I) is None  # offline: nothing is fetched
    # The chain's meshes (about 0.55 MB of STL, base64 in the page) instead of the whole
    # humanoid's (2.96 MB page before).
    assert len(page.encode()) < 2_000_000
