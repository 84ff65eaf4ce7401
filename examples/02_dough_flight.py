"""02 — The dough in flight: Table I release twist, closed-form prediction, conservation.

The dough is a disc whose radius grows while it spins (the default shape law, an assumption).
The closed-form prediction agrees with a Lie-group integration of Satici eqs. (6)-(7), and the
spatial angular momentum R I(t) w is conserved although the inertia changes.

    python examples/02_dough_flight.py
"""

import numpy as np

from tosscatch.bodies import (
    Dough,
    DoughState,
    SpinStretchShape,
    desired_release_twist,
    predict,
    simulate_flight,
    time_of_flight,
)

V_d = desired_release_twist(h_d=0.5, n_d=5)  # body twist [v; w] at release
print("desired release twist:", np.round(V_d, 4), "(paper: 3.1321 m/s, 49.199 rad/s)")

dough = Dough(mass=0.4, shape=SpinStretchShape(r0=0.15, h0=0.01))
tilt = np.array(
    [[1.0, 0.0, 0.0], [0.0, np.cos(0.1), -np.sin(0.1)], [0.0, np.sin(0.1), np.cos(0.1)]]
)
state = DoughState(p=[0.3, -0.25, 1.6], v=[0.1, -0.1, V_d[2]], R=tilt, omega=[0.75, -0.5, V_d[5]])

t_flight = time_of_flight(V_d[2])
closed = predict(dough, state, t_flight)
sim = simulate_flight(dough, state, duration=t_flight, dt=1e-4)
print(
    f"time of flight {t_flight:.4f} s; closed form vs integrated: "
    f"position {np.linalg.norm(closed.p - sim.p[-1]):.1e} m, "
    f"rotation {np.linalg.norm(closed.R - sim.R[-1]):.1e}"
)

L0 = state.R @ dough.inertia(state.t) @ state.omega
L1 = closed.R @ dough.inertia(closed.t) @ closed.omega
print(
    f"radius {dough.shape.radius(0.0):.3f} -> {dough.shape.radius(closed.t):.3f} m; relative "
    f"change of the spatial angular momentum {np.linalg.norm(L1 - L0) / np.linalg.norm(L0):.1e}"
)
