"""03 — Estimating the dough's flight in air from a noisy camera and predicting the catch pose.

The dough flies in air (drag, lift and moment of a thin spinning disc,
:mod:`tosscatch.bodies.aero`); its true face-on drag coefficient is 15 % above the model's.
A simulated camera sees it at 100 Hz with 2 mm and 1 degree noise, drops 20 % of the frames
and, at three frames, sends a gross outlier (30 cm or 30 degrees off). The error-state EKF
starts from the release state the arm knows (with its uncertainty), estimates the drag and
lift coefficients, rejects the outliers (position and orientation gated separately), and its
prediction of the catch position sharpens as frames accumulate, its 1-sigma telling the size
of its error.

    python examples/03_flight_estimation.py
"""

import numpy as np

from tosscatch import lie
from tosscatch.bodies import (
    DiscAerodynamics,
    Dough,
    DoughState,
    aero_wrench,
    desired_release_twist,
    simulate_flight,
)
from tosscatch.estimation import FlightEstimator

rng = np.random.default_rng(3)
V_d = desired_release_twist(h_d=0.5, n_d=5)
dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
release = DoughState(
    p=[0.3, -0.25, 1.6], v=[0.1, -0.1, V_d[2]], R=np.eye(3), omega=[0.75, -0.5, V_d[5]]
)
model = DiscAerodynamics()  # the estimator's model: the literature's coefficients
true_air = DiscAerodynamics(c_d90=1.15 * model.c_d90)
t_catch = 0.55  # [s] after the release
truth = simulate_flight(dough, release, t_catch, 0.01, wrench=aero_wrench(true_air, dough.shape))

# what the arm knows at the release: std of [p; v; theta; omega] [m, m/s, rad, rad/s]
start_std = np.array([1e-3] * 3 + [0.02] * 3 + [np.radians(0.5)] * 3 + [0.5] * 3)
estimator = FlightEstimator(dough, sigma_p=0.002, sigma_theta=np.radians(1.0), aero=model)
estimator.start(release, np.diag(start_std**2))
OUTLIER_FRAMES = {7: "position", 14: "orientation", 22: "position"}  # injected gross errors
injected = 0
print(" t [s]  fused  rejected  catch-position error [mm]  predicted 1-sigma [mm]  C_D90")
for k in range(31):
    if rng.random() < 0.2:
        continue  # dropped frame
    true = truth.state(k)
    p_meas = true.p + rng.normal(scale=0.002, size=3)
    R_meas = true.R @ lie.exp_so3(rng.normal(scale=np.radians(1.0), size=3))
    if OUTLIER_FRAMES.get(k) == "position":
        p_meas = p_meas + 0.3 * rng.normal(size=3) / np.sqrt(3.0)
        injected += 1
    elif OUTLIER_FRAMES.get(k) == "orientation":
        R_meas = R_meas @ lie.exp_so3([0.0, np.radians(30.0), 0.0])
        injected += 1
    estimator.update(true.t, p_meas, R_meas)
    if k % 5 == 0:
        pred = estimator.predict(release.t + t_catch)
        err = 1e3 * np.linalg.norm(pred.p - truth.final.p)
        sigma = 1e3 * np.sqrt(np.trace(pred.cov_p))
        coefficients = estimator.aero_coefficients
        c_d90 = coefficients[0][1] if coefficients is not None else float("nan")
        print(
            f" {true.t:4.2f}  {estimator.accepted_count:5d}  {estimator.rejected_count:8d}"
            f"  {err:25.2f}  {sigma:22.2f}  {c_d90:5.3f}"
        )
print(f"outliers injected {injected}, rejected by the gates {estimator.rejected_count}")
print(f"true C_D90 = {true_air.c_d90:.3f}, the model's {model.c_d90:.3f}")
