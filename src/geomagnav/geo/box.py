"""Latitude/longitude boxes: training regions, excluded areas, the RL environment's ocean boxes."""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from geomagnav.core.config import StrictModel

__all__ = ["Box", "in_box"]


def in_box(lat, lon, lat_min: float, lat_max: float, lon_min: float, lon_max: float, interior: bool = False):
    """Whether (lat, lon) degrees lie in the box, its edges included (with ``interior``, not on
    them); the box runs east from ``lon_min`` to ``lon_max``, longitudes compared modulo 360.
    Scalars give a bool, arrays a boolean array."""
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    east = (lon - lon_min) % 360.0
    width = lon_max - lon_min
    if interior:
        inside = (lat > lat_min) & (lat < lat_max) & (east > 0.0) & (east < width)
    else:
        inside = (lat >= lat_min) & (lat <= lat_max) & (east <= width)
    return bool(inside) if inside.ndim == 0 else inside


class Box(StrictModel):
    """A latitude/longitude box, degrees."""

    lat_min: float = Field(ge=-90, le=90)
    lat_max: float = Field(ge=-90, le=90)
    lon_min: float = Field(ge=-180, le=360)
    lon_max: float = Field(ge=-180, le=360)

    @model_validator(mode="after")
    def _ordered(self):
        if not (self.lat_min < self.lat_max and self.lon_min < self.lon_max):
            raise ValueError("box needs lat_min < lat_max and lon_min < lon_max")
        return self

    def contains(self, lat, lon, interior: bool = False):
        """`in_box` for this box."""
        return in_box(lat, lon, self.lat_min, self.lat_max, self.lon_min, self.lon_max, interior)
