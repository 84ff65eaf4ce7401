"""``animation.html``: a self-contained, offline 3D animation of a run, drawn by meshcat.

The page inlines meshcat's own viewer (``meshcat/viewer/dist/main.min.js``, shipped in the
meshcat Python package) and builds the scene with meshcat's own command messages:
``set_object`` / ``set_transform`` / ``set_property`` dictionaries produced by meshcat's
Python classes (:mod:`meshcat.geometry`, :mod:`meshcat.commands`) and packed with msgpack,
exactly what meshcat's ``static_html()`` embeds, but assembled here without meshcat's zmq
server. A small player (``assets/animation_player.js``) then moves the animated nodes every
browser frame through the viewer's scene tree, with play/pause, a time slider, a speed
selector and a loop switch. Nothing is fetched: no CDN, no web fonts, no server (the only
URL the page resolves is an inline ``data:`` image in the style sheet of meshcat's bundled
dat.GUI panel).

Why not meshcat's own ``set_animation``: its animator rewinds to the start when a clip ends
and has no element ids a test or a user script can address; the player here keeps the
viewer, its scene tree and its controls, and adds a transport bar with stable ids
(``tc-play``, ``tc-slider``, ``tc-speed``, ``tc-loop``, ``tc-time``, ``tc-phase``) and the
state in ``window.tosscatchPlayer`` (``time`` [s], ``playing``, ``speed``, ``seek(t)``,
``play()``, ``pause()``, ``setSpeed(s)``, ``nodeState(path)``, ``project(path)``).

Size: about 0.85 MB of viewer code plus about 60 bytes (base64 of 11 float32) per animated
node and frame; frames are subsampled to 60 per second of simulated time, at least 120 per
run (see :func:`tosscatch.viz.scene.sample_frames`): about 1 MB for a 1 s pizza run.

meshcat's Python package is imported (lazily, when a page is built); it needs meshcat's own
dependencies (pyzmq, tornado, IPython, u-msgpack-python) to import.
"""

from __future__ import annotations

import base64
import contextlib
import html
import importlib.util
import json
import logging
import os
import re
import warnings
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch.errors import OutputError, VizError
from tosscatch.viz.scene import COLOR_LINK, Scene, Shape, scene_from_run

log = logging.getLogger(__name__)

ROOT = ("meshcat", "tosscatch")
"""Scene-tree path of the tosscatch nodes in the viewer (meshcat's own root is ``/meshcat``)."""

SPEEDS: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0)
"""Playback speeds offered by the page (simulated seconds per wall-clock second)."""

_MIN_WALL_SECONDS = 4.0  # the default speed makes one pass last at least this long [s]


def write_animation(run_dir: str | Path, *, fps: float | None = None) -> Path:
    """Build ``run_dir/animation.html`` from ``trajectories.npz`` and ``summary.json``.

    Only those two files are read, so this works inside a run folder that is still being
    written. The file is written atomically (temporary file, then rename).

    Args:
        run_dir: a run folder.
        fps: animation frames per second of simulated time; None: 60, raised for a short
            run to 120 frames (:func:`~tosscatch.viz.scene.sample_frames`). A given rate is
            kept.

    Returns:
        The path of ``animation.html``.

    Raises:
        VizError: a file is missing or unreadable, the scenario is unknown, a trajectory key
            is missing or malformed (the error names it), or meshcat is not installed.
        OutputError: the file cannot be written.
    """
    run = Path(run_dir)
    trajectories, summary = read_run(run)
    scene = paddle_case_legend(scene_from_run(trajectories, summary, fps=fps), trajectories)
    page = render_html(scene, version=str(summary.get("package_version", "")))
    out = run / "animation.html"
    part = run / f".animation.html.{os.getpid()}.part"  # open() honours the umask; mkstemp: 0600
    try:
        part.write_text(page, encoding="utf-8")
        os.replace(part, out)
    except OSError as err:
        with contextlib.suppress(OSError):
            part.unlink()
        raise OutputError(str(out), f"cannot write the animation: {err}") from err
    log.debug("wrote %s (%d bytes, %d frames)", out, len(page), scene.times.shape[0])
    return out


def paddle_case_legend(scene: Scene, trajectories: Mapping[str, Any]) -> Scene:
    """The paddle scene with its legend naming the animated case (from ``case``).

    The paddle animation shows trial 1 of the simulated experiment of Schill Sec. V, which
    tracks one case (``experiment.case``); the arm's legend entry says which. Other scenes,
    and paddle folders written before ``case`` was recorded, are returned unchanged.
    """
    if scene.scenario != "paddle" or "case" not in trajectories:
        return scene
    case = str(np.asarray(trajectories["case"]))
    label = f"arm links: case {case}, experiment trial 1"
    legend = tuple((label if color == COLOR_LINK else text, color) for text, color in scene.legend)
    return replace(scene, legend=legend)


def read_run(run_dir: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The trajectories (arrays) and the summary (parsed JSON) of a run folder.

    Raises:
        VizError: ``run_dir`` is not a folder, or a file is missing or unreadable.
    """
    if not run_dir.is_dir():
        raise VizError("RUN_DIR", f"{run_dir} is not a folder")
    summary_path = run_dir / "summary.json"
    npz_path = run_dir / "trajectories.npz"
    for path in (summary_path, npz_path):
        if not path.is_file():
            raise VizError(path.name, f"not found in {run_dir}; is it a tosscatch run folder?")
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise VizError("summary.json", f"cannot be read as JSON: {err}") from err
    if not isinstance(summary, dict):
        raise VizError("summary.json", f"must hold a JSON object, got {type(summary).__name__}")
    try:
        loaded = np.load(npz_path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise VizError("trajectories.npz", f"cannot be read: {err or type(err).__name__}") from err
    if not isinstance(loaded, np.lib.npyio.NpzFile):  # a single .npy renamed
        raise VizError(
            "trajectories.npz", f"is a single {type(loaded).__name__}, not an .npz archive"
        )
    try:
        with loaded as npz:
            trajectories = {key: npz[key] for key in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as err:
        # truncated or damaged members (a bad CRC) are found only when read
        raise VizError("trajectories.npz", f"is damaged: {err or type(err).__name__}") from err
    return trajectories, summary


# --------------------------------------------------------------------------------------------
# HTML


def render_html(scene: Scene, *, version: str = "", autoplay: bool = True) -> str:
    """The self-contained HTML page of ``scene``.

    Args:
        scene: what to draw (see :mod:`tosscatch.viz.scene`).
        version: package version written into the page's ``generator`` tag.
        autoplay: start playing when the page opens.

    Raises:
        VizError: meshcat is not installed.
    """
    viewer_js = _meshcat_viewer_js()
    commands = [base64.b64encode(c).decode("ascii") for c in _commands(scene)]
    frames = _frame_block(scene)
    speed = _default_speed(scene.duration)
    data = {
        "scenario": scene.scenario,
        "commands": commands,
        "nodes": [_path(node.path) for node in scene.animated],
        "frames": base64.b64encode(frames.astype("<f4").tobytes()).decode("ascii"),
        "times": [round(float(t), 9) for t in scene.times],
        "phase": None if scene.phase is None else [int(p) for p in scene.phase],
        "phase_names": list(scene.phase_names),
        "camera": {
            "position": [float(x) for x in scene.camera_position],
            "target": [float(x) for x in scene.camera_target],
            "fov": float(scene.fov_deg),
        },
        "speed": speed,
        "autoplay": bool(autoplay),
    }
    legend = "".join(
        f'<li><span class="swatch" style="background:#{color:06x}"></span>{html.escape(label)}</li>'
        for label, color in scene.legend
    )
    info = " · ".join(f"{html.escape(k)}: {html.escape(v)}" for k, v in scene.info.items())
    options = "".join(
        f'<option value="{s:g}"{" selected" if s == speed else ""}>{s:g}×</option>' for s in SPEEDS
    )
    values = {
        "VERSION": html.escape(version),
        "TITLE": html.escape(scene.title),
        "INFO": info,
        "LEGEND": legend,
        "SPEED_OPTIONS": options,
        "LICENSES": _script_safe(_licenses()),
        "MESHCAT_JS": _script_safe(viewer_js),
        "DATA": _script_safe(json.dumps(data, separators=(",", ":"))),
        "PLAYER_JS": _script_safe(_asset("animation_player.js")),
    }
    template = _asset("animation_template.html")
    # One pass, so that text inserted for one placeholder is never scanned for another.
    return re.sub(r"\{\{([A-Z_]+)\}\}", lambda m: values[m.group(1)], template)


def _default_speed(duration: float) -> float:
    """The largest offered speed <= 1 at which one pass lasts at least a few seconds."""
    fitting = [s for s in SPEEDS if s <= 1.0 and duration / s >= _MIN_WALL_SECONDS]
    return max(fitting) if fitting else min(SPEEDS)


def _script_safe(text: str) -> str:
    """Text that cannot close the ``<script>`` element it is inlined into.

    ``</`` only occurs inside JavaScript strings, regular expressions, comments or JSON
    strings, where ``<\\/`` means the same thing.
    """
    return re.sub(r"</(?=script)", r"<\\/", text, flags=re.IGNORECASE)


def _asset(name: str) -> str:
    return resources.files("tosscatch.viz").joinpath("assets", name).read_text(encoding="utf-8")


def _meshcat_dir() -> Path:
    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise VizError("meshcat", "not installed; the animation needs it: pip install meshcat")
    return Path(next(iter(spec.submodule_search_locations)))


def _meshcat_viewer_js() -> str:
    path = _meshcat_dir() / "viewer" / "dist" / "main.min.js"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as err:
        raise VizError("meshcat", f"viewer script {path} is missing: {err}") from err


def _licenses() -> str:
    """Licence texts of the inlined viewer (meshcat's and its bundled libraries')."""
    parts = []
    try:
        from importlib.metadata import PackageNotFoundError, distribution

        text = distribution("meshcat").read_text("LICENSE.txt")
        if text:
            parts.append("meshcat\n" + text)
    except PackageNotFoundError:
        pass
    third_party = _meshcat_dir() / "viewer" / "dist" / "main.min.js.LICENSE.txt"
    if third_party.is_file():
        parts.append(third_party.read_text(encoding="utf-8"))
    return "\n\n".join(parts)


# --------------------------------------------------------------------------------------------
# meshcat commands


def _path(path: str) -> str:
    return "/" + "/".join((*ROOT, *path.split("/")))


def _commands(scene: Scene) -> list[bytes]:
    """msgpack-packed meshcat commands that build the scene (objects, static poses, look)."""
    try:
        with warnings.catch_warnings():  # meshcat's package import warns about pyzmq APIs
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat.geometry  # noqa: F401
            import umsgpack
            from meshcat.commands import SetObject, SetProperty, SetTransform
            from meshcat.path import Path as MeshcatPath
    except ImportError as err:
        raise VizError("meshcat", f"cannot be imported ({err}); pip install meshcat") from err

    def mpath(path: str) -> Any:
        return MeshcatPath((*ROOT, *path.split("/")))

    # meshcat's gradient background renders black under software WebGL; without it the
    # transparent canvas shows the page's own light background.
    # meshcat's 20 m grid is replaced by the scene's own floor grid (see scene.floor_grid).
    out: list[Any] = [
        SetProperty("visible", False, MeshcatPath(("Background",))),
        SetProperty("visible", False, MeshcatPath(("Grid",))),
    ]
    for node in scene.animated:
        if node.shape is not None:
            out.append(SetObject(_meshcat_object(node.shape, node.path), path=mpath(node.path)))
    for snode in scene.static:
        if snode.shape is not None:
            out.append(SetObject(_meshcat_object(snode.shape, snode.path), path=mpath(snode.path)))
        out.append(
            SetTransform(np.asarray(snode.T_parent_node, dtype=np.float64), mpath(snode.path))
        )
    return [umsgpack.packb(_plain(cmd.lower())) for cmd in out]


def _plain(value: Any) -> Any:
    """numpy scalars to Python numbers, recursively, so that msgpack packs them natively."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _meshcat_object(shape: Shape, path: str) -> Any:
    """The meshcat object for ``shape``, with stable uuids derived from ``path``.

    meshcat's default uuids are ``uuid1`` values (time and host based); deriving them from
    the node path makes the page reproducible.
    """
    import meshcat.geometry as g

    color = int(shape.color)
    opacity = float(shape.opacity)
    size = [float(s) for s in shape.size]
    # Extra keys of a meshcat material are copied into the three.js material JSON.
    extra = {"depthTest": False, "transparent": True} if shape.on_top else {}

    def lambert() -> Any:
        return g.MeshLambertMaterial(color=color, opacity=opacity, **extra)

    if shape.kind == "cylinder":
        obj = g.Mesh(g.Cylinder(size[1], radius=size[0]), lambert())
    elif shape.kind == "sphere":
        obj = g.Mesh(g.Sphere(size[0]), lambert())
    elif shape.kind == "box":
        obj = g.Mesh(g.Box(size), lambert())
    elif shape.kind == "line":
        pts = np.asarray(shape.points, dtype=np.float32).T
        obj = g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(color=color, opacity=opacity))
    elif shape.kind == "segments":
        pts = np.asarray(shape.points, dtype=np.float32).T
        obj = g.LineSegments(
            g.PointsGeometry(pts), g.LineBasicMaterial(color=color, opacity=opacity)
        )
    elif shape.kind == "points":
        pts = np.asarray(shape.points, dtype=np.float32).T
        rgb = (
            np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=np.float32)
            / 255.0
        )
        colors = np.repeat(rgb[:, None], pts.shape[1], axis=1)
        obj = g.Points(g.PointsGeometry(pts, color=colors), g.PointsMaterial(size=size[0]))
    elif shape.kind == "mesh":
        import io

        if shape.data is None:
            raise VizError("shape.data", f"a mesh needs its STL bytes ({path})")
        obj = g.Mesh(g.StlMeshGeometry.from_stream(io.BytesIO(shape.data)), lambert())
    elif shape.kind == "triad":
        obj = g.triad(size[0])
    else:  # pragma: no cover - Shape.kind is a Literal
        raise VizError("shape.kind", f"unknown shape {shape.kind!r}")
    obj.uuid = f"tosscatch:{path}:object"
    obj.geometry.uuid = f"tosscatch:{path}:geometry"
    obj.material.uuid = f"tosscatch:{path}:material"
    return obj


def _frame_block(scene: Scene) -> np.ndarray:
    """(F, nodes, 11) float32: position, quaternion (x, y, z, w), scale, visible per frame."""
    count = scene.times.shape[0]
    block = np.zeros((count, len(scene.animated), 11), dtype=np.float32)
    for k, node in enumerate(scene.animated):
        block[:, k, 0:3] = node.position
        block[:, k, 3:7] = node.quaternion
        block[:, k, 7:10] = node.scale
        block[:, k, 10] = node.visible
    if not np.all(np.isfinite(block)):
        raise VizError("trajectories", "frame data is not finite after conversion to float32")
    return block


def decode_page_data(page: str) -> Mapping[str, Any]:
    """The embedded data of a page written by :func:`render_html` (for tests and tools).

    ``frames`` is returned decoded as an (F, nodes, 11) float32 array.

    Raises:
        VizError: the page holds no tosscatch data block.
    """
    match = re.search(r'<script type="application/json" id="tc-data">(.*?)</script>', page, re.S)
    if match is None:
        raise VizError("animation.html", "no tosscatch data block (id tc-data) in the page")
    data = json.loads(match.group(1))  # "<\/" is a JSON escape of "</"
    raw = np.frombuffer(base64.b64decode(data["frames"]), dtype="<f4")
    count = len(data["times"])
    nodes = len(data["nodes"])
    data["frames"] = raw.reshape(count, nodes, 11) if count * nodes else raw.reshape(0, 0, 11)
    return data
