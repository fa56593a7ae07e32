"""Main-field models B_m of eq 1-2: WMM2020 (the paper's), WMM2025, IGRF-14 and WMMHR2025.

WMMHR2025 (NOAA's high-resolution WMM) runs to degree 133: degrees 1-15 are the core field
with its secular variation, 16-133 the static crustal field (`geomagnav.field.anomalies`
offers that band alone as an anomaly, ``type = "crust"``).

Units: latitude, longitude in degrees (geodetic, WGS84), altitude in metres above the
WGS84 ellipsoid, time in decimal years; returned Bx, By, Bz in nT (north, east, down).
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from geomagnav.core.errors import InputError, ModelFileError
from geomagnav.core.validators import (as_float_array, first_bad, is_scalar, valid_scalar_position,
                                       validate_position)
from geomagnav.field.elements import FieldElements, elements_from_xyz

BLACKOUT_H_NT = 2000.0  # NOAA WMM blackout zone: H < 2000 nT
CAUTION_H_NT = 6000.0  # NOAA WMM caution zone: 2000 <= H < 6000 nT


class BlackoutWarning(UserWarning):
    """H < 2000 nT: declination is unreliable (NOAA WMM blackout zone)."""


class CautionWarning(UserWarning):
    """2000 <= H < 6000 nT: declination accuracy degraded (NOAA WMM caution zone)."""


def horizontal_intensity_warning(H: Any) -> str | None:
    """Return "blackout", "caution" or None for the smallest H (nT) given."""
    if isinstance(H, float):
        h_min = H
    else:
        h = np.asarray(H)
        if h.size == 0:
            return None
        h_min = float(h.min())
    if h_min < BLACKOUT_H_NT:
        return "blackout"
    if h_min < CAUTION_H_NT:
        return "caution"
    return None


_ZONE_WARNINGS = {
    "blackout": (BlackoutWarning, BLACKOUT_H_NT, "blackout zone near a magnetic pole, "
                 "declination is unreliable"),
    "caution": (CautionWarning, CAUTION_H_NT, "caution zone near a magnetic pole, "
                "declination accuracy is degraded"),
}


def warn_horizontal_intensity(H: Any) -> None:
    """Emit BlackoutWarning / CautionWarning when any H is in NOAA's zones."""
    level = horizontal_intensity_warning(H)
    if level is not None:
        category, limit, text = _ZONE_WARNINGS[level]
        h_min = float(np.min(H))
        warnings.warn(f"H = {h_min:.0f} nT < {limit:.0f} nT: {text}", category, stacklevel=3)


@contextmanager
def zone_warnings_silenced() -> Iterator[None]:
    """Silence BlackoutWarning and CautionWarning inside the block: for field readings that are
    not a user's mission (survey and calibration legs, diagnoses) or whose zones the caller
    reports once itself."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BlackoutWarning)
        warnings.simplefilter("ignore", CautionWarning)
        yield


def _flat(a: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """1-D view for the kernel: length 1 for a single value, else the broadcast points."""
    if a.size == 1:
        return a.reshape(1)
    if a.shape == shape:
        return a.reshape(-1)
    return np.broadcast_to(a, shape).reshape(-1)


class MainFieldModel(ABC):
    """A main-field model: (lat, lon, alt_m, year) -> (Bx, By, Bz) in nT, geodetic NED.

    Inputs broadcast together; scalars give python floats. Years outside
    ``[valid_from, valid_to)`` raise InputError unless ``allow_outside_validity``.
    """

    name: str
    epoch: float
    valid_from: float
    valid_to: float
    nmax: int
    allow_outside_validity: bool = False

    def _year_ok(self, year: float) -> bool:
        """True when a scalar year needs no further checks (fast single-point path)."""
        return math.isfinite(year) and (
            self.allow_outside_validity or self.valid_from <= year < self.valid_to
        )

    def validate_year(self, year: Any) -> np.ndarray:
        """Return year as a float array; raise InputError when outside the validity."""
        y = as_float_array("year", year)
        if not self.allow_outside_validity:
            bad = (y < self.valid_from) | (y >= self.valid_to)
            if np.any(bad):
                raise InputError(
                    f"year {first_bad(y, bad)} is outside {self.name}'s validity "
                    f"[{self.valid_from}, {self.valid_to}) (allow it explicitly to extrapolate)"
                )
        return y

    @abstractmethod
    def xyz(self, lat: Any, lon: Any, alt_m: Any, year: Any) -> tuple[Any, Any, Any]:
        """(Bx, By, Bz) in nT at geodetic (lat, lon) degrees, alt_m metres, decimal year."""

    def __call__(self, lat: Any, lon: Any, alt_m: Any, year: Any) -> FieldElements:
        """The seven elements of eq 2; warns (Blackout/CautionWarning) where H is small."""
        elements = elements_from_xyz(*self.xyz(lat, lon, alt_m, year))
        warn_horizontal_intensity(elements.H)
        return elements

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, valid [{self.valid_from}, {self.valid_to}))"


@dataclass(frozen=True)
class CoefficientSet:
    """Gauss coefficients of one model epoch: g, h (nT) and their SV dg, dh (nT/yr)."""

    epoch: float
    nmax: int
    g: np.ndarray
    h: np.ndarray
    dg: np.ndarray
    dh: np.ndarray


def _is_int(token: str) -> bool:
    return token.lstrip("-").isdigit()


def read_cof(path: str | Path) -> tuple[CoefficientSet, ...]:
    """Parse a NOAA .COF file: WMM (one epoch) or geomaglib's IGRF (one block per epoch).

    A header line gives the epoch (WMM: first token; IGRF: second token), data lines are
    ``n m g h dg dh [label index]``, a line of 9s ends a WMM file.
    """
    from geomagnav.field._sh import coef_index, n_coefs

    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise ModelFileError(f"cannot read coefficient file {path}: {exc.strerror}") from None
    blocks: list[tuple[float, list[tuple[int, int, float, float, float, float]]]] = []
    for lineno, line in enumerate(lines, 1):
        tok = line.split()
        if not tok:
            continue
        if tok[0].startswith("9999"):
            break
        try:
            if len(tok) >= 6 and _is_int(tok[0]) and _is_int(tok[1]):
                if not blocks:
                    raise ValueError("data before an epoch header")
                blocks[-1][1].append((int(tok[0]), int(tok[1]), *map(float, tok[2:6])))
            else:
                blocks.append((float(tok[0] if not tok[0][0].isalpha() else tok[1]), []))
        except (ValueError, IndexError) as exc:
            raise ModelFileError(f"{path.name} line {lineno}: malformed ({exc})") from None
    if not blocks or not all(rows for _, rows in blocks):
        raise ModelFileError(f"{path.name}: no coefficients found")
    sets = []
    for epoch, rows in blocks:
        nmax = max(r[0] for r in rows)
        arrays = np.zeros((4, n_coefs(nmax)))
        for n, m, *vals in rows:
            if not 0 <= m <= n:
                raise ModelFileError(f"{path.name}: bad degree/order n={n} m={m}")
            arrays[:, coef_index(n, m)] = vals
        sets.append(CoefficientSet(epoch, nmax, *arrays))
    return tuple(sets)


class SphericalHarmonicModel(MainFieldModel):
    """A Gauss-coefficient model evaluated by the numba kernel in ``field._sh``.

    One epoch (WMM): g(t) = g(t0) + (t − t0)·ġ. Several epochs (IGRF): linear between
    consecutive epochs, and the last epoch's secular variation after it, as IGRF does.
    """

    def __init__(
        self,
        name: str,
        coefficients: tuple[CoefficientSet, ...],
        valid_to: float,
        allow_outside_validity: bool = False,
    ) -> None:
        from geomagnav.field._sh import n_coefs, recursion_tables

        if not coefficients:
            raise ModelFileError(f"{name}: no coefficient epochs")
        coefficients = tuple(sorted(coefficients, key=lambda c: c.epoch))
        self.name = name
        self.epoch = coefficients[-1].epoch
        self.valid_from = coefficients[0].epoch
        self.valid_to = float(valid_to)
        self.nmax = max(c.nmax for c in coefficients)
        self.allow_outside_validity = allow_outside_validity
        size = n_coefs(self.nmax)
        k_seg = len(coefficients)
        self._epochs = np.array([c.epoch for c in coefficients])
        tabs = np.zeros((4, k_seg, size))
        nmax_seg = np.zeros(k_seg, dtype=np.int64)
        for k, c in enumerate(coefficients):
            tabs[0, k, : c.g.size] = c.g
            tabs[1, k, : c.h.size] = c.h
            if k + 1 < k_seg:  # interpolation slope to the next epoch
                nxt = coefficients[k + 1]
                span = nxt.epoch - c.epoch
                tabs[2, k, : nxt.g.size] = nxt.g
                tabs[3, k, : nxt.h.size] = nxt.h
                tabs[2:, k] = (tabs[2:, k] - tabs[:2, k]) / span
                nmax_seg[k] = max(c.nmax, nxt.nmax)
            else:
                tabs[2, k, : c.dg.size] = c.dg
                tabs[3, k, : c.dh.size] = c.dh
                nmax_seg[k] = c.nmax
        self._g, self._h, self._dg, self._dh = (np.ascontiguousarray(t) for t in tabs)
        self._nmax_seg = nmax_seg
        self._tables = recursion_tables(self.nmax)

    @classmethod
    def from_cof(
        cls, name: str, path: str | Path, valid_to: float, allow_outside_validity: bool = False
    ) -> "SphericalHarmonicModel":
        """Load a model from a NOAA .COF coefficient file."""
        return cls(name, read_cof(path), valid_to, allow_outside_validity)

    def coefficients_at(self, year: float) -> tuple[np.ndarray, np.ndarray]:
        """Time-adjusted (g, h) in the flat (n, m) layout at a decimal year."""
        k = max(int(np.searchsorted(self._epochs, year, side="right")) - 1, 0)
        dt = year - self._epochs[k]
        return self._g[k] + dt * self._dg[k], self._h[k] + dt * self._dh[k]

    def xyz(self, lat: Any, lon: Any, alt_m: Any, year: Any) -> tuple[Any, Any, Any]:
        from geomagnav.field._sh import synth_xyz

        if (
            is_scalar(lat) and is_scalar(lon) and is_scalar(alt_m) and is_scalar(year)
            and valid_scalar_position(lat, lon, alt_m) and self._year_ok(year)
        ):
            out = np.empty((1, 3))
            synth_xyz(
                np.array((lat,), dtype=float), np.array((lon,), dtype=float),
                np.array((alt_m * 1e-3,), dtype=float), np.array((year,), dtype=float),
                self._epochs, self._g, self._h, self._dg, self._dh, self._nmax_seg,
                *self._tables, out,
            )
            return float(out[0, 0]), float(out[0, 1]), float(out[0, 2])
        lat_a, lon_a, alt_a = validate_position(lat, lon, alt_m)
        year_a = self.validate_year(year)
        try:
            shape = np.broadcast_shapes(lat_a.shape, lon_a.shape, alt_a.shape, year_a.shape)
        except ValueError:
            raise InputError(
                f"lat, lon, alt, year shapes {lat_a.shape}, {lon_a.shape}, {alt_a.shape}, "
                f"{year_a.shape} do not broadcast"
            ) from None
        n_pts = int(np.prod(shape))
        out = np.empty((n_pts, 3))
        synth_xyz(
            _flat(lat_a, shape), _flat(lon_a, shape), _flat(alt_a * 1e-3, shape),
            _flat(year_a, shape), self._epochs, self._g, self._h, self._dg, self._dh,
            self._nmax_seg, *self._tables, out,
        )
        if not shape:
            return float(out[0, 0]), float(out[0, 1]), float(out[0, 2])
        return tuple(out[:, j].reshape(shape) for j in range(3))  # type: ignore[return-value]


DATA = resources.files("geomagnav.field") / "data"

# name -> (coefficient file in field/data, end of validity)
_REGISTRY: dict[str, tuple[str, float]] = {
    "wmm2020": ("WMM2020.COF", 2025.0),
    "wmm2025": ("WMM2025.COF", 2030.0),
    "igrf14": ("IGRF14.COF", 2030.0),
    "wmmhr2025": ("WMMHR2025.COF", 2030.0),
}


def available_models() -> tuple[str, ...]:
    """Names accepted by get_model."""
    return tuple(_REGISTRY)


@lru_cache(maxsize=None)
def _load(name: str, allow_outside_validity: bool) -> SphericalHarmonicModel:
    filename, valid_to = _REGISTRY[name]
    with resources.as_file(DATA / filename) as path:
        return SphericalHarmonicModel.from_cof(name, path, valid_to, allow_outside_validity)


def get_model(name: str, allow_outside_validity: bool = False) -> MainFieldModel:
    """The named main-field model (cached): "wmm2020", "wmm2025", "igrf14" or "wmmhr2025"."""
    key = str(name).strip().lower()
    if key not in _REGISTRY:
        raise InputError(f"unknown field model {name!r}; known: {', '.join(available_models())}")
    return _load(key, bool(allow_outside_validity))
