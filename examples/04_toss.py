"""04 — The toss: soft-finger grasp, combined arm+dough dynamics, exponential twist control.

Runs the toss phase of Satici Sec. VII with the paper's perturbed release twist and prints
the release twist, the constraint residual and the finger forces. With the default friction
coefficient the status is ``friction_exceeded``: spinning the dough up to 5 turns per flight
in about 0.08 s needs more friction than mu = 0.8 gives, and the result says so.

    python examples/04_toss.py
"""

import numpy as np

from tosscatch.scenarios import PizzaParams, run_toss

result = run_toss(PizzaParams())
toss = result.summary()
print("status:", result.status)
print("commanded twist:", np.round(toss["commanded_twist"], 4))
print("release twist:  ", np.round(toss["release_twist"], 4))
print(f"release after {toss['release_time']:.3f} s (paper: about 0.08 s)")
print(f"max constraint residual {toss['max_constraint_residual']:.1e}")
print(f"min normal force {toss['min_normal_force']:.2f} N, friction ok: {toss['friction_ok']}")
print("peak joint torques [N m]:", np.round(toss["peak_joint_torque"], 1))
