"""The arm's own meshes for the animation, when its URDF ships them.

A run folder records the arm as its configuration (``summary.json`` ``params.robot``, or
``parameters.robot`` for a toss run) and its joints ``q`` (``trajectories.npz``). From those
this module rebuilds the arm (:func:`~tosscatch.scenarios.pizza.arm.build_arm`), reads the
URDF's collision geometry with Pinocchio (``pin.buildGeomFromUrdf``, ``package://`` paths
resolved in the folder that holds the URDF's package, offline) on the model of the whole
file, and poses every mesh at every sample (the kept joints from ``q``, the locked ones at
their recorded values, the base at its mounting pose). Only the arm's chain is drawn
(:func:`_drawn_geometries`): the shipped hand or gripper is left out (the tossing hand
replaces it), and so is every body on another branch of the file (Talos' legs, head and
right arm); the bodies the arm hangs from (Talos' pelvis and torso) stay.

Only binary or ASCII STL meshes are used (what three.js' STL loader inside meshcat's viewer
reads; example-robot-data ships its collision meshes as STL: the Panda's 10 files are about
140 kB, the UR5's 7 about 1 MB); an arm without them (RoDyMan, a URDF with primitive shapes
or other mesh formats) gets ``[]``, and the scene draws its simple link shapes instead.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import TossCatchError

log = logging.getLogger(__name__)

__all__ = ["ArmMesh", "arm_meshes"]

MAX_MESH_BYTES = 8_000_000
"""Most mesh bytes embedded in one page (beyond it the page falls back to link shapes)."""


@dataclass(frozen=True)
class ArmMesh:
    """One mesh of the arm.

    Attributes:
        name: the geometry's name in the URDF.
        stl: the file's bytes (STL).
        scale: (3,) the URDF's mesh scale.
        T_world_mesh: (N, 4, 4) the mesh's pose at every sample, world.
    """

    name: str
    stl: bytes
    scale: Array
    T_world_mesh: Array


def _robot_table(summary: Mapping[str, Any]) -> Mapping[str, Any] | None:
    params = summary.get("params", summary.get("parameters"))
    if not isinstance(params, Mapping):
        return None
    table = params.get("robot")
    return table if isinstance(table, Mapping) else None


def _as_params(table: Mapping[str, Any]) -> Any:
    from tosscatch.scenarios.pizza.config import RobotParams

    def tup(x: Any) -> Any:
        return tuple(tup(e) for e in x) if isinstance(x, list) else x

    return RobotParams(**{k: tup(v) for k, v in table.items()})


def arm_meshes(summary: Mapping[str, Any], q: Array) -> list[ArmMesh]:
    """The arm's STL meshes posed at every sample of ``q`` (N, n), or ``[]`` (docstring)."""
    table = _robot_table(summary)
    if table is None or table.get("name", "rodyman") == "rodyman":
        return []
    try:
        import pinocchio as pin

        from tosscatch.scenarios.pizza.arm import build_arm

        gravity = float(summary.get("params", summary.get("parameters", {})).get("gravity", 9.81))
        robot = build_arm(_as_params(table), gravity)
        urdf = Path(robot.params["urdf"])
        full = pin.buildModelFromUrdf(str(urdf))
        geom = pin.buildGeomFromUrdf(
            full, str(urdf), pin.GeometryType.COLLISION, package_dirs=_package_dirs(urdf)
        )
    except (TossCatchError, ValueError, RuntimeError, OSError, TypeError) as err:
        log.info("no arm meshes (%s); drawing link shapes", err)
        return []
    return _posed(robot, full, geom, np.asarray(q, dtype=float))


def _package_dirs(urdf: Path) -> list[str]:
    """Folders above the URDF: ``package://P/...`` is looked up as ``<dir>/P/...``."""
    return [str(p) for p in urdf.resolve().parents][:8]


def _full_q(full: Any, robot: Any, q: Array) -> Array:
    """The whole file's configuration: kept joints from ``q``, locked ones at their values."""
    import pinocchio as pin

    qf = pin.neutral(full)
    locked = robot.params.get("locked", {})
    names = robot.joint_names
    for jid in range(1, full.njoints):
        name, joint = full.names[jid], full.joints[jid]
        value = q[names.index(name)] if name in names else float(locked.get(name, 0.0))
        if joint.nq == 2:  # continuous joint: (cos, sin)
            qf[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
        elif joint.nq == 1:
            qf[joint.idx_q] = value
    return qf


_STL_FACET = np.dtype(
    [("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")]
)  # one 50-byte record of a binary STL


def _with_facet_normals(data: bytes) -> bytes:
    """A binary STL with its facet normals recomputed from the vertices (else ``data``).

    Some shipped files (the UR5's collision meshes) carry zero normals, which three.js'
    loader takes as given: the lit material then draws them black.
    """
    if len(data) < 84:
        return data
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if len(data) != 84 + 50 * count:  # an ASCII STL: its normals are left as they are
        return data
    facets = np.frombuffer(data, _STL_FACET, count, 84).copy()
    v = facets["vertices"].astype(np.float64)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    facets["normal"] = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0.0)
    return data[:84] + facets.tobytes()


def _drawn_geometries(full: Any, robot: Any, geom: Any) -> list[int]:
    """Indices of the geometries of the arm's chain (module docstring).

    Drawn: the links the kept joints move and the bodies the chain hangs from (the root's
    and the ancestors of the first kept joint: Talos' pelvis and torso). Left out: the
    shipped hand or gripper, i.e. every link at or beyond ``ee_frame`` (its locked fingers
    would go through the dough; the tossing hand replaces it), unless ``ee_frame`` is the
    last joint's own link; and every body on another branch (Talos' legs, head and right
    arm, locked where the model holds them, which the arm does not move).
    """
    import pinocchio as pin

    kept = {full.getJointId(name) for name in robot.joint_names}
    chain = set(kept)
    jid = int(full.parents[full.getJointId(robot.joint_names[0])])
    while jid > 0:
        chain.add(jid)
        jid = int(full.parents[jid])
    chain.add(0)
    ee = full.getFrameId(robot.params["ee_frame"])
    last = full.getFrameId(robot.joint_names[-1], pin.FrameType.JOINT)
    own_link = full.frames[ee].parentFrame == last and full.frames[ee].type == pin.FrameType.BODY
    drawn = []
    for k, obj in enumerate(geom.geometryObjects):
        if obj.parentJoint not in chain:
            continue
        if not own_link and _at_or_beyond(full, int(obj.parentFrame), ee):
            continue
        drawn.append(k)
    return drawn


def _at_or_beyond(full: Any, frame: int, ee: int) -> bool:
    """True when ``frame`` is ``ee`` or hangs from it (its parent frames lead to it)."""
    while frame > 0:
        if frame == ee:
            return True
        frame = int(full.frames[frame].parentFrame)
    return False


def _posed(robot: Any, full: Any, geom: Any, q: Array) -> list[ArmMesh]:
    import pinocchio as pin

    meshes: list[tuple[int, str, bytes, Array]] = []
    total = 0
    for k in _drawn_geometries(full, robot, geom):
        obj = geom.geometryObjects[k]
        path = Path(str(obj.meshPath))
        if path.suffix.lower() != ".stl" or not path.is_file():
            continue
        data = _with_facet_normals(path.read_bytes())
        total += len(data)
        meshes.append((k, obj.name, data, np.array(obj.meshScale, dtype=float)))
    if not meshes or total > MAX_MESH_BYTES:
        return []
    data_f = full.createData()
    gdata = pin.GeometryData(geom)
    poses = np.empty((len(meshes), q.shape[0], 4, 4))
    for i, qi in enumerate(q):
        pin.forwardKinematics(full, data_f, _full_q(full, robot, qi))
        pin.updateGeometryPlacements(full, data_f, geom, gdata)
        for m, (k, *_) in enumerate(meshes):
            poses[m, i] = robot.T_world_base @ gdata.oMg[k].homogeneous
    return [ArmMesh(name, data, scale, poses[m]) for m, (_, name, data, scale) in enumerate(meshes)]
