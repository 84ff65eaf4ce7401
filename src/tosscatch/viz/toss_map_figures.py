"""The toss feasibility map as a figure, and the map's folder (table + figure).

:func:`toss_map_figure` draws, over apex height and revolutions, the feasible cells, the
contours of ``mu_required`` and the limiting constraint of every cell (a letter per cell);
:func:`write_toss_map` writes ``map.json``, ``map.csv`` and ``figures/toss_map.png``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch.errors import VizError
from tosscatch.planning.toss.feasibility_map import MapRow
from tosscatch.viz._figures import pyplot, save

__all__ = ["toss_map_figure", "write_toss_map"]

_LETTER = {"friction": "F", "position": "P", "velocity": "V", "torque": "T", "singularity": "S"}


def _grid(
    rows: Sequence[MapRow],
) -> tuple[np.ndarray, np.ndarray, dict[tuple[float, float], MapRow]]:
    if not rows:
        raise VizError("rows", "the map has no cells")
    cells = {(r.h_d, r.n_d): r for r in rows}
    return np.unique([r.h_d for r in rows]), np.unique([r.n_d for r in rows]), cells


def toss_map_figure(
    rows: Sequence[MapRow], *, paper_target: tuple[float, float] = (0.5, 5.0)
) -> Any:
    """The map figure (a matplotlib Figure; the caller saves or closes it).

    Green cells are feasible, with their ``mu_required`` printed (not contoured: the plan is
    the shortest toss, so friction is used up to mu wherever the spin-up limits it, and
    contours of a near-constant field are noise); red ones are not. Letters: the limiting
    constraint (F friction, P position, V velocity, T torque, S singularity), ``*`` when
    feasible. The star marks the paper's target.
    """
    hs, ns, cells = _grid(rows)
    plt = pyplot()
    feasible = np.array([[float(cells[(h, n)].feasible) for n in ns] for h in hs])
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    ax.pcolormesh(
        ns, hs, feasible, shading="nearest", cmap="RdYlGn", vmin=-0.5, vmax=1.5, alpha=0.6
    )
    for h in hs:
        for n in ns:
            r = cells[(h, n)]
            label = _LETTER.get(r.limiting, "?") + ("*" if r.feasible else "")
            if r.feasible and r.mu_required is not None:
                label += f"\n{r.mu_required:.2f}"
            ax.text(n, h, label, ha="center", va="center", fontsize=8)
    ax.plot([paper_target[1]], [paper_target[0]], marker="*", color="tab:blue", markersize=12,
            linestyle="none", label="paper's target")  # fmt: skip
    ax.set_yscale("log")
    ax.set_xlabel("revolutions n_d [-]")
    ax.set_ylabel("apex height above release h_d [m]")
    ax.set_title("Planned toss: feasible (green), limiting constraint per cell (* = ok)")
    ax.legend(loc="lower right", fontsize=8)
    return fig


def write_toss_map(
    rows: Sequence[MapRow], folder: Path | str, *, figure: bool = True
) -> dict[str, Path]:
    """Write ``map.json`` (``{"kind": "tosscatch-toss-map", "rows": [...]}``), ``map.csv``
    (one row per cell, the :class:`MapRow` fields) and ``figures/toss_map.png``.

    Returns:
        The paths written, by name (``json``, ``csv``, ``figure``).

    Raises:
        VizError: no rows.
    """
    if not rows:
        raise VizError("rows", "the map has no cells")
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    records = [dataclasses.asdict(r) for r in rows]
    paths = {"json": out / "map.json", "csv": out / "map.csv"}
    text = json.dumps({"kind": "tosscatch-toss-map", "rows": records}, indent=1)
    paths["json"].write_text(text + "\n", encoding="utf-8")
    with paths["csv"].open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(records[0]))
        writer.writeheader()
        writer.writerows(records)
    if figure:
        (out / "figures").mkdir(exist_ok=True)
        paths["figure"] = save(toss_map_figure(rows), out / "figures" / "toss_map.png")
    return paths
