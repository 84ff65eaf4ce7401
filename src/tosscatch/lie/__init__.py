"""SO(3) and SE(3): hat/vee, exp/log, adjoints, brackets and Jacobians.

Twists are 6-vectors ordered ``[v; w]`` (linear first), as in Murray–Li–Sastry and
Pinocchio. Rotations are 3x3 matrices and rigid transforms 4x4 homogeneous matrices.

What is Pinocchio's and what is ours: ``exp_so3``/``log_so3``/``exp_se3``/``log_se3`` and
the SO(3) right Jacobians call Pinocchio (``exp3``, ``log3``, ``exp6``, ``log6``, ``Jexp3``,
``Jlog3``), whose small-angle and near-pi branches are tested. Hat/vee, the adjoints, the
bracket and the left Jacobians are a few lines of closed-form algebra written here, because
calling into Pinocchio for a 6x6 block matrix costs more than building it.
"""

from tosscatch.lie.se3 import (
    ad,
    adjoint,
    adjoint_inv,
    bracket,
    exp_se3,
    hat6,
    inverse_se3,
    log_se3,
    vee6,
)
from tosscatch.lie.so3 import (
    exp_so3,
    hat,
    left_jacobian_inv_so3,
    left_jacobian_so3,
    log_so3,
    right_jacobian_inv_so3,
    right_jacobian_so3,
    vee,
)

__all__ = [
    "ad",
    "adjoint",
    "adjoint_inv",
    "bracket",
    "exp_se3",
    "exp_so3",
    "hat",
    "hat6",
    "inverse_se3",
    "left_jacobian_inv_so3",
    "left_jacobian_so3",
    "log_se3",
    "log_so3",
    "right_jacobian_inv_so3",
    "right_jacobian_so3",
    "vee",
    "vee6",
]
