"""Flight estimation of the dough from noisy pose measurements (Satici Sec. V assumes one).

:class:`FlightEstimator` is an error-state EKF on SO(3) x R^9 built on the closed-form flight
model of :mod:`tosscatch.bodies`; :meth:`FlightEstimator.update` fuses a camera frame and
returns an :class:`UpdateResult`, :meth:`FlightEstimator.predict` returns a
:class:`PosePrediction` with covariances.
"""

from tosscatch.estimation.flight_estimator import FlightEstimator, PosePrediction, UpdateResult

__all__ = ["FlightEstimator", "PosePrediction", "UpdateResult"]
