"""01 — The RoDyMan right arm: product-of-exponentials kinematics and dynamics on Pinocchio.

Builds the 7-DoF S-R-S arm of Satici et al. Sec. VII, checks the body Jacobian against a
finite difference taken on SE(3), and prints the dynamic manipulability index.

    python examples/01_arm_kinematics_dynamics.py
"""

import numpy as np

from tosscatch import lie
from tosscatch.robots import (
    dynamic_manipulability,
    rodyman_home_configuration,
    rodyman_right_arm,
)

arm = rodyman_right_arm()
q = rodyman_home_configuration()
qdot = np.linspace(-1.0, 1.0, arm.n)  # [rad/s]

g_st = arm.fk(q)
print("assumed lengths [m]:", {k: arm.params[k] for k in ("l0y", "l0z", "l1", "l2", "l3")})
print("tool position at home [m]:", np.round(g_st[:3, 3], 4))

# V_st^b = J(q) qdot equals the body twist of the tool, log(g_st(q)^-1 g_st(q + h qdot)) / h.
h = 1e-7
V_fd = lie.log_se3(lie.inverse_se3(g_st) @ arm.fk(q + h * qdot)) / h
V_body = arm.body_jacobian(q) @ qdot
print("body twist [v; w]:", np.round(V_body, 6))
print("finite-difference error:", f"{np.max(np.abs(V_fd - V_body)):.2e}")

terms = arm.dynamics_terms(q, qdot)
print("mass matrix eigenvalues [kg m^2]:", np.round(np.linalg.eigvalsh(terms.M), 4))
print(
    "dynamic manipulability sqrt(det(J M^-1 (J M^-1)^T)):", f"{dynamic_manipulability(arm, q):.4g}"
)
