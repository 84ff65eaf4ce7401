"""Run folders: ``summary.json``, ``trajectories.npz``, ``figures/*.png``, ``animation.html``.

Writing is atomic (DESIGN.md, "Outputs of a run"): everything goes into a hidden temporary
sibling folder first and is renamed into place only once complete, with ``summary.json``
written last. A failure leaves no folder that looks complete, and an older run at the same
path survives until the new one is whole.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import importlib
import json
import logging
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch.errors import OutputError

log = logging.getLogger(__name__)


def check_writable(out_dir: str | Path, field: str = "--out") -> Path:
    """Fail early, before heavy work, if ``out_dir`` cannot become a run folder.

    Raises:
        OutputError: ``out_dir`` is a file, or its nearest existing ancestor is not writable.
    """
    out = Path(out_dir).expanduser().resolve()
    if out.exists() and not out.is_dir():
        raise OutputError(field, f"{out} exists and is not a folder")
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(field, f"cannot write below {parent}")
    return out


def to_jsonable(value: Any) -> Any:
    """Convert numpy arrays and scalars (recursively) to plain JSON types; NaN/Inf -> None."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, Path):
        return str(value)
    return value


def _write_animation(run_dir: Path) -> str | None:
    """Build ``animation.html``; returns an error message instead of raising."""
    try:
        module = importlib.import_module("tosscatch.viz.animation")
    except ImportError as err:
        return f"animation module unavailable: {err}"
    try:
        module.write_animation(run_dir)
    except Exception as err:  # the run's numbers must survive a broken animation
        log.warning("animation failed: %s", err)
        return f"{type(err).__name__}: {err}"
    return None


def write_run(
    out_dir: str | Path,
    *,
    scenario: str,
    summary: Mapping[str, Any],
    trajectories: Mapping[str, Any],
    figures: Callable[[Path], None] | None = None,
    animation: bool = True,
) -> Path:
    """Write a complete run folder atomically and return its path.

    Args:
        out_dir: destination folder; replaced as a whole if it already exists.
        scenario: scenario name recorded in the summary (``"pizza"``, ``"toss"``, ``"paddle"``).
        summary: key numbers; numpy values are converted. ``scenario``, ``package_version``
            and ``created_utc`` are added, and ``animation_error`` when the animation failed.
        trajectories: arrays saved to ``trajectories.npz``.
        figures: callback that writes PNG files into the ``figures/`` folder it is given.
        animation: build ``animation.html`` with :mod:`tosscatch.viz.animation`.

    Raises:
        OutputError: the folder cannot be written.
    """
    from tosscatch import __version__

    out = check_writable(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        arrays: dict[str, Any] = {k: np.asarray(v) for k, v in trajectories.items()}
        np.savez_compressed(tmp / "trajectories.npz", **arrays)
        full = dict(summary)
        full["scenario"] = scenario
        full["package_version"] = __version__
        full["created_utc"] = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        # The animation reads summary.json; give it a provisional copy, then rewrite it last.
        provisional = tmp / "summary.json"
        provisional.write_text(json.dumps(to_jsonable(full), indent=2) + "\n")
        if figures is not None:
            fig_dir = tmp / "figures"
            fig_dir.mkdir()
            figures(fig_dir)
        if animation:
            error = _write_animation(tmp)
            if error is not None:
                full["animation_error"] = error
        (tmp / "summary.json.part").write_text(json.dumps(to_jsonable(full), indent=2) + "\n")
        os.replace(tmp / "summary.json.part", tmp / "summary.json")
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.rmdir(old)
            os.replace(out, old)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except OSError as err:
        shutil.rmtree(tmp, ignore_errors=True)
        raise OutputError("--out", f"cannot write {out}: {err}") from err
    except BaseException:
        with contextlib.suppress(OSError):
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
