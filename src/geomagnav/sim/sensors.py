"""Sensor and environment error models: magnetometer, heading/speed execution, ocean current.

Every draw comes from a `numpy.random.Generator` the caller owns (the mission spawns one per
model from the run's seed). Units: nT for the magnetometer, degrees for heading, a fraction of the
commanded distance for the speed error, metres per second for the current, hours for time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from geomagnav.core.errors import InputError
from geomagnav.field.elements import FieldElements, elements_from_xyz
from geomagnav.geo.box import in_box

__all__ = ["BlackoutBox", "Magnetometer", "ExecutionErrors", "OceanCurrent"]


def _nonneg(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value >= 0.0):
        raise InputError(f"{name} must be finite and >= 0, got {value!r}")
    return value


def _probability(name: str, value: float) -> float:
    value = float(value)
    if not 0.0 <= value <= 1.0:
        raise InputError(f"{name} must be in [0, 1], got {value!r}")
    return value


@dataclass(frozen=True, slots=True)
class BlackoutBox:
    """A lat/lon box (degrees) where the magnetometer returns no reading (all NaN). Longitudes
    wrap: the box runs east from ``lon_min`` to ``lon_max``, so (170, 190) holds 175°E and 175°W."""

    lat_min: float
    lat_max: float
    lon_min: float
    lon_max: float

    def contains(self, lat: float, lon: float) -> bool:
        return in_box(lat, lon, self.lat_min, self.lat_max, self.lon_min, self.lon_max)


class Magnetometer:
    """Three-axis magnetometer: reading = B + bias + N(0, σ²) per component, NED, nT.

    D, I, F, H are derived from the noisy (Bx, By, Bz) by eq 2. With probability
    ``dropout_probability`` a reading is lost (all elements NaN); with ``outlier_probability``
    each component gets an extra N(0, outlier_nt²) spike. Inside a blackout box every reading
    is lost.
    """

    def __init__(
        self,
        noise_nt=(0.0, 0.0, 0.0),
        bias_nt=(0.0, 0.0, 0.0),
        dropout_probability: float = 0.0,
        outlier_probability: float = 0.0,
        outlier_nt: float = 0.0,
        blackout: tuple[BlackoutBox, ...] = (),
    ):
        noise = np.asarray(noise_nt, dtype=float)
        bias = np.asarray(bias_nt, dtype=float)
        if noise.shape != (3,) or bias.shape != (3,):
            raise InputError("magnetometer noise and bias need 3 values (Bx, By, Bz) in nT")
        if not (np.all(np.isfinite(noise)) and np.all(noise >= 0) and np.all(np.isfinite(bias))):
            raise InputError("magnetometer noise must be finite and >= 0, bias finite")
        self.noise = tuple(float(v) for v in noise)
        self.bias = tuple(float(v) for v in bias)
        self.dropout_probability = _probability("dropout probability", dropout_probability)
        self.outlier_probability = _probability("outlier probability", outlier_probability)
        self.outlier_nt = _nonneg("outlier size (nT)", outlier_nt)
        self.blackout = tuple(blackout)
        self._noisy = any(v > 0 for v in self.noise)

    def measure(self, true: FieldElements, lat: float, lon: float, rng: np.random.Generator):
        """One reading of the true field at (lat, lon), as `FieldElements` (scalars)."""
        if any(box.contains(lat, lon) for box in self.blackout):
            return elements_from_xyz(math.nan, math.nan, math.nan)
        if self.dropout_probability and rng.random() < self.dropout_probability:
            return elements_from_xyz(math.nan, math.nan, math.nan)
        bx = true.Bx + self.bias[0]
        by = true.By + self.bias[1]
        bz = true.Bz + self.bias[2]
        if self._noisy:
            e = rng.standard_normal(3)
            bx += self.noise[0] * e[0]
            by += self.noise[1] * e[1]
            bz += self.noise[2] * e[2]
        if self.outlier_probability and rng.random() < self.outlier_probability:
            e = rng.standard_normal(3) * self.outlier_nt
            bx, by, bz = bx + e[0], by + e[1], bz + e[2]
        return elements_from_xyz(bx, by, bz)


class ExecutionErrors:
    """How a commanded move is executed.

    executed heading = commanded + N(0, heading_noise_deg²)
    executed distance = commanded · (1 + speed_bias + N(0, speed_sigma²))   (fractions)
    """

    def __init__(self, heading_noise_deg: float = 0.0, speed_bias: float = 0.0, speed_sigma: float = 0.0):
        self.heading_noise_deg = _nonneg("heading noise (deg)", heading_noise_deg)
        self.speed_sigma = _nonneg("speed error sigma", speed_sigma)
        self.speed_bias = float(speed_bias)
        if not (math.isfinite(self.speed_bias) and self.speed_bias > -1.0):
            raise InputError(f"speed bias must be a fraction > -1, got {speed_bias!r}")

    def execute(self, heading_deg: float, distance_m: float, rng: np.random.Generator):
        """(executed heading in degrees [0, 360), executed distance in metres >= 0)."""
        heading = heading_deg
        if self.heading_noise_deg:
            heading += self.heading_noise_deg * rng.standard_normal()
        factor = 1.0 + self.speed_bias
        if self.speed_sigma:
            factor += self.speed_sigma * rng.standard_normal()
        return heading % 360.0, distance_m * max(factor, 0.0)


class OceanCurrent:
    """Ocean current pushing the truth away from dead reckoning.

    ``uniform``: a constant (north, east) velocity, m/s. ``gauss-markov``: the same mean plus a
    first-order Gauss-Markov perturbation per axis with standard deviation ``sigma_mps`` and
    correlation time ``correlation_h`` (exact discretisation over each step). ``none``: still water.
    """

    KINDS = ("none", "uniform", "gauss-markov")

    def __init__(
        self,
        kind: str = "none",
        north_mps: float = 0.0,
        east_mps: float = 0.0,
        sigma_mps: float = 0.0,
        correlation_h: float = 6.0,
    ):
        if kind not in self.KINDS:
            raise InputError(f"unknown current kind {kind!r}; choose one of {list(self.KINDS)}")
        self.kind = kind
        self.mean = (float(north_mps), float(east_mps)) if kind != "none" else (0.0, 0.0)
        self.sigma = _nonneg("current sigma (m/s)", sigma_mps) if kind == "gauss-markov" else 0.0
        self.correlation_h = float(correlation_h)
        if not self.correlation_h > 0.0:
            raise InputError(f"current correlation time must be > 0 h, got {correlation_h!r}")
        self.reset()

    def reset(self) -> None:
        """Start a new mission with a zero perturbation."""
        self._dev = [0.0, 0.0]

    def drift(self, dt_h: float, rng: np.random.Generator) -> tuple[float, float]:
        """Displacement (north, east) in metres over a step of dt_h hours."""
        if self.sigma:
            phi = math.exp(-dt_h / self.correlation_h)
            q = self.sigma * math.sqrt(1.0 - phi * phi)
            e = rng.standard_normal(2)
            self._dev = [phi * self._dev[0] + q * e[0], phi * self._dev[1] + q * e[1]]
        seconds = dt_h * 3600.0
        return (self.mean[0] + self._dev[0]) * seconds, (self.mean[1] + self._dev[1]) * seconds
