"""Public boundaries: no module imports a ``_private`` name from another subpackage.

The test walks every module under ``src/tosscatch`` with :mod:`ast` and resolves each
import (absolute or relative) to its module path. An import crosses a boundary when the
imported module belongs to a different subpackage than the importer (the first component
after ``tosscatch``); it is private when the imported module has a ``_``-prefixed component
below ``tosscatch`` or an imported name starts with ``_``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "tosscatch"

#: Top-level private modules shared by every subpackage on purpose: the input checks (one
#: implementation of every field check, each naming the field) and the one compiled pivoted
#: elimination the numba kernels of ``grasp`` and ``control`` call; the table of every numba
#: kernel a pizza run compiles, with its signature, for compiling them ahead of a run; the
#: kernels' interpreted twins that run while a child compiles them.
ALLOWED_MODULES = {
    "tosscatch._validate", "tosscatch._gauss", "tosscatch._warmup", "tosscatch._interpreted",
}  # fmt: skip

#: Violations left inside ``planning/`` (fixed by the planning split); none are imports
#: today (``plan_catch`` calling ``FlightPrediction._catch_target`` is a method call, which
#: this walker does not see). An entry here must still occur (second test).
KNOWN: set[str] = set()


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _subpackage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _resolve(importer: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = importer.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(path: Path) -> list[tuple[str, str]]:
    """``(module, name)`` of every import in ``path`` (``name`` empty for ``import x``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    importer = _module_name(path)
    out: list[tuple[str, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((alias.name, "") for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = _resolve(importer, path.name == "__init__.py", node)
            out.extend((module, alias.name) for alias in node.names)
    return out


def _private(name: str) -> bool:
    """``_name`` is private; dunders (``__version__``) are public by convention."""
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _violations() -> set[str]:
    found = set()
    for path in sorted(SRC.rglob("*.py")):
        importer = _module_name(path)
        for module, name in _imports(path):
            if not module.startswith("tosscatch"):
                continue
            target = f"{module}.{name}" if name and module == "tosscatch" else module
            if target in ALLOWED_MODULES or module in ALLOWED_MODULES:
                continue
            if _subpackage(target) == _subpackage(importer):
                continue
            private_module = any(_private(part) for part in target.split(".")[1:])
            if private_module or _private(name):
                found.add(f"{importer}: {module} import {name or '*'}")
    return found


def test_no_cross_subpackage_private_imports() -> None:
    found = _violations()
    assert found - KNOWN == set(), "\n".join(sorted(found - KNOWN))


def test_the_known_violations_still_exist() -> None:
    """An entry fixed elsewhere must leave :data:`KNOWN` (the list cannot go stale)."""
    assert KNOWN - _violations() == set()


@pytest.mark.parametrize(
    ("source", "importer", "flagged"),
    [
        ("from tosscatch.bodies.dough import _state_unchecked\n", "estimation/x.py", True),
        ("from tosscatch.bodies import _fast\n", "estimation/x.py", True),
        ("from ..bodies._fast import cross\n", "estimation/x.py", True),
        ("from tosscatch.bodies.dough import _state_unchecked\n", "bodies/x.py", False),
        ("from tosscatch import _validate as v\n", "estimation/x.py", False),
        ("from tosscatch.bodies import predict_unchecked\n", "estimation/x.py", False),
    ],
)
def test_the_walker_flags_what_it_should(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, source: str, importer: str, flagged: bool
) -> None:
    """The detector on small files (so the main test can fail)."""
    root = tmp_path / "tosscatch"
    target = root / importer
    target.parent.mkdir(parents=True)
    (root / "__init__.py").write_text("")
    target.write_text(source)
    monkeypatch.setattr(__import__(__name__), "SRC", root)
    assert bool(_violations()) is flagged
