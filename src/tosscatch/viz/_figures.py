"""What every figure module shares: a headless pyplot, imported late, and one way to save."""

from __future__ import annotations

from pathlib import Path
from typing import Any

DPI = 120  # [dots per inch] of every PNG figure


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg back end (no display), imported only when a figure is made."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: str | Path) -> Path:
    """Lay out, write as PNG and close ``fig``; returns the path."""
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=DPI)
    pyplot().close(fig)
    return out
