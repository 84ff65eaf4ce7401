"""Shared pieces of the campaign tests: a short pizza spec and runners that fail on purpose.

The runners are sent to Dask worker processes; cloudpickle sends this module by value, so
the workers need not import it from the tests folder.
"""

from __future__ import annotations

import os
import sys
from typing import Any

import cloudpickle

from tosscatch.campaigns.spec import RunTask

cloudpickle.register_pickle_by_value(sys.modules[__name__])

#: A short pizza campaign: a 0.25 m toss by the paper's law, a 250 Hz loop (about 0.3 s per
#: run), three varied parameters of three kinds and one fixed one.
SHORT_SPEC = """\
scenario = "pizza"
runs = {runs}
seed = 11
retries = {retries}

[config]
toss.h_d = 0.25
toss.mode = "paper"
toss.n_d = 5.0
toss.substeps = 2
catch.control_rate = 250.0
camera.rate = 125.0

[parameters."dough.mass"]
distribution = "normal"
sigma = 0.05
low = 0.2

[parameters."toss.twist_perturbation[0]"]
distribution = "uniform"
low = -0.3
high = 0.3

[parameters."catch.integrator"]
distribution = "choice"
values = ["rk4", "euler"]

[parameters.fingers.mu]
distribution = "fixed"
value = 2.0
"""


def short_spec(runs: int = 5, retries: int = 2) -> str:
    return SHORT_SPEC.format(runs=runs, retries=retries)


def quick_runner(task: RunTask) -> tuple[str, str, dict[str, Any]]:
    """No physics: caught when the sampled mass is below 0.4 kg."""
    caught = task.values["dough.mass"] < 0.4
    return ("caught" if caught else "missed"), "synthetic", {"t_f": 0.5 + task.index}


def raising_runner(task: RunTask) -> tuple[str, str, dict[str, Any]]:
    """Raises on odd indices."""
    if task.index % 2:
        raise ValueError(f"synthetic failure of run {task.index}")
    return quick_runner(task)


def dying_runner(task: RunTask) -> tuple[str, str, dict[str, Any]]:
    """Kills its worker process: run 1 on its first attempt, run 2 on every attempt."""
    if (task.index == 1 and task.attempt == 1) or task.index == 2:
        os._exit(13)
    return quick_runner(task)
