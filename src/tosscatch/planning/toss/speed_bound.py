r"""The least speed-limit usage a release twist needs at a given arm pose (a kinematic bound).

Whatever the toss's durations, at the release the joints must produce the dough's twist:
``J_body(q) qdot = Ad_{g_to} V_so`` (the tool's body twist). The least peak usage

    s*(q) = min_qdot max_i |qdot_i| / qdot_max,i   subject to   J_body(q) qdot = Ad_{g_to} V_so

is a linear programme (variables ``qdot`` and ``s``, minimise ``s`` subject to
``|qdot_i| <= s qdot_max,i``), solved by SciPy's HiGHS. ``s* > 1`` at a pose means no toss
releasing at that pose reaches the twist within the speed limits; it is a bound at that pose
only (another release pose may need less), and it costs one small LP, so a run can evaluate
it every time.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from tosscatch._validate import Array
from tosscatch.lie import adjoint
from tosscatch.robots import Robot

__all__ = ["release_speed_usage"]


def release_speed_usage(robot: Robot, q: Array, g_to: Array, V_so: Array) -> float:
    """``s*(q)`` of the module docstring [-] (inf when the twist is out of the Jacobian's range).

    Args:
        robot: the arm (its velocity limits; an unlimited joint gets a 1e3 rad/s weight).
        q: the release pose (n,) [rad]. g_to: the dough's pose in the tool frame (4, 4).
        V_so: the dough's body twist at the release ``[v; w]`` (6,) [m/s, rad/s].
    """
    n = robot.n
    vmax = np.asarray(robot.velocity_limits, dtype=float)
    vmax = np.where(np.isfinite(vmax), vmax, 1e3)
    J = robot.body_jacobian(np.asarray(q, dtype=float))
    V_t = adjoint(np.asarray(g_to, dtype=float)) @ np.asarray(V_so, dtype=float)
    c = np.zeros(n + 1)
    c[-1] = 1.0
    eye = np.eye(n)
    A_ub = np.block([[eye, -vmax[:, None]], [-eye, -vmax[:, None]]])
    A_eq = np.hstack((J, np.zeros((6, 1))))
    bounds = [(None, None)] * n + [(0.0, None)]
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(2 * n), A_eq=A_eq, b_eq=V_t, bounds=bounds,
                  method="highs")  # fmt: skip
    return float(res.x[-1]) if res.status == 0 else float("inf")
