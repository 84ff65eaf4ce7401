"""Soft-finger grasp of the dough and the combined arm + dough dynamics (Satici Secs. II, IV).

- :mod:`~tosscatch.grasp.contacts`: ``B_c``, the Pfaffian ``A``, ``chi`` and row selection;
- :mod:`~tosscatch.grasp.dynamics`: the DAE of Satici eq. (11), RKMK4 with projection;
- :mod:`~tosscatch.grasp.forces`: finger forces behind a wrench, friction check;
- :mod:`~tosscatch.grasp.friction`: the least friction a wrench needs (conic, exact).
"""

from tosscatch.grasp.clearance import Clearance, hand_clearance
from tosscatch.grasp.contacts import (
    SOFT_FINGER_BASIS,
    Grasp,
    constraint_bias,
    constraint_matrix,
    contact_frames_under_disc,
    make_grasp,
    object_contact_map,
    select_independent_rows,
)
from tosscatch.grasp.dynamics import (
    ContactSolution,
    GraspedSystem,
    GraspState,
    StepReport,
    SystemTerms,
)
from tosscatch.grasp.forces import (
    FingerForces,
    distribute_wrench,
    distribute_wrench_along,
    distribute_wrenches,
)
from tosscatch.grasp.friction import FrictionRequirement, min_friction, min_friction_along

__all__ = [
    "SOFT_FINGER_BASIS",
    "Clearance",
    "ContactSolution",
    "FingerForces",
    "FrictionRequirement",
    "Grasp",
    "GraspState",
    "GraspedSystem",
    "StepReport",
    "SystemTerms",
    "constraint_bias",
    "constraint_matrix",
    "contact_frames_under_disc",
    "distribute_wrench",
    "distribute_wrench_along",
    "distribute_wrenches",
    "hand_clearance",
    "make_grasp",
    "min_friction",
    "min_friction_along",
    "object_contact_map",
    "select_independent_rows",
]
