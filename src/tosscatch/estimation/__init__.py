"""Flight estimation of the dough from noisy pose measurements (Satici Sec. V assumes one).

:class:`FlightEstimator` is an error-state EKF on SO(3) x R^9 built on the flight models of
:mod:`tosscatch.bodies` (closed form in a vacuum; in air the aerodynamic force of
:mod:`tosscatch.bodies.aero` with its drag and lift coefficients estimated, R^12);
:meth:`FlightEstimator.start` starts the track from a known state (the release),
:meth:`FlightEstimator.update` fuses a camera frame (position and orientation gated
separately) and returns an :class:`UpdateResult`, :meth:`FlightEstimator.predict` returns a
:class:`PosePrediction` with covariances, and :class:`CovarianceForecast` the covariance the
camera frames still to come will leave (computed as far as asked).
"""

from tosscatch.estimation.flight_estimator import (
    CovarianceForecast,
    FlightEstimator,
    PosePrediction,
    UpdateResult,
)

__all__ = ["CovarianceForecast", "FlightEstimator", "PosePrediction", "UpdateResult"]
