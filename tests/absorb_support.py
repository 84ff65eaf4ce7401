"""A matched contact at the home pose for the absorb's tests: the default configuration's
arm, dough and grasp, joint rates for a given tool twist weighted by the speed limits (the
wrist roll carries the spin, as a catch hands it over) and the grasped system's state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tosscatch.bodies import Dough
from tosscatch.grasp import Grasp, GraspedSystem
from tosscatch.planning.toss.joint_motion import weighted_rates
from tosscatch.robots import Robot, rodyman_right_arm
from tosscatch.scenarios.pizza import PizzaConfig, make_dough
from tosscatch.scenarios.pizza.config import DEFAULT_Q0
from tosscatch.scenarios.pizza.toss import make_toss_grasp


@dataclass(frozen=True)
class HomeContact:
    cfg: PizzaConfig
    robot: Robot
    dough: Dough
    grasp: Grasp
    q: np.ndarray  # (n,) [rad]
    qd: np.ndarray  # (n,) [rad/s]
    g_so: np.ndarray  # the dough's pose (4, 4)
    V_so: np.ndarray  # its body twist (6,) [m/s, rad/s]


def home_contact(twist_tool: np.ndarray) -> HomeContact:
    """The contact with the tool's body twist ``twist_tool`` at the home pose."""
    cfg = PizzaConfig()
    robot = rodyman_right_arm(gravity=cfg.gravity)
    dough = make_dough(cfg.dough)
    grasp = make_toss_grasp(cfg, dough)
    q = np.array(DEFAULT_Q0)
    qd, _, _ = weighted_rates(
        robot.body_jacobian(q), np.asarray(robot.velocity_limits) ** 2, twist_tool
    )
    st = GraspedSystem(robot, dough, grasp, cfg.gravity).initial_state(q, qd, t=0.0)
    return HomeContact(cfg, robot, dough, grasp, q, qd, st.g_so, st.V_so)
