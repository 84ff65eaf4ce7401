"""A finished pizza run folder, read back for a replay: what :mod:`replay` needs, checked.

A tosscatch run folder has a ``summary.json`` with ``"scenario"`` and ``"package_version"``
(written by :func:`tosscatch.io.write_run`) and a ``trajectories.npz`` that follows the
run-folder contract (``docs/architecture.md``). The replay needs, beyond the drawing keys,
``V_tool_body``, ``V_dough_body``, ``release_index``, ``contact_index``,
``finger_points_tool`` and ``palm_centre_tool``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import ValidationError

__all__ = ["REPLAY_KEYS", "RunRecord", "load_run"]

#: The trajectories.npz keys a replay reads.
REPLAY_KEYS: tuple[str, ...] = (
    "t",
    "T_world_tool",
    "T_world_dough",
    "V_tool_body",
    "V_dough_body",
    "dough_radius",
    "dough_thickness",
    "release_index",
    "contact_index",
    "finger_points_tool",
    "palm_centre_tool",
)


@dataclass(frozen=True)
class RunRecord:
    """The replay's view of a pizza run folder (SI units; frames as in the contract).

    Attributes:
        run_dir: the folder.
        summary: ``summary.json`` as written.
        t: sample times (N,) [s]; T_world_tool, T_world_dough: poses (N, 4, 4).
        V_tool_body, V_dough_body: body twists ``[v; w]`` (N, 6) [m/s, rad/s].
        dough_radius, dough_thickness: (N,) [m].
        release_index: the release sample; contact_index: the catch sample (-1: none).
        finger_points_tool: (k, 3) [m]; palm_centre_tool: (3,) [m], tool frame.
        mass: dough mass [kg]; mu: the run's Coulomb coefficient [-];
        torsional_friction: gamma [m]; gravity: [m/s^2].
        absorb_t, absorb_T_world_tool: the absorb's tool poses (M,), (M, 4, 4) from the
            contact on (empty when the run had no absorb, or was written before it).
    """

    run_dir: Path
    summary: dict[str, Any]
    t: Array
    T_world_tool: Array
    T_world_dough: Array
    V_tool_body: Array
    V_dough_body: Array
    dough_radius: Array
    dough_thickness: Array
    release_index: int
    contact_index: int
    finger_points_tool: Array
    palm_centre_tool: Array
    mass: float
    mu: float
    torsional_friction: float
    gravity: float
    absorb_t: Array = field(default_factory=lambda: np.zeros(0))
    absorb_T_world_tool: Array = field(default_factory=lambda: np.zeros((0, 4, 4)))

    @property
    def params(self) -> dict[str, Any]:
        """The run's resolved parameters (``summary.json``'s ``"params"``)."""
        return dict(self.summary.get("params", {}))


def _number(d: dict[str, Any], key: str, field: str) -> float:
    x = d.get(key)
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x <= 0:
        raise ValidationError(field, f"must be a positive number in summary.json, got {x!r}")
    return float(x)


def load_run(run_dir: str | Path) -> RunRecord:
    """Read and check a pizza run folder.

    Raises:
        ValidationError: ``RUN_DIR`` is not a tosscatch pizza run folder, or a key the replay
            needs is missing or malformed (named as ``trajectories.npz: <key>``).
    """
    folder = Path(run_dir).expanduser()
    summary_path = folder / "summary.json"
    if not folder.is_dir():
        raise ValidationError("RUN_DIR", f"{folder} is not a folder")
    try:
        summary = json.loads(summary_path.read_text())
    except FileNotFoundError as err:
        raise ValidationError(
            "RUN_DIR", f"{folder} is not a tosscatch run folder (no summary.json)"
        ) from err
    except (OSError, ValueError) as err:
        raise ValidationError("summary.json", f"cannot be read: {err}") from err
    if not isinstance(summary, dict) or "package_version" not in summary:
        raise ValidationError("RUN_DIR", f"{folder} is not a tosscatch run folder")
    if summary.get("scenario") != "pizza":
        raise ValidationError(
            "RUN_DIR",
            f"only pizza runs can be validated, this is a {summary.get('scenario')!r} run",
        )
    try:
        with np.load(folder / "trajectories.npz") as npz:
            keep = (*REPLAY_KEYS, *ABSORB_KEYS)
            arrays = {k: np.asarray(npz[k]) for k in npz.files if k in keep}
    except FileNotFoundError as err:
        raise ValidationError("trajectories.npz", f"missing in {folder}") from err
    except (OSError, ValueError) as err:
        raise ValidationError("trajectories.npz", f"cannot be read: {err}") from err
    missing = [k for k in REPLAY_KEYS if k not in arrays]
    if missing:
        raise ValidationError(
            f"trajectories.npz: {missing[0]}",
            f"missing (needed by the replay: {', '.join(missing)}); rerun the scenario with "
            "this version of tosscatch",
        )
    n = arrays["t"].size
    shapes = {
        "T_world_tool": (n, 4, 4),
        "T_world_dough": (n, 4, 4),
        "V_tool_body": (n, 6),
        "V_dough_body": (n, 6),
        "dough_radius": (n,),
        "dough_thickness": (n,),
        "palm_centre_tool": (3,),
    }
    for key, shape in shapes.items():
        if arrays[key].shape != shape:
            raise ValidationError(
                f"trajectories.npz: {key}", f"must have shape {shape}, got {arrays[key].shape}"
            )
    fingers = np.asarray(arrays["finger_points_tool"], dtype=float)
    if fingers.ndim != 2 or fingers.shape[1] != 3 or fingers.shape[0] < 1:
        raise ValidationError(
            "trajectories.npz: finger_points_tool", f"must be (k, 3), got {fingers.shape}"
        )
    for key in REPLAY_KEYS:
        if arrays[key].dtype.kind == "f" and not np.all(np.isfinite(arrays[key])):
            raise ValidationError(f"trajectories.npz: {key}", "must be finite")
    release, contact = int(arrays["release_index"]), int(arrays["contact_index"])
    if not 0 <= release < n:
        raise ValidationError(
            "trajectories.npz: release_index", f"must be in [0, {n}), got {release}"
        )
    if contact != -1 and not release < contact < n:
        raise ValidationError(
            "trajectories.npz: contact_index", f"must be -1 or in ({release}, {n}), got {contact}"
        )
    params = summary.get("params")
    if not isinstance(params, dict):
        raise ValidationError("summary.json: params", "missing")
    dough, fingers_p = params.get("dough", {}), params.get("fingers", {})
    return RunRecord(
        run_dir=folder,
        summary=summary,
        t=arrays["t"].astype(float),
        T_world_tool=arrays["T_world_tool"].astype(float),
        T_world_dough=arrays["T_world_dough"].astype(float),
        V_tool_body=arrays["V_tool_body"].astype(float),
        V_dough_body=arrays["V_dough_body"].astype(float),
        dough_radius=arrays["dough_radius"].astype(float),
        dough_thickness=arrays["dough_thickness"].astype(float),
        release_index=release,
        contact_index=contact,
        finger_points_tool=fingers,
        palm_centre_tool=arrays["palm_centre_tool"].astype(float),
        mass=_number(dough, "mass", "summary.json: params.dough.mass"),
        mu=_number(fingers_p, "mu", "summary.json: params.fingers.mu"),
        torsional_friction=_number(
            fingers_p, "torsional_friction", "summary.json: params.fingers.torsional_friction"
        ),
        gravity=_number(params, "gravity", "summary.json: params.gravity"),
        **_absorb(arrays),
    )


#: The absorb's keys the catch replay follows after the contact (optional: older folders).
ABSORB_KEYS: tuple[str, ...] = ("absorb_t", "absorb_T_world_tool")


def _absorb(arrays: dict[str, Array]) -> dict[str, Array]:
    """The absorb's tool poses, checked (empty when the folder has none)."""
    if not all(k in arrays for k in ABSORB_KEYS) or arrays["absorb_t"].size == 0:
        return {}
    t, T = arrays["absorb_t"].astype(float), arrays["absorb_T_world_tool"].astype(float)
    if t.ndim != 1 or T.shape != (t.size, 4, 4):
        raise ValidationError(
            "trajectories.npz: absorb_T_world_tool", f"must be ({t.size}, 4, 4) beside absorb_t"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(T)) and np.all(np.diff(t) > 0.0)):
        raise ValidationError(
            "trajectories.npz: absorb_t",
            "must be finite and strictly increasing, with finite poses",
        )
    return {"absorb_t": t, "absorb_T_world_tool": T}
