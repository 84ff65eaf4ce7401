"""tosscatch: dynamic nonprehensile manipulation — robots that toss and catch.

The public surface is organised by concept; import from the subpackages:

- :mod:`tosscatch.lie` — SO(3)/SE(3) algebra (twists ordered ``[v; w]``).
- :mod:`tosscatch.robots` — :class:`~tosscatch.robots.Robot` on Pinocchio, catalog models.
- :mod:`tosscatch.bodies` — the variable-inertia dough and its free flight.
- :mod:`tosscatch.estimation` — flight estimation from noisy pose measurements.
- :mod:`tosscatch.grasp` — soft-finger grasp constraints and the combined DAE.
- :mod:`tosscatch.planning` — catch trajectories.
- :mod:`tosscatch.redundancy` — virtual nonprehensile joints, the paddle's ballistic task
  planner and redundancy resolution.
- :mod:`tosscatch.control` — toss and catch controllers.
- :mod:`tosscatch.scenarios` — the papers' scenarios, defaults as data.
- :mod:`tosscatch.validation` — a finished run replayed in MuJoCo (optional ``mujoco``).
- :mod:`tosscatch.viz` — figures and the offline 3D animation (imported lazily).
"""

import logging

from tosscatch.errors import InputError, OutputError, SolverError, TossCatchError

__version__ = "0.1.0"

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = ["InputError", "OutputError", "SolverError", "TossCatchError", "__version__"]
