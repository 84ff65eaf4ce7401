"""Plain data (dicts, lists, numbers, arrays) of the phases' frozen results.

The run folder's JSON is written from these (:mod:`tosscatch.io.run_folder` turns arrays
into lists); a result's field names are its keys in ``summary.json``, so the type checker
sees the run-folder contract.
"""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["plain"]


def plain(value: Any) -> Any:
    """``value`` as plain data: dataclasses by field (or their own ``to_dict()``), recursively."""
    to_dict = getattr(value, "to_dict", None)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        if callable(to_dict):
            return to_dict()
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {k: plain(item) for k, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    return value
