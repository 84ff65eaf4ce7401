"""What a toss plan is asked for: the arm, the grasp, the release twist, friction and options."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough
from tosscatch.errors import PlanningError
from tosscatch.grasp import Grasp
from tosscatch.planning.toss.release import BRAKE_MARGIN, FINGER_OPENING_TIME
from tosscatch.robots import Robot

__all__ = ["TossProblem"]


@dataclass(frozen=True, eq=False)
class TossProblem:
    """A toss from rest in the grasp to a release twist.

    Attributes:
        robot: the arm (only its public kinematics, dynamics and limits are used).
        dough: the dough held (constant shape in the hand).
        grasp: fingers and the dough's pose in the tool frame.
        q0: joint angles at rest at the start (n,) [rad].
        V_release: the dough's body release twist ``[v; w]`` (6,) [m/s, rad/s].
        mu: Coulomb friction of the fingers [-] > 0.
        torsional_friction: soft-finger torsion coefficient gamma [m] >= 0.
        min_normal_force: least normal force per finger [N] >= 0.
        gravity: gamma [m/s^2] > 0 (the robot's gravity must agree).
        rate: sample rate of the returned plan [Hz], 100-10000.
        search_samples: samples per phase while durations are searched, 20-2000.
        brake_margin: the brake's excess over gravity, fraction of g, 0.01-5.
        finger_opening_time: [s], 0-0.5.
        spin_bounds, launch_bounds: ``(min, max)`` searched durations [s], 0.01-20.
        duration_rtol: relative width at which a duration search stops, 1e-4-0.5.
        sigma_min: least singular value of the body Jacobian accepted, > 0.
    """

    robot: Robot
    dough: Dough
    grasp: Grasp
    q0: Array
    V_release: Array
    mu: float
    torsional_friction: float
    min_normal_force: float = 0.0
    gravity: float = 9.81
    rate: float = 1000.0
    search_samples: int = 60
    brake_margin: float = BRAKE_MARGIN
    finger_opening_time: float = FINGER_OPENING_TIME
    spin_bounds: tuple[float, float] = (0.05, 4.0)
    launch_bounds: tuple[float, float] = (0.05, 0.6)
    duration_rtol: float = 0.02
    sigma_min: float = 0.01

    def __post_init__(self) -> None:
        n = self.robot.n
        object.__setattr__(self, "q0", v.vector(self.q0, n, "q0", PlanningError))
        object.__setattr__(
            self, "V_release", v.vector(self.V_release, 6, "V_release", PlanningError)
        )
        v.positive(self.mu, "mu", PlanningError)
        v.nonnegative(self.torsional_friction, "torsional_friction", PlanningError)
        v.nonnegative(self.min_normal_force, "min_normal_force", PlanningError)
        v.in_range(self.rate, 100.0, 1e4, "rate", PlanningError)
        v.in_range(self.search_samples, 20, 2000, "search_samples", PlanningError)
        v.in_range(self.brake_margin, 0.01, 5.0, "brake_margin", PlanningError)
        v.in_range(self.finger_opening_time, 0.0, 0.5, "finger_opening_time", PlanningError)
        v.in_range(self.duration_rtol, 1e-4, 0.5, "duration_rtol", PlanningError)
        v.positive(self.sigma_min, "sigma_min", PlanningError)
        for name in ("spin_bounds", "launch_bounds"):
            lo, hi = (float(x) for x in getattr(self, name))
            if not (0.01 <= lo < hi <= 20.0):
                raise PlanningError(
                    name, f"must be (min, max) with 0.01 <= min < max <= 20 s, got {(lo, hi)}"
                )
        g = v.positive(self.gravity, "gravity", PlanningError)
        if not np.allclose(self.robot.gravity_vector, [0.0, 0.0, -g], atol=1e-9):
            raise PlanningError(
                "gravity",
                f"{g} m/s^2 differs from the robot's {self.robot.gravity_vector.tolist()}",
            )
        if float(self.V_release[2]) <= 0.0:
            raise PlanningError(
                "V_release", "the release velocity along the dough's normal must be > 0"
            )
