"""Scene descriptions for the 3D animation, built from a run folder's trajectories.

A :class:`Scene` is plain data (numpy arrays, no viewer objects): the shapes to draw, where
each animated node is at every animation frame, the static overlays (paths, catch pose), the
camera and the legend. :mod:`tosscatch.viz.animation` turns it into meshcat commands and an
offline HTML page; keeping the two apart lets the geometry be tested without a viewer.

Conventions:

- World coordinates are the run's ``s`` frame [m], z up (meshcat's scene is z up as well).
- An animated node's pose at frame ``i`` is ``position[i]``, ``quaternion[i]`` (x, y, z, w,
  the order of three.js and Pinocchio) and a per-axis ``scale[i]`` applied in the node's own
  axes before rotating: ``p_world = position + R(quaternion) @ (scale * p_local)``.
- Links are unit-height cylinders (three.js puts a cylinder's axis on its local y) scaled
  along y to the link length, so one geometry serves every frame.
- Frames are a subsample of the run's samples, the nearest one to a uniform grid of
  ``fps`` frames per second of simulated time; the page interpolates between them (linear in
  position and scale, spherical in orientation).

Visual sizes (link and joint radii, ball radius, paddle width) are not physical data of the
run; they are fractions of the scene's extent, chosen so that the drawing reads at any
scale. The dough's radius and thickness are the run's physical values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from tosscatch._validate import Array
from tosscatch.errors import VizError
from tosscatch.io.contract import PIZZA_ABSORB_KEYS as PIZZA_ABSORB_KEYS
from tosscatch.io.contract import PIZZA_KEYS as PIZZA_KEYS  # the run folder's contract
from tosscatch.io.contract import PIZZA_OPTIONAL_KEYS as PIZZA_OPTIONAL_KEYS

if TYPE_CHECKING:
    from tosscatch.viz.arm_meshes import ArmMesh

ShapeKind = Literal["cylinder", "sphere", "box", "line", "segments", "points", "triad", "mesh"]

SCENARIOS: tuple[str, ...] = ("paddle", "pizza", "toss")
"""Scenario names a run folder's ``summary.json`` may carry."""

PADDLE_KEYS: tuple[str, ...] = (
    "t",
    "arm_points_world",
    "paddle_segment_world",
    "ball_world",
    "ballistic_path_world",
    "ee_world",
)

PIZZA_PHASES: tuple[str, ...] = ("toss", "flight", "catch done", "absorb")
"""Names of the ``phase`` codes 0, 1, 2 of a pizza/toss run, and 3 of the absorb's ticks
(``absorb_*`` keys, appended after the catch sample)."""

# Colours (0xRRGGBB), shared with the legend.
COLOR_LINK = 0x3E6BA8
COLOR_JOINT = 0xF28E2B
COLOR_FINGER = 0x6B6B6B
COLOR_DOUGH = 0xF2C879
COLOR_DOUGH_MARK = 0x8C4A12
COLOR_FLIGHT_ACTUAL = 0xD62728
COLOR_FLIGHT_PREDICTED = 0x8E44AD
COLOR_TOOL_PLANNED = 0x119DA4
COLOR_CATCH_POSE = 0x119DA4
COLOR_PADDLE = 0x2E9E44
COLOR_VIRTUAL_JOINT = 0xE0B000
COLOR_BALL = 0xD62728
COLOR_BALLISTIC = 0x8E44AD

DEFAULT_FPS = 60.0
"""Animation frames per second of simulated time."""

MAX_FRAMES = 3600
"""Upper bound on the number of animation frames (a minute of simulated time at 60 fps)."""

MIN_FRAMES = 120
"""Lower bound on the number of animation frames of a short run (when it has the samples)."""

_MIN_LENGTH = 1e-9  # [m] links shorter than this are hidden (coincident joints)
_MAX_PATH_POINTS = 1000  # static polylines are decimated to at most this many points


@dataclass(frozen=True)
class Shape:
    """Geometry and material of one node.

    Attributes:
        kind: ``cylinder`` (size = (radius, height), axis on local y), ``sphere`` (radius,),
            ``box`` (x, y, z lengths), ``line`` / ``points`` (polyline or dots through
            ``points``; for points size = (dot size,)), ``segments`` (pairs of ``points``
            joined by straight lines), ``triad`` (axis length,), ``mesh`` (an STL file's
            bytes in ``data``, scaled by the node's scale).
        color: 0xRRGGBB.
        opacity: 1 is opaque.
        size: see ``kind`` [m].
        points: (M, 3) vertices of a line, segment or point set in the node's frame [m].
        on_top: drawn over everything else (no depth test), for small markers that the
            geometry around them would hide.
    """

    kind: ShapeKind
    color: int = 0xFFFFFF
    opacity: float = 1.0
    size: tuple[float, ...] = ()
    points: Array | None = None
    on_top: bool = False
    data: bytes | None = None


@dataclass(frozen=True)
class StaticNode:
    """A node whose pose does not change: an overlay or a child of an animated node.

    Attributes:
        path: slash-separated path below the scene root (``"dough/disc"`` is a child of
            the animated node ``"dough"`` and moves with it).
        shape: what to draw at the node, or None for a pure group.
        T_parent_node: (4, 4) pose relative to the parent node; may carry a scale.
    """

    path: str
    shape: Shape | None
    T_parent_node: Array


@dataclass(frozen=True)
class AnimatedNode:
    """A node with a pose at every animation frame (F frames).

    Attributes:
        path: slash-separated path below the scene root.
        shape: what to draw, or None when only children carry geometry.
        position: (F, 3) [m] in the parent's frame (the world for top-level nodes).
        quaternion: (F, 4) unit quaternions (x, y, z, w), sign-continuous frame to frame.
        scale: (F, 3) per-axis scale in the node's own axes.
        visible: (F,) bool.
    """

    path: str
    shape: Shape | None
    position: Array
    quaternion: Array
    scale: Array
    visible: npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Scene:
    """Everything the animation page draws.

    Attributes:
        scenario: ``"pizza"``, ``"toss"`` or ``"paddle"``.
        title: heading shown on the page.
        times: (F,) simulated time of each animation frame [s], non-decreasing.
        sample_index: (F,) index of each frame in the run's trajectories.
        animated: nodes that move.
        static: overlays and children of animated nodes.
        phase: (F,) phase code per frame, or None.
        phase_names: name of each phase code.
        legend: (label, colour) pairs.
        camera_position: (3,) eye point in the world [m].
        camera_target: (3,) point looked at [m].
        fov_deg: vertical field of view [deg].
        info: short facts shown under the title (label -> text).
    """

    scenario: str
    title: str
    times: Array
    sample_index: npt.NDArray[np.int64]
    animated: tuple[AnimatedNode, ...]
    static: tuple[StaticNode, ...]
    phase: npt.NDArray[np.int64] | None
    phase_names: tuple[str, ...]
    legend: tuple[tuple[str, int], ...]
    camera_position: Array
    camera_target: Array
    fov_deg: float = 40.0
    info: Mapping[str, str] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Simulated time covered by the frames [s]."""
        return float(self.times[-1] - self.times[0])


# --------------------------------------------------------------------------------------------
# Geometry helpers


def sample_frames(
    t: Array,
    fps: float | None = None,
    max_frames: int = MAX_FRAMES,
    min_frames: int | None = None,
) -> npt.NDArray[np.int64]:
    """Indices of the samples nearest to a uniform grid of ``fps`` frames per second.

    The first and the last sample are always kept; when the run is sampled more coarsely
    than the grid every sample is kept. A short run gets at least ``min_frames`` grid points
    (the rate is raised), so that slow motion stays smooth; a long one at most
    ``max_frames`` (the rate is lowered).

    Args:
        t: (N,) non-decreasing sample times [s].
        fps: frames per second of simulated time; None: :data:`DEFAULT_FPS`, raised for a
            short run to :data:`MIN_FRAMES` frames. A rate the caller gives is kept (a user's
            ``--fps`` is not overridden), unless ``min_frames`` is given too.
        max_frames: upper bound on the number of frames returned.
        min_frames: lower bound on the number of grid points (frames returned are fewer
            only when the run has fewer samples); None: :data:`MIN_FRAMES` when ``fps`` is
            None, else none.

    Returns:
        Strictly increasing indices into ``t``.
    """
    if min_frames is None:
        min_frames = MIN_FRAMES if fps is None else 2
    fps = DEFAULT_FPS if fps is None else fps
    n = t.shape[0]
    duration = float(t[-1] - t[0])
    if n == 1 or duration <= 0.0:
        return np.zeros(1, dtype=np.int64)
    count = int(np.floor(duration * fps)) + 1
    if count >= max_frames:
        grid = np.linspace(t[0], t[-1], max_frames)
    elif count < min_frames:
        grid = np.linspace(t[0], t[-1], min(min_frames, max_frames))
    else:
        grid = t[0] + np.arange(count) / fps
    grid = np.clip(grid, t[0], t[-1])
    right = np.clip(np.searchsorted(t, grid, side="left"), 1, n - 1)
    left = right - 1
    nearest = np.where(np.abs(t[right] - grid) < np.abs(grid - t[left]), right, left)
    idx = np.unique(np.concatenate(([0], nearest, [n - 1])))
    return idx.astype(np.int64)


def quaternions_from_rotations(R: Array) -> Array:
    """Unit quaternions (x, y, z, w) of rotation matrices, sign-continuous along the sequence.

    ``q`` and ``-q`` are the same rotation; flipping the sign whenever consecutive
    quaternions point into opposite hemispheres keeps interpolation on the short arc.
    Slightly non-orthonormal inputs (integration drift) are projected onto SO(3) by SciPy.

    Args:
        R: (F, 3, 3) rotation matrices.

    Returns:
        (F, 4) quaternions.
    """
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(R).as_quat()  # scipy order: x, y, z, w
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate(([1.0], np.cumprod(np.where(dots < 0.0, -1.0, 1.0))))
    return np.asarray(q * flips[:, None], dtype=np.float64)


def segment_frames(p0: Array, p1: Array, hint: Array) -> tuple[Array, Array, Array]:
    """Poses that carry a unit segment on the local y axis onto the segments p0 -> p1.

    The local frame at frame i is ``y = d`` (the unit direction p0 -> p1), ``z`` = the
    component of ``hint`` orthogonal to ``d`` (an alternative hint is used where ``hint`` is
    nearly parallel to ``d``), ``x = y × z``; its origin is the midpoint. A unit-height
    cylinder or box scaled by the length along y then spans exactly p0 -> p1.

    Args:
        p0: (F, 3) start points [m].
        p1: (F, 3) end points [m].
        hint: (3,) preferred direction of the local z axis.

    Returns:
        midpoints (F, 3) [m], quaternions (F, 4) (x, y, z, w), lengths (F,) [m].
    """
    delta = p1 - p0
    length = np.linalg.norm(delta, axis=1)
    y = np.where(
        length[:, None] > _MIN_LENGTH, delta / np.maximum(length, _MIN_LENGTH)[:, None], 0.0
    )
    y[length <= _MIN_LENGTH] = (0.0, 1.0, 0.0)
    h = np.broadcast_to(np.asarray(hint, dtype=np.float64), y.shape).copy()
    alt = np.array([1.0, 0.0, 0.0]) if abs(hint[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    parallel = np.abs(np.einsum("ij,ij->i", h, y)) > 0.95 * np.linalg.norm(h, axis=1)
    h[parallel] = alt
    z = h - np.einsum("ij,ij->i", h, y)[:, None] * y
    z /= np.linalg.norm(z, axis=1)[:, None]
    x = np.cross(y, z)
    R = np.stack([x, y, z], axis=2)  # columns are the local axes in world coordinates
    return 0.5 * (p0 + p1), quaternions_from_rotations(R), length


def _decimate_path(points: Array) -> Array:
    if points.shape[0] <= _MAX_PATH_POINTS:
        return points
    idx = np.unique(np.linspace(0, points.shape[0] - 1, _MAX_PATH_POINTS).round().astype(int))
    return points[idx]


def _identity_quaternions(count: int) -> Array:
    q = np.zeros((count, 4))
    q[:, 3] = 1.0
    return q


def _translation(p: Array) -> Array:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _link_node(
    path: str, p0: Array, p1: Array, radius: float, color: int, hint: Array
) -> AnimatedNode:
    mid, quat, length = segment_frames(p0, p1, hint)
    scale = np.ones((mid.shape[0], 3))
    scale[:, 1] = length
    return AnimatedNode(
        path=path,
        shape=Shape("cylinder", color=color, size=(radius, 1.0)),
        position=mid,
        quaternion=quat,
        scale=scale,
        visible=length > _MIN_LENGTH,
    )


def _point_node(path: str, p: Array, shape: Shape) -> AnimatedNode:
    count = p.shape[0]
    return AnimatedNode(
        path=path,
        shape=shape,
        position=p.copy(),
        quaternion=_identity_quaternions(count),
        scale=np.ones((count, 3)),
        visible=np.ones(count, dtype=bool),
    )


def _pose_node(
    path: str, T: Array, shape: Shape | None, scale: Array | None = None
) -> AnimatedNode:
    count = T.shape[0]
    return AnimatedNode(
        path=path,
        shape=shape,
        position=T[:, :3, 3].copy(),
        quaternion=quaternions_from_rotations(T[:, :3, :3]),
        scale=np.ones((count, 3)) if scale is None else scale,
        visible=np.ones(count, dtype=bool),
    )


def _camera(points: Array, direction: Array, fov_deg: float) -> tuple[Array, Array]:
    """Eye and target that frame the bounding sphere of ``points`` from ``direction``."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.05)
    distance = 1.05 * radius / np.sin(np.radians(0.5 * fov_deg))
    d = direction / np.linalg.norm(direction)
    return target + distance * d, target


def floor_grid(points: Array) -> StaticNode:
    """A square grid on the floor (z = 0, or lower if the scene goes below it) under ``points``.

    It replaces meshcat's 20 m grid, whose lines pass behind the camera; software WebGL
    (SwiftShader) drops such lines, which leaves half a grid on screen. The spacing is a
    round 1, 2 or 5 times a power of ten, about a tenth of the scene's size.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    size = max(float(np.max(hi - lo)), 0.1)
    raw = size / 8.0
    power = 10.0 ** np.floor(np.log10(raw))
    step = min((m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw), default=raw)
    center = np.round(0.5 * (lo[:2] + hi[:2]) / step) * step
    half = np.ceil(0.75 * size / step) * step
    z = min(0.0, float(lo[2]))
    ticks = np.arange(-half, half + 0.5 * step, step)
    segs = []
    for u in ticks:
        segs += [(center[0] + u, center[1] - half, z), (center[0] + u, center[1] + half, z)]
        segs += [(center[0] - half, center[1] + u, z), (center[0] + half, center[1] + u, z)]
    return StaticNode(
        "floor",
        Shape("segments", color=0xB4B9C2, points=np.array(segs, dtype=np.float64)),
        np.eye(4),
    )


def _extent(points: Array) -> float:
    return max(float(np.max(np.ptp(points.reshape(-1, 3), axis=0))), 0.1)


# --------------------------------------------------------------------------------------------
# Reading and checking trajectories


def _array(traj: Mapping[str, Any], key: str, scenario: str, required: tuple[str, ...]) -> Array:
    if key not in traj:
        raise VizError(
            key,
            f"missing from trajectories.npz; a {scenario} run needs {', '.join(required)}",
        )
    try:
        arr = np.asarray(traj[key], dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise VizError(key, f"must be numeric, got dtype {np.asarray(traj[key]).dtype}") from err
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise VizError(key, f"must be finite; first NaN/Inf at index {tuple(int(i) for i in bad)}")
    return arr


def _shape(arr: Array, key: str, shape: tuple[int | None, ...]) -> Array:
    ok = arr.ndim == len(shape) and all(
        s is None or s == a for s, a in zip(shape, arr.shape, strict=False)
    )
    if not ok:
        want = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
        raise VizError(key, f"must have shape {want}, got {arr.shape}")
    return arr


def _times(traj: Mapping[str, Any], scenario: str, required: tuple[str, ...]) -> Array:
    t = _shape(_array(traj, "t", scenario, required), "t", (None,))
    if t.shape[0] == 0:
        raise VizError("t", "must hold at least one sample")
    if np.any(np.diff(t) < 0.0):
        raise VizError("t", "must be non-decreasing [s]")
    return t


def _optional(traj: Mapping[str, Any], key: str, shape: tuple[int | None, ...]) -> Array | None:
    if key not in traj:
        return None
    return _shape(_array(traj, key, "", ()), key, shape)


_ABSORB_OF = {  # main key -> the absorb's key of the same quantity
    "t": "absorb_t",
    "arm_points_world": "absorb_arm_points_world",
    "T_world_tool": "absorb_T_world_tool",
    "T_world_dough": "absorb_T_world_dough",
    "finger_points_world": "absorb_finger_points_world",
}


def with_absorb(traj: Mapping[str, Any]) -> dict[str, Any]:
    """``traj`` with the absorb's ticks after its first (the contact, the catch sample)
    appended to the animated keys, phase 3; the dough keeps its last radius and thickness.

    Raises:
        VizError: an ``absorb_*`` key that is malformed, or that starts before the run's end.
    """
    out = dict(traj)
    if "absorb_t" not in traj:
        return out
    t_a = _shape(_array(traj, "absorb_t", "pizza", PIZZA_ABSORB_KEYS), "absorb_t", (None,))
    m = t_a.shape[0]
    if m < 2:
        return out
    t = np.asarray(traj["t"], dtype=np.float64)
    if t.size and t_a[0] < t[-1] - 1e-9:
        raise VizError("absorb_t", f"must start at the run's end {t[-1]:g} s, got {t_a[0]:g}")
    for key, akey in _ABSORB_OF.items():
        if key == "t":
            continue
        main = np.asarray(traj[key], dtype=np.float64)
        extra = _shape(_array(traj, akey, "pizza", PIZZA_ABSORB_KEYS), akey, (m, *main.shape[1:]))
        out[key] = np.concatenate((main, extra[1:]))
    out["t"] = np.concatenate((t, t_a[1:]))
    for key in ("dough_radius", "dough_thickness"):
        values = np.asarray(traj[key], dtype=np.float64)
        out[key] = np.concatenate((values, np.full(m - 1, values[-1])))
    out["phase"] = np.concatenate((np.asarray(traj["phase"]), np.full(m - 1, 3)))
    return out


# --------------------------------------------------------------------------------------------
# Scene builders


@dataclass(frozen=True)
class _PizzaArrays:
    """The pizza trajectories' arrays, validated (absorb ticks appended)."""

    t: Array
    arm: Array  # (n, k, 3) joint origins [m], world
    T_tool: Array
    T_dough: Array
    radius: Array
    thickness: Array
    fingers: Array  # (n, f, 3) fingertips [m], world
    phase: npt.NDArray[np.int64]
    predicted: Array | None
    planned: Array | None
    T_catch: Array | None


def _pizza_arrays(traj: Mapping[str, Any], scenario: str) -> _PizzaArrays:
    req = PIZZA_KEYS
    for key in req:  # named before the absorb's ticks are appended to them
        _array(traj, key, scenario, req)
    traj = with_absorb(traj)
    t = _times(traj, scenario, req)
    n = t.shape[0]

    def get(key: str, shape: tuple[int | None, ...]) -> Array:
        return _shape(_array(traj, key, scenario, req), key, shape)

    arm = get("arm_points_world", (n, None, 3))
    if arm.shape[1] < 2:
        raise VizError(
            "arm_points_world", f"needs at least 2 points per sample, got {arm.shape[1]}"
        )
    radius = get("dough_radius", (n,))
    thickness = get("dough_thickness", (n,))
    for key, values in (("dough_radius", radius), ("dough_thickness", thickness)):
        if np.any(values < 0.0):
            raise VizError(key, f"must be >= 0 [m], got min {values.min():g}")
    return _PizzaArrays(
        t=t,
        arm=arm,
        T_tool=get("T_world_tool", (n, 4, 4)),
        T_dough=get("T_world_dough", (n, 4, 4)),
        radius=radius,
        thickness=thickness,
        fingers=get("finger_points_world", (n, None, 3)),
        phase=get("phase", (n,)).astype(np.int64),
        predicted=_optional(traj, "dough_path_predicted", (None, 3)),
        planned=_optional(traj, "tool_path_planned", (None, 3)),
        T_catch=_optional(traj, "T_world_tool_catch", (4, 4)),
    )


def _arm_nodes(
    P: Array, idx: npt.NDArray[np.int64], meshes: Sequence[ArmMesh], r_link: float
) -> list[AnimatedNode]:
    """The arm: its URDF's meshes posed at the frames ``idx``, else cylinders between the
    joint origins ``P`` (already at those frames)."""
    nodes: list[AnimatedNode] = []
    if meshes:
        for k, mesh in enumerate(meshes):
            shape = Shape("mesh", color=COLOR_LINK, data=mesh.stl)
            scale = np.tile(mesh.scale, (idx.size, 1))
            nodes.append(_pose_node(f"arm/mesh_{k}", mesh.T_world_mesh[idx], shape, scale))
        return nodes
    z_up = np.array([0.0, 0.0, 1.0])
    for j in range(P.shape[1] - 1):
        nodes.append(_link_node(f"arm/link_{j}", P[:, j], P[:, j + 1], r_link, COLOR_LINK, z_up))
    joint = Shape("sphere", color=COLOR_JOINT, size=(1.5 * r_link,))
    nodes += [_point_node(f"arm/joint_{j}", P[:, j], joint) for j in range(P.shape[1])]
    return nodes


def _hand_and_dough_nodes(
    a: _PizzaArrays, idx: npt.NDArray[np.int64], tool_origin: Array, L: float, r_link: float
) -> list[AnimatedNode]:
    """The tool triad, the fingers (a rod from the tool origin to each tip) and the dough."""
    z_up = np.array([0.0, 0.0, 1.0])
    nodes = [_pose_node("tool", a.T_tool[idx], Shape("triad", size=(0.12 * L,)))]
    tip = Shape("sphere", color=COLOR_FINGER, size=(0.7 * r_link,))
    for j in range(a.fingers.shape[1]):
        F = a.fingers[idx, j]
        nodes.append(
            _link_node(f"fingers/finger_{j}", tool_origin, F, 0.35 * r_link, COLOR_FINGER, z_up)
        )
        nodes.append(_point_node(f"fingers/tip_{j}", F, tip))
    dough_scale = np.stack([a.radius[idx], a.radius[idx], a.thickness[idx]], axis=1)
    nodes.append(_pose_node("dough", a.T_dough[idx], None, scale=dough_scale))
    return nodes


def _dough_children() -> list[StaticNode]:
    """Children of the dough: a unit disc (cylinder axis y turned onto body z) and a mark."""
    R_x90 = np.eye(4)
    R_x90[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
    return [
        StaticNode("dough/disc", Shape("cylinder", color=COLOR_DOUGH, size=(1.0, 1.0)), R_x90),
        StaticNode(
            "dough/mark",
            Shape("box", color=COLOR_DOUGH_MARK, size=(0.9, 0.14, 1.2)),
            _translation(np.array([0.5, 0.0, 0.0])),
        ),
    ]


def _pizza_paths(
    a: _PizzaArrays, L: float, r_link: float
) -> tuple[list[StaticNode], list[tuple[str, int]]]:
    """The static paths (actual and predicted flight, planned catch) and the catch pose, with
    their legend entries; each only when the run has it."""
    static: list[StaticNode] = []
    legend: list[tuple[str, int]] = []

    def add(path: str, shape: Shape, label: str, T: Array | None = None) -> None:
        static.append(StaticNode(path, shape, np.eye(4) if T is None else T))
        legend.append((label, shape.color))

    flight = a.T_dough[a.phase == 1, :3, 3]
    if flight.shape[0] >= 2:
        line = Shape("line", color=COLOR_FLIGHT_ACTUAL, points=_decimate_path(flight))
        add("paths/flight_actual", line, "flight path, actual")
    if a.predicted is not None and a.predicted.shape[0] >= 1:
        dots = Shape(
            "points",
            color=COLOR_FLIGHT_PREDICTED,
            size=(0.012 * L,),
            points=_decimate_path(a.predicted),
        )
        add("paths/flight_predicted", dots, "flight path, predicted")
    if a.planned is not None and a.planned.shape[0] >= 2:
        line = Shape("line", color=COLOR_TOOL_PLANNED, points=_decimate_path(a.planned))
        add("paths/tool_planned", line, "planned catch trajectory")
    if a.T_catch is not None:
        static.append(StaticNode("catch_pose", Shape("triad", size=(0.18 * L,)), a.T_catch))
        marker = Shape("sphere", color=COLOR_CATCH_POSE, opacity=0.45, size=(1.6 * r_link,))
        add("catch_pose/marker", marker, "catch pose")
    return static, legend


def pizza_scene(
    traj: Mapping[str, Any],
    scenario: str = "pizza",
    fps: float | None = None,
    meshes: Sequence[ArmMesh] = (),
) -> Scene:
    """The pizza (or toss-only) scene: arm, fingers, dough, flight paths, catch pose.

    The dough is drawn as a disc in the ``x-y`` plane of its body frame ``o`` (its symmetry
    axis is the body ``z`` axis), with radius ``dough_radius`` and thickness
    ``dough_thickness``, plus a dark radial mark along body ``x`` so that its spin shows.
    The actual flight path is the dough's origin over the samples with ``phase == 1``. The
    absorb's ticks (``absorb_*``, :func:`with_absorb`) follow the catch sample: the dough on
    the hand until the run's end.

    Args:
        traj: arrays of the trajectories contract (keys :data:`PIZZA_KEYS`, optional
            :data:`PIZZA_OPTIONAL_KEYS`).
        scenario: ``"pizza"`` or ``"toss"`` (used for the title).
        fps: animation frames per second of simulated time (None: the default, see
            :func:`sample_frames`).
        meshes: the arm's meshes posed at every sample (:mod:`tosscatch.viz.arm_meshes`);
            empty: the arm is drawn as cylinders between its joint origins.

    Raises:
        VizError: a key is missing, has the wrong shape or holds NaN/Inf.
    """
    a = _pizza_arrays(traj, scenario)
    idx = sample_frames(a.t, fps)
    P = a.arm[idx]
    L = _extent(np.concatenate([a.arm.reshape(-1, 3), a.T_dough[:, :3, 3]]))
    r_link = 0.018 * L  # [m] visual only
    animated = _arm_nodes(P, idx, meshes, r_link)
    animated += _hand_and_dough_nodes(a, idx, P[:, -1], L, r_link)
    paths, path_legend = _pizza_paths(a, L, r_link)
    static = _dough_children() + paths
    legend: list[tuple[str, int]] = [
        ("arm links" if not meshes else "arm (its URDF's meshes)", COLOR_LINK),
        *([] if meshes else [("joints", COLOR_JOINT)]),
        ("fingers", COLOR_FINGER),
        ("dough", COLOR_DOUGH),
        *path_legend,
    ]
    extra = [p for p in (a.predicted, a.planned) if p is not None]
    frame_points = np.concatenate([a.arm.reshape(-1, 3), a.T_dough[:, :3, 3], *extra])
    static.append(floor_grid(frame_points))
    eye, target = _camera(frame_points, np.array([1.0, -1.35, 0.75]), 40.0)
    return Scene(
        scenario=scenario,
        title="Pizza tossing and catching" if scenario == "pizza" else "Pizza toss",
        times=a.t[idx],
        sample_index=idx,
        animated=tuple(animated),
        static=tuple(static),
        phase=a.phase[idx],
        phase_names=PIZZA_PHASES,
        legend=tuple(legend),
        camera_position=eye,
        camera_target=target,
        fov_deg=40.0,
    )


def _paddle_nodes(
    P: Array, paddle: Array, ee: Array, ball: Array, r_link: float
) -> list[AnimatedNode]:
    """The 2R arm, the paddle, the virtual joint and the ball, at the animation's frames."""
    y_out = np.array([0.0, 1.0, 0.0])  # normal of the motion plane
    animated: list[AnimatedNode] = [
        _link_node(f"arm/link_{j}", P[:, j], P[:, j + 1], r_link, COLOR_LINK, y_out)
        for j in range(2)
    ]
    joint = Shape("sphere", color=COLOR_JOINT, size=(1.5 * r_link,))
    animated += [_point_node(f"arm/joint_{j}", P[:, j], joint) for j in range(3)]
    blade = _link_node("paddle", paddle[:, 0], paddle[:, 1], r_link, COLOR_PADDLE, y_out)
    # Thin in-plane thickness (local x), unit length (local y), out-of-plane width (local z).
    animated.append(
        AnimatedNode(
            path=blade.path,
            # Translucent, so that the virtual joint running inside it stays visible.
            shape=Shape(
                "box", color=COLOR_PADDLE, opacity=0.6, size=(0.6 * r_link, 1.0, 6.0 * r_link)
            ),
            position=blade.position,
            quaternion=blade.quaternion,
            scale=blade.scale,
            visible=blade.visible,
        )
    )
    animated.append(
        _link_node("virtual_joint/bar", paddle[:, 0], ee, 0.7 * r_link, COLOR_VIRTUAL_JOINT, y_out)
    )
    animated.append(
        _point_node(
            "virtual_joint/point",
            ee,
            Shape("sphere", color=COLOR_VIRTUAL_JOINT, size=(1.1 * r_link,)),
        )
    )
    # The ball sits on the paddle, next to the paddle-base joint: keep it in sight.
    ball_shape = Shape("sphere", color=COLOR_BALL, opacity=0.85, size=(1.2 * r_link,), on_top=True)
    animated.append(_point_node("ball", ball, ball_shape))
    return animated


def _ballistic_nodes(ballistic: Array, L: float) -> list[StaticNode]:
    """The ball's ballistic path, as a line and as dots."""
    points = _decimate_path(ballistic)
    return [
        StaticNode(
            "paths/ballistic", Shape("line", color=COLOR_BALLISTIC, points=points), np.eye(4)
        ),
        StaticNode(
            "paths/ballistic_dots",
            Shape("points", color=COLOR_BALLISTIC, size=(0.01 * L,), points=points),
            np.eye(4),
        ),
    ]


def paddle_scene(traj: Mapping[str, Any], fps: float | None = None) -> Scene:
    """The planar 2R paddle scene: arm, paddle, virtual joint, ball and its ballistic path.

    The motion lies in the world x-z plane (Schill's x1 -> x, x2 -> z). The paddle is a thin
    box over the exploitable segment ``paddle_segment_world``; the virtual prismatic joint is
    drawn as a gold bar from the paddle start to the end-effector point ``ee_world`` with a
    gold marker at that point.

    Raises:
        VizError: a key is missing, has the wrong shape or holds NaN/Inf.
    """
    req = PADDLE_KEYS
    t = _times(traj, "paddle", req)
    n = t.shape[0]
    arm = _shape(_array(traj, "arm_points_world", "paddle", req), "arm_points_world", (n, 3, 3))
    paddle = _shape(
        _array(traj, "paddle_segment_world", "paddle", req), "paddle_segment_world", (n, 2, 3)
    )
    ball = _shape(_array(traj, "ball_world", "paddle", req), "ball_world", (n, 3))
    ballistic = _shape(
        _array(traj, "ballistic_path_world", "paddle", req), "ballistic_path_world", (None, 3)
    )
    ee = _shape(_array(traj, "ee_world", "paddle", req), "ee_world", (n, 3))

    idx = sample_frames(t, fps)
    L = _extent(np.concatenate([arm.reshape(-1, 3), paddle.reshape(-1, 3), ball]))
    r_link = 0.018 * L  # [m] visual only
    animated = _paddle_nodes(arm[idx], paddle[idx], ee[idx], ball[idx], r_link)
    static = _ballistic_nodes(ballistic, L)
    legend = (
        ("arm links", COLOR_LINK),
        ("joints", COLOR_JOINT),
        ("paddle (exploitable length)", COLOR_PADDLE),
        ("virtual prismatic joint", COLOR_VIRTUAL_JOINT),
        ("ball", COLOR_BALL),
        ("ballistic path", COLOR_BALLISTIC),
    )
    frame_points = np.concatenate([arm.reshape(-1, 3), paddle.reshape(-1, 3), ball, ballistic])
    static.append(floor_grid(frame_points))
    eye, target = _camera(frame_points, np.array([0.25, -1.0, 0.3]), 40.0)
    return Scene(
        scenario="paddle",
        title="Ballistic tracking with a virtual nonprehensile joint",
        times=t[idx],
        sample_index=idx,
        animated=tuple(animated),
        static=tuple(static),
        phase=None,
        phase_names=(),
        legend=legend,
        camera_position=eye,
        camera_target=target,
        fov_deg=40.0,
    )


def scene_from_run(
    trajectories: Mapping[str, Any], summary: Mapping[str, Any], fps: float | None = None
) -> Scene:
    """Build the scene of a run from its trajectories and its summary.

    Args:
        trajectories: the arrays of ``trajectories.npz``.
        summary: the parsed ``summary.json``; its ``"scenario"`` selects the builder, and a
            string ``"status"`` is shown on the page.
        fps: animation frames per second of simulated time (None: the default, see
            :func:`sample_frames`).

    Raises:
        VizError: unknown scenario, or a missing/malformed trajectory key (named).
    """
    if fps is not None:
        fps = float(fps)
        if not np.isfinite(fps) or fps <= 0.0:
            raise VizError("fps", f"must be > 0 [1/s], got {fps}")
    if "scenario" not in summary:
        raise VizError(
            "scenario", f"missing from summary.json; expected one of {', '.join(SCENARIOS)}"
        )
    scenario = summary["scenario"]
    if scenario not in SCENARIOS:
        raise VizError(
            "scenario", f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}"
        )
    if scenario == "paddle":
        scene = paddle_scene(trajectories, fps)
    else:
        from tosscatch.viz.arm_meshes import arm_meshes

        q = trajectories.get("q")
        meshes = arm_meshes(summary, q) if q is not None else []
        scene = pizza_scene(trajectories, scenario, fps, meshes)
    info = {"simulated": f"{scene.duration:.3f} s", "frames": str(scene.times.shape[0])}
    status = summary.get("status")
    if isinstance(status, str):
        info = {"status": status, **info}
    return replace(scene, info=info)
