"""Virtual nonprehensile joints and optimised redundancy resolution (Schill and Buss).

- :class:`AugmentedPlanarArm` — planar 2R kinematics augmented with a virtual prismatic
  joint along the paddle (Schill Sec. II-A).
- :class:`BallisticPath`, :func:`plan_ballistic_path` — the dynamical-system task planner on a
  ballistic path (Schill Sec. IV-A, eqs. (11)-(14)).
- :func:`weighted_pseudo_inverse`, :func:`gradient_projection_rates`,
  :func:`null_space_projector` — Schill eqs. (5)-(7).
- :class:`ConstraintLimits`, :func:`inverse_distance`, :func:`inverse_dynamics` — the
  constraint vector of Schill eqs. (1)-(3) and the barrier of eq. (9).
- :class:`PaddleTask`, :func:`resolve`, :func:`simulate_batch` — S1, S2, S3 joint
  trajectories with their constraint evaluation (Schill Sec. IV-B).
- :func:`optimise_redundancy` — the offline optimisation of Schill eq. (10).
- :func:`feasible_interval`, :func:`bisect_boundary` — flexibility studies (Sec. IV-C).
"""

from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.ballistic_path import (
    BallisticPath,
    BallisticPathPlan,
    ballistic_path_step,
    plan_ballistic_path,
)
from tosscatch.redundancy.constraints import (
    ArmDynamics,
    ConstraintLimits,
    ReflectedInertia,
    differentiate,
    extended_inverse_distance,
    inverse_distance,
    inverse_dynamics,
    range_centring_objective,
)
from tosscatch.redundancy.flexibility import (
    Boundary,
    FeasibleInterval,
    bisect_boundary,
    feasible_interval,
)
from tosscatch.redundancy.optimisation import (
    OptimisationResult,
    OptimiserStatus,
    optimise_redundancy,
)
from tosscatch.redundancy.pseudo_inverse import (
    gradient_projection_rates,
    null_space_projector,
    weighted_pseudo_inverse,
)
from tosscatch.redundancy.resolution import (
    METHODS,
    BatchSimulation,
    JointTrajectory,
    PaddleTask,
    RedundancyParameters,
    TrajectoryStatus,
    decoupled_workspace_error,
    resolve,
    simulate_batch,
)

__all__ = [
    "METHODS",
    "ArmDynamics",
    "AugmentedPlanarArm",
    "BallisticPath",
    "BallisticPathPlan",
    "BatchSimulation",
    "Boundary",
    "ConstraintLimits",
    "FeasibleInterval",
    "JointTrajectory",
    "OptimisationResult",
    "OptimiserStatus",
    "PaddleTask",
    "RedundancyParameters",
    "ReflectedInertia",
    "TrajectoryStatus",
    "ballistic_path_step",
    "bisect_boundary",
    "decoupled_workspace_error",
    "differentiate",
    "extended_inverse_distance",
    "feasible_interval",
    "gradient_projection_rates",
    "inverse_distance",
    "inverse_dynamics",
    "null_space_projector",
    "optimise_redundancy",
    "plan_ballistic_path",
    "range_centring_objective",
    "resolve",
    "simulate_batch",
    "weighted_pseudo_inverse",
]
