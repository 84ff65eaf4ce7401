"""A simulated camera that measures the dough's pose with Gaussian noise at a fixed rate.

Measurement model (per frame, independent): ``p_meas = p + n_p`` with
``n_p ~ N(0, sigma_p^2 I_3)`` [m] and ``R_meas = exp(hat(n_R)) R`` with
``n_R ~ N(0, sigma_R^2 I_3)`` [rad] (world-frame noise, the model the flight estimator
assumes; for isotropic noise it has the same law as a body-frame perturbation). Frames
are taken at ``t_first + k / rate`` for ``k = 0, 1, ...``. Randomness only through the
``numpy.random.Generator`` handed in, so a run is reproduced by its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, nonnegative, positive, rotation, vector
from tosscatch.errors import SimulationError


@dataclass(frozen=True)
class CameraMeasurement:
    """One camera frame.

    Attributes:
        t: frame time [s].
        p: measured dough position (3,) [m], world.
        R: measured dough orientation (3, 3), world.
    """

    t: float
    p: Array
    R: Array


class Camera:
    """A pose camera with a frame rate and isotropic position/orientation noise.

    Args:
        rate_hz: frame rate [Hz], > 0.
        sigma_p: position noise standard deviation per axis [m], >= 0.
        sigma_R: orientation noise standard deviation per axis [rad], >= 0.
        rng: the generator all noise is drawn from.
    """

    def __init__(
        self, rate_hz: float, sigma_p: float, sigma_R: float, rng: np.random.Generator
    ) -> None:
        self.rate_hz = positive(rate_hz, "rate_hz", SimulationError)
        self.sigma_p = nonnegative(sigma_p, "sigma_p", SimulationError)
        self.sigma_R = nonnegative(sigma_R, "sigma_R", SimulationError)
        if not isinstance(rng, np.random.Generator):
            raise SimulationError("rng", f"must be a numpy.random.Generator, got {type(rng)}")
        self._rng = rng

    @property
    def period(self) -> float:
        """Time between frames [s]."""
        return 1.0 / self.rate_hz

    def frame_times(self, t_first: float, t_last: float) -> Array:
        """Frame times ``t_first + k / rate`` not later than ``t_last`` [s]."""
        n = math.floor((t_last - t_first) * self.rate_hz + 1e-9) + 1
        return t_first + np.arange(max(n, 0)) / self.rate_hz

    def measure(self, t: float, p: Array, R: Array) -> CameraMeasurement:
        """A noisy measurement of the true pose ``(p, R)`` at time ``t``."""
        p = vector(p, 3, "p", SimulationError)
        R = rotation(R, "R", SimulationError)
        return self.measure_unchecked(t, p, R)

    def measure_unchecked(self, t: float, p: Array, R: Array) -> CameraMeasurement:
        """:meth:`measure` without input checks (for the simulation loop)."""
        n_p = self._rng.normal(0.0, self.sigma_p, 3) if self.sigma_p > 0 else np.zeros(3)
        n_R = self._rng.normal(0.0, self.sigma_R, 3) if self.sigma_R > 0 else np.zeros(3)
        R_meas = np.asarray(pin.exp3(n_R)) @ R
        return CameraMeasurement(float(t), p + n_p, R_meas)

    def noise(self, sigma: float) -> float:
        """One scalar Gaussian sample with standard deviation ``sigma`` (0 gives 0)."""
        return float(self._rng.normal(0.0, sigma)) if sigma > 0.0 else 0.0
