"""03 — Estimating the dough's flight from a noisy camera and predicting the catch pose.

A simulated camera sees the dough at 100 Hz with 2 mm and 1 degree noise, drops 20 % of the
frames and sends a gross outlier in 5 %. The error-state EKF on SO(3) rejects the outliers and
its prediction of the pose at the catch time sharpens as frames accumulate.

    python examples/03_flight_estimation.py
"""

import numpy as np

from tosscatch import lie
from tosscatch.bodies import Dough, DoughState, desired_release_twist, predict
from tosscatch.estimation import FlightEstimator

rng = np.random.default_rng(7)
V_d = desired_release_twist(h_d=0.5, n_d=5)
dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
release = DoughState(
    p=[0.3, -0.25, 1.6], v=[0.1, -0.1, V_d[2]], R=np.eye(3), omega=[0.75, -0.5, V_d[5]]
)
t_catch = 0.6  # [s] after the release
truth_at_catch = predict(dough, release, t_catch)

estimator = FlightEstimator(dough, sigma_p=0.002, sigma_theta=np.radians(1.0))
print(" t [s]  frames  rejected  catch-position error [mm]  predicted 1-sigma [mm]")
for k, t in enumerate(np.arange(0.0, 0.31, 0.01)):
    if rng.random() < 0.2:
        continue  # dropped frame
    true = predict(dough, release, t)
    p_meas = true.p + rng.normal(scale=0.002, size=3)
    R_meas = true.R @ lie.exp_so3(rng.normal(scale=np.radians(1.0), size=3))
    if k > 0 and rng.random() < 0.05:
        p_meas = p_meas + rng.normal(scale=0.3, size=3)  # gross outlier
    estimator.update(release.t + t, p_meas, R_meas)
    if k % 5 == 0 and estimator.accepted_count >= 3:
        pred = estimator.predict(release.t + t_catch)
        err = 1e3 * np.linalg.norm(pred.p - truth_at_catch.p)
        sigma = 1e3 * np.sqrt(np.trace(pred.cov_p))
        print(
            f" {t:4.2f}  {estimator.accepted_count:6d}  {estimator.rejected_count:8d}"
            f"  {err:25.2f}  {sigma:22.2f}"
        )
