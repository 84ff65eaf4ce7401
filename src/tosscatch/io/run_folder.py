"""Run folders: ``summary.json``, ``trajectories.npz``, ``figures/*.png``, ``animation.html``.

Writing is atomic: everything goes into a hidden temporary
sibling folder first and is renamed into place only once complete, with ``summary.json``
written last. A failure or an interrupt leaves no folder that looks complete and no
temporary sibling, and an older run at the same path survives until the new one is whole;
the siblings of a killed process are removed by the next run at that path.

A run never deletes a user's files: it replaces only an empty folder or an earlier run
folder (recognised by :func:`is_run_folder`), never the current directory, one of its
ancestors, ``/`` or the home directory, and the destination is checked before any work
(:func:`check_writable`).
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
from tosscatch.interrupt import raise_if_requested, signals_deferred

log = logging.getLogger(__name__)


#: What a run writes into its folder; a folder holding anything else is not replaced.
RUN_FILES: frozenset[str] = frozenset(
    {"summary.json", "trajectories.npz", "animation.html", "validation.json", "map.json", "map.csv"}
)  # map.*: ``tosscatch toss --map``
RUN_FIGURES = "figures"  # a folder of ``*.png`` files
#: ``summary.json``'s marker of a run folder: ``"package": "tosscatch"`` beside ``"scenario"``.
MARKER = ("package", "tosscatch")
_LEGACY_KEYS = ("scenario", "package_version", "created_utc")  # folders written before MARKER
_SUMMARY_MAX_BYTES = 64 * 2**20  # a summary.json larger than this is not one of ours
# ".NAME.partial-PID-" + 8 random characters: the temporary sibling of a run being written
_SIBLING_EXTRA = len("..partial-") + 7 + 1 + 8


def is_run_folder(path: str | Path) -> bool:
    """True when ``path`` is a folder a tosscatch run wrote and nothing else was added to it.

    A run folder holds a ``summary.json`` with :data:`MARKER` and a ``scenario`` (or, for
    folders written before the marker existed, ``scenario``, ``package_version`` and
    ``created_utc``), and otherwise only the names in :data:`RUN_FILES` and a ``figures/``
    folder of PNG files.
    """
    p = Path(path)
    try:
        names = {e.name: e for e in os.scandir(p)}
        summary_path = p / "summary.json"
        if "summary.json" not in names or summary_path.stat().st_size > _SUMMARY_MAX_BYTES:
            return False
        for name, entry in names.items():
            if name == RUN_FIGURES and entry.is_dir(follow_symlinks=False):
                figures = list(os.scandir(entry.path))
                if not all(f.is_file(follow_symlinks=False) for f in figures):
                    return False
                if not all(f.name.endswith(".png") for f in figures):
                    return False
            elif name not in RUN_FILES or not entry.is_file(follow_symlinks=False):
                return False
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return False
    if not isinstance(summary, dict) or not isinstance(summary.get("scenario"), str):
        return False
    key, value = MARKER
    return summary.get(key) == value or all(k in summary for k in _LEGACY_KEYS)


def _partial_prefix(out: Path) -> str:
    return f".{out.name}.partial-"


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists but belongs to another user
        return True
    return True


def clean_leftovers(out: str | Path) -> list[Path]:
    """Remove the temporary siblings of ``out`` left behind by killed runs; return them.

    A run writes into ``.NAME.partial-PID-XXXXXXXX`` and parks the run it replaces in
    ``.NAME.old-PID-XXXXXXXX`` for the instant of the swap. A sibling whose process ``PID``
    is gone (or that has no readable PID) is stale: a partial folder is removed; an old run
    is moved back to ``out`` when ``out`` is missing (the kill fell between the two renames),
    otherwise removed.
    """
    out = Path(out)
    removed: list[Path] = []
    try:
        siblings = list(out.parent.iterdir())
    except OSError:
        return removed
    for kind in ("partial", "old"):
        prefix = f".{out.name}.{kind}-"
        for sibling in siblings:
            if not sibling.name.startswith(prefix) or not sibling.is_dir():
                continue
            pid_text = sibling.name[len(prefix) :].split("-", 1)[0]
            if pid_text.isdigit() and _pid_alive(int(pid_text)):
                continue
            if kind == "old" and not out.exists() and is_run_folder(sibling):
                with contextlib.suppress(OSError):
                    os.replace(sibling, out)
                    log.warning("restored %s from an interrupted replacement", out)
                    continue
            shutil.rmtree(sibling, ignore_errors=True)
            removed.append(sibling)
            log.info("removed %s, left by an interrupted run", sibling)
    return removed


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def check_writable(
    out_dir: str | Path,
    field: str = "--out",
    *,
    replaceable: Callable[[Path], bool] = is_run_folder,
    kind: str = "run folder",
) -> Path:
    """Fail early, before heavy work, if ``out_dir`` cannot become a run folder.

    The destination must be new, an empty folder or a folder that ``replaceable`` accepts (a
    run folder, :func:`is_run_folder`; a campaign passes its own test and ``kind``): a run
    replaces nothing else. The current directory, its ancestors, ``/`` and the home
    directory are never replaced. The nearest existing ancestor must accept a new folder
    (tried, then removed), which also refuses ``/proc/x`` and ``/sys/x``, and every new name
    must fit the file system with room for the temporary sibling. Stale temporary siblings
    of killed runs are removed (:func:`clean_leftovers`).

    Raises:
        OutputError: naming ``field``, for any of the reasons above.
    """
    raw = os.fspath(out_dir)
    if not raw.strip():
        raise OutputError(field, "must not be empty (it would name the current directory)")
    if "\0" in raw:
        raise OutputError(field, "must not contain a NUL character")
    try:
        out = Path(raw).expanduser().resolve()
        cwd = Path.cwd().resolve()
        home = Path.home().resolve()
    except (OSError, RuntimeError) as err:
        raise OutputError(field, f"cannot resolve {raw!r}: {err}") from err
    if out == cwd or out in cwd.parents:
        raise OutputError(
            field, f"{out} is the current directory or one of its parents; a run never replaces it"
        )
    if out == home or out == Path(out.anchor):
        raise OutputError(
            field, f"{out} is the home or the root directory; a run never replaces it"
        )
    ancestor = out.parent
    missing = [out.name]
    try:
        while not ancestor.exists():
            missing.append(ancestor.name)
            ancestor = ancestor.parent
        out_exists = out.exists()
    except OSError as err:  # e.g. a component longer than the file system allows
        raise OutputError(field, f"cannot use {raw!r}: {err.strerror or err}") from err
    if not ancestor.is_dir():
        raise OutputError(field, f"cannot write below {ancestor}: it is not a folder")
    limit = _name_max(ancestor)
    for name in missing:
        extra = _SIBLING_EXTRA if name == out.name else 0
        if len(os.fsencode(name)) + extra > limit:
            raise OutputError(
                field,
                f"the name {name[:40]!r}... is {len(os.fsencode(name))} bytes long; the file "
                f"system allows {limit}, and a run needs {_SIBLING_EXTRA} more for its "
                "temporary sibling",
            )
    if out_exists:
        if not out.is_dir():
            raise OutputError(field, f"{out} exists and is not a folder")
        try:
            empty = not any(out.iterdir())
        except OSError as err:
            raise OutputError(field, f"cannot read {out}: {err.strerror or err}") from err
        if not empty and not replaceable(out):
            raise OutputError(
                field,
                f"{out} is not a tosscatch {kind} (it holds files a run did not write); "
                f"a run replaces only an empty folder or an earlier {kind}: choose another "
                "--out",
            )
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(field, f"cannot write below {ancestor}")
    with signals_deferred():
        try:
            probe = tempfile.mkdtemp(prefix=".tosscatch-probe-", dir=ancestor)
        except OSError as err:
            raise OutputError(
                field, f"cannot write below {ancestor}: {err.strerror or err}"
            ) from err
        os.rmdir(probe)
    if ancestor == out.parent:
        clean_leftovers(out)
    return out


def _umask() -> int:
    """The process's file-creation mask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def make_staging_dir(parent: Path, prefix: str) -> Path:
    """A new hidden folder in ``parent`` with the permissions the user's umask gives folders.

    ``tempfile.mkdtemp`` creates mode 0700 whatever the umask, and the staging folder becomes
    the run folder by a rename; a run folder must be as readable as any folder the user makes.
    """
    path = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    os.chmod(path, 0o777 & ~_umask())
    return path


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
        out_dir: destination folder: new, empty, or an earlier run folder, which is
            replaced as a whole (:func:`check_writable`).
        scenario: scenario name recorded in the summary (``"pizza"``, ``"toss"``, ``"paddle"``).
        summary: key numbers; numpy values are converted. ``scenario``, the marker
            ``"package": "tosscatch"``, ``package_version`` and ``created_utc`` are added, and
            ``animation_error`` when the animation failed.
        trajectories: arrays saved to ``trajectories.npz``.
        figures: callback that writes PNG files into the ``figures/`` folder it is given.
        animation: build ``animation.html`` with :mod:`tosscatch.viz.animation`.

    Raises:
        OutputError: the folder cannot be written, or is not one a run may replace.
        Interrupted: SIGINT/SIGTERM (under the CLI's handlers): the temporary sibling is
            removed and an older run at ``out_dir`` is kept.
    """
    from tosscatch import __version__

    out = check_writable(out_dir)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with signals_deferred():  # created and registered for cleanup in one step
            tmp = make_staging_dir(out.parent, f"{_partial_prefix(out)}{os.getpid()}-")
    except OSError as err:
        raise OutputError("--out", f"cannot write {out}: {err.strerror or err}") from err
    try:
        arrays: dict[str, Any] = {k: np.asarray(v) for k, v in trajectories.items()}
        np.savez_compressed(tmp / "trajectories.npz", **arrays)
        full = dict(summary)
        full["scenario"] = scenario
        full[MARKER[0]] = MARKER[1]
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
        raise_if_requested()  # an interrupt that was swallowed on the way must not commit
        with signals_deferred():  # both renames or neither
            if out.exists() and any(out.iterdir()) and not is_run_folder(out):
                raise OutputError(
                    "--out", f"{out} is not a tosscatch run folder (files appeared in it)"
                )
            old = None
            if out.exists():
                old = Path(
                    tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=out.parent)
                )
                os.rmdir(old)
                os.replace(out, old)
            os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except OSError as err:
        shutil.rmtree(tmp, ignore_errors=True)
        raise OutputError("--out", f"cannot write {out}: {err.strerror or err}") from err
    except BaseException:
        with signals_deferred():
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
