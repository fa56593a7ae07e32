"""UTM projection of a mission (zone fixed per mission), via pyproj.

Latitude and longitude are geodetic degrees on the chosen ellipsoid; easting and northing are
metres. The paper projects with MATLAB's ``projfwd`` on zone 53N of the International 1924
ellipsoid (``"intl"``, MATLAB's UTM default), which reproduces its L_o and L_d to the centimetre.
The coordinates are taken on the ellipsoid as given (no datum shift), as MATLAB does.
"""

from __future__ import annotations

import math

import numpy as np
import pyproj

from geomagnav.core.errors import InputError
from geomagnav.core.validators import (as_float_array, is_scalar, scalar_or_array, valid_scalar_position,
                                       validate_position)

__all__ = ["UTMProjection", "available_ellipsoids", "utm_zone"]


MAX_SCALE_ERROR = 0.01  # a zone is usable where transverse Mercator's scale factor k is within 1% of 1


def utm_zone(lon) -> int:
    """The standard UTM zone (1..60) of a longitude in degrees (any value; taken modulo 360)."""
    return int(((float(lon) + 180.0) % 360.0) // 6.0) + 1


def available_ellipsoids() -> tuple[str, ...]:
    """Names of the ellipsoids pyproj knows (``"intl"``, ``"WGS84"``, ``"GRS80"``, ...)."""
    return tuple(pyproj.get_ellps_map())


def _broadcast(names: str, *arrays: np.ndarray) -> list[np.ndarray]:
    try:
        return np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise InputError(f"{names} shapes {shapes} do not broadcast") from None


def _finite_result(what: str, *arrays: np.ndarray) -> None:
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise InputError(what)


class UTMProjection:
    """Universal Transverse Mercator projection on one zone.

    Parameters
    ----------
    zone : int
        UTM zone, 1..60 (the paper: 53).
    northern : bool
        Northern hemisphere (false northing 0 m) or southern (10 000 km).
    ellipsoid : str
        A pyproj ellipsoid name (``available_ellipsoids()``); the paper's is ``"intl"``.
    """

    def __init__(self, zone: int, northern: bool = True, ellipsoid: str = "intl"):
        if isinstance(zone, bool) or not isinstance(zone, (int, np.integer)) or not 1 <= zone <= 60:
            raise InputError(f"UTM zone must be an integer in 1..60, got {zone!r}")
        ellps_map = pyproj.get_ellps_map()
        if ellipsoid not in ellps_map:
            raise InputError(
                f"unknown ellipsoid {ellipsoid!r}; valid names include "
                f"intl, WGS84, GRS80, clrk66, krass, bessel (all: {len(ellps_map)} from pyproj)"
            )
        self.zone = int(zone)
        self.northern = bool(northern)
        self.ellipsoid = ellipsoid
        self.central_meridian = -183.0 + 6.0 * self.zone  # degrees east
        try:
            self._proj = pyproj.Proj(proj="utm", zone=self.zone, ellps=ellipsoid, south=not self.northern)
        except pyproj.exceptions.CRSError:
            raise InputError(f"ellipsoid {ellipsoid!r} cannot carry a UTM projection (a sphere has no "
                             f"eccentricity); use e.g. intl, WGS84 or GRS80") from None

    def __repr__(self) -> str:
        hemi = "N" if self.northern else "S"
        return f"UTMProjection(zone={self.zone}{hemi}, ellipsoid={self.ellipsoid!r})"

    def forward(self, lat, lon):
        """Geodetic (lat, lon) in degrees → (easting, northing) in metres.

        Raises `InputError` for non-finite input, latitude outside [-90, 90], longitude outside
        [-180, 360], or a point 90° or more from the zone's central meridian (where transverse
        Mercator is undefined).
        """
        if (is_scalar(lat) and is_scalar(lon) and valid_scalar_position(lat, lon, 0.0)
                and abs((lon - self.central_meridian + 180.0) % 360.0 - 180.0) < 90.0):
            easting, northing = self._proj(float(lon), float(lat))  # one point: pyproj's scalar path
            if math.isfinite(easting) and math.isfinite(northing):
                return float(easting), float(northing)
        lat_a, lon_a, _ = validate_position(lat, lon, 0.0)
        lat_a, lon_a = _broadcast("lat, lon", lat_a, lon_a)
        off = np.abs((lon_a - self.central_meridian + 180.0) % 360.0 - 180.0)
        if np.any(off >= 90.0):
            raise InputError(
                f"longitude {float(lon_a[off >= 90.0].flat[0]) if lon_a.ndim else float(lon_a)} "
                f"is 90° or more from zone {self.zone}'s central meridian "
                f"{self.central_meridian:g}°"
            )
        easting, northing = self._proj(lon_a, lat_a)
        # transverse Mercator diverges before 90° off the meridian near the equator
        _finite_result(
            f"a point is too far from zone {self.zone}'s central meridian "
            f"{self.central_meridian:g}° to project", easting, northing,
        )
        return scalar_or_array(easting), scalar_or_array(northing)

    def scale_error(self, lat, lon):
        """|k - 1|: the relative error of distances measured on this zone's grid at (lat, lon).

        k is transverse Mercator's point scale factor (0.9996 on the central meridian, growing
        about as (Δλ cos φ)² / 2 away from it). Where it exceeds `MAX_SCALE_ERROR` the zone is
        beyond its usable width.
        """
        lat_a, lon_a = _broadcast("lat, lon", *validate_position(lat, lon, 0.0)[:2])
        factors = self._proj.get_factors(lon_a, lat_a)
        return scalar_or_array(np.abs(np.asarray(factors.meridional_scale, dtype=float) - 1.0))

    def usable_width_note(self, lat, lon) -> str | None:
        """None when every point is within the zone's usable width, else a sentence naming the
        first point beyond it."""
        lat_a, lon_a = _broadcast("lat, lon", *validate_position(lat, lon, 0.0)[:2])
        error = np.atleast_1d(self.scale_error(lat_a, lon_a))
        beyond = np.flatnonzero(error > MAX_SCALE_ERROR)
        if beyond.size == 0:
            return None
        i = int(beyond[0])
        la, lo = float(np.atleast_1d(lat_a)[i]), float(np.atleast_1d(lon_a)[i])
        off = abs((lo - self.central_meridian + 180.0) % 360.0 - 180.0)
        return (f"{la:.2f}°, {lo:.2f}° is {off:.1f}° from zone {self.zone}'s central meridian "
                f"{self.central_meridian:g}°, where distances on its grid are {100 * error[i]:.3f}% off "
                f"(usable: within {100 * MAX_SCALE_ERROR:g}%)")

    def inverse(self, easting, northing):
        """(easting, northing) in metres → geodetic (lat, lon) in degrees."""
        if is_scalar(easting) and is_scalar(northing) and math.isfinite(easting) and math.isfinite(northing):
            lon, lat = self._proj(float(easting), float(northing), inverse=True)  # one point: pyproj's scalar path
            if math.isfinite(lat) and math.isfinite(lon):
                return float(lat), float(lon)
        e_a, n_a = _broadcast("easting, northing", as_float_array("easting", easting), as_float_array("northing", northing))
        lon, lat = self._proj(e_a, n_a, inverse=True)
        lat, lon = np.asarray(lat), np.asarray(lon)
        _finite_result("easting/northing outside the projection's domain", lat, lon)
        return scalar_or_array(lat), scalar_or_array(lon)
