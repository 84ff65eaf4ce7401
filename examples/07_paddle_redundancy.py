"""07 — Virtual nonprehensile joints: the paddle's redundancy resolved three ways.

Schill and Buss: a planar 2R arm with a paddle follows a 60 ms ballistic path. The contact
point may slide along the paddle, a virtual prismatic joint q3. S1 fixes q3 (non-redundant
inverse kinematics), S2 resolves the redundancy with the weighted pseudo-inverse eq. (5)-(6),
S3 adds the gradient-projection term eq. (7). Here with the paper's published weights c*
for the 5 cm paddle (case b), checked against the joint-range, velocity and torque limits.

    python examples/07_paddle_redundancy.py
"""

import numpy as np

from tosscatch.redundancy import RedundancyParameters, resolve
from tosscatch.scenarios.paddle import PaddleConfig, make_tasks

task = make_tasks(PaddleConfig())["b"]  # the 5 cm paddle
paper_c = {
    "S2": RedundancyParameters(0.041, (81.2, 65.7, 163.5)),
    "S3": RedundancyParameters(0.041, (93.0, 73.9, 160.4), k=0.085),
}
for method in ("S1", "S2", "S3"):
    traj = resolve(task, method, paper_c.get(method))
    print(f"{method}: {traj.status:16s} violated {list(traj.violated) or '-'}")
    print(
        f"    lowest joint velocities {np.round(traj.qdot[:, :2].min(axis=0), 2)} rad/s "
        f"(limit -6), peak |torque| {np.round(np.abs(traj.tau).max(axis=0), 1)} N m (limit 50)"
    )
    print(
        f"    q3 in [{100 * traj.q[:, 2].min():.2f}, {100 * traj.q[:, 2].max():.2f}] cm, "
        f"tracking error {traj.workspace_error_max:.1e} m"
    )
