"""05 — The optimal catch: translation with free final time, rotation on SO(3), replanning.

Builds a catch problem from the dough just after the paper's toss (Satici Sec. VII), solves
it with :func:`tosscatch.planning.plan_catch`, samples the planned tool motion, and replans
5 ms later from the plan's own state, warm-started: the catch time must not move.

    python examples/05_catch_plan.py
"""

import numpy as np

from tosscatch.bodies import Dough, DoughState
from tosscatch.planning import CatchProblem, FlightPrediction, ToolState, Workspace, plan_catch

dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
released = DoughState(
    p=[0.324, -0.250, 1.643], v=[0.02, -0.02, 3.13], R=np.eye(3), omega=[0.75, -0.5, 49.2]
)
flight = FlightPrediction.from_dough(dough, released, gravity=9.81)
tool = ToolState(
    p=[0.324, -0.250, 1.618],
    v=[0.02, -0.02, 3.13],
    a=np.zeros(3),
    R=np.eye(3),
    omega=np.zeros(3),
    omega_dot=np.zeros(3),
)
problem = CatchProblem(
    tool=tool,
    flight=flight,
    alpha=0.01,
    beta=0.99,
    l_h=0.025,
    workspace=Workspace(center=[0.0, -0.30, 1.55], radius=0.56),
)

plan = plan_catch(problem)
print("status:", plan.status)
print(f"catch after {plan.t_f:.4f} s; admissible window {plan.translation.window}")
print(f"costs: translation {plan.cost_translation:.4g}, rotation {plan.cost_rotation:.4g}")
print(f"largest residual {max(plan.residuals.values()):.1e}")
for t in np.linspace(0.0, plan.t_f, 5):
    s = plan.sample(float(t))
    print(f"t = {t:.3f} s  p = {np.round(s.T_world_tool[:3, 3], 4)}  V = {np.round(s.V_body, 3)}")

# 5 ms later, from the plan's own state and the flight prediction at that time.
dt = 0.005
now = plan.sample(dt)
tool_now = ToolState.from_body_twist(now.T_world_tool, now.V_body, now.dV_body)
flight_now = FlightPrediction(
    flight.p(dt),
    flight.v(dt),
    flight.R(dt),
    flight.omega(dt),
    flight.gravity,
    flight.inertia_xy,
    flight.inertia_z,
)
again = plan.replan(flight_now, tool_now, elapsed=dt)
print(
    f"replanned: {again.status}, catch time moved by {again.t_f + dt - plan.t_f:.1e} s, "
    f"{again.iterations['rotation_newton']} Newton steps (first plan: "
    f"{plan.iterations['rotation_newton']})"
)
