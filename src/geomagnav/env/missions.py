"""Random missions for training: one leg between two points drawn in a region's boxes.

`RandomMissions` is the ``[missions]`` table of an environment (or a training config). Per episode
it draws, from the episode's own Generator: a box (probability proportional to its area in
degrees²), a start and a destination uniform in it ``leg_km`` apart (UTM straight line in the
zone of the leg's midpoint), redrawn while the main field's H along the route is under
``min_h_nt`` (NOAA's caution zone) or the objective of eq 8 is degenerate; and the sensor noise:
magnetometer σ ~ U(0, ``mag_noise_nt``) per axis, heading execution σ ~ U(0,
``heading_noise_deg``), speed error σ ~ U(0, ``speed_sigma``); and with probability
``anomaly_probability`` made-up anomalies near the route, drawn as the paper-region robustness
benchmark draws them (`geomagnav.experiments.robustness`): a peaks box (eq 41, probability 1/2,
1-3° a side, scale s·(1, 2/3, 1/3) nT, s ~ ±U(100, 600)) and 0-2 induced seamount dipoles (moment
log-uniform 5e11-2e13 A·m², sea floor 1-5 km, burial 0.5-3 km), each centred on a uniform point of
the route's middle 60% plus N(0, 0.3°) per axis. The main field, epoch, vehicle and the other
sensor settings are the base scenario's. The truth it draws stays in the environment.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydantic import Field, model_validator

from geomagnav.core.config import StrictModel
from geomagnav.core.errors import InputError
from geomagnav.field import GeomagneticField, anomalies_from_config
from geomagnav.geo.box import Box
from geomagnav.geo.utm import UTMProjection, utm_zone
from geomagnav.sim.mission import MissionSpec
from geomagnav.sim.routes import leg_lengths_km, min_horizontal_nt, route_anomalies, route_points
from geomagnav.sim.sensors import ExecutionErrors, Magnetometer

__all__ = ["RegionBox", "RandomMissions", "WORLD_BOXES", "PAPER_BOXES", "draw_mission"]

MAX_DRAWS = 1000


class RegionBox(Box):
    """A `Box` within UTM's latitudes, degrees (lon_min < lon_max, no wrap)."""

    lat_min: float = Field(ge=-80.0, le=84.0)
    lat_max: float = Field(ge=-80.0, le=84.0)


PAPER_BOXES = ({"lat_min": 20.0, "lat_max": 30.0, "lon_min": 130.0, "lon_max": 140.0},)
# open-ocean training boxes, one per basin: the paper's, North Atlantic, South Atlantic, Indian,
# North Pacific west and east, South Pacific. They lie inside or overlap the regions of
# `geomagnav bench robustness --regions world` (the paper's box is the same): the benchmark's
# missions are other draws (and carry anomalies, storms and other fields), not held-out regions.
WORLD_BOXES = (
    *PAPER_BOXES,
    {"lat_min": 30.0, "lat_max": 40.0, "lon_min": -55.0, "lon_max": -40.0},
    {"lat_min": -30.0, "lat_max": -20.0, "lon_min": -25.0, "lon_max": -10.0},
    {"lat_min": -20.0, "lat_max": -10.0, "lon_min": 70.0, "lon_max": 85.0},
    {"lat_min": 30.0, "lat_max": 40.0, "lon_min": 150.0, "lon_max": 165.0},
    {"lat_min": 15.0, "lat_max": 25.0, "lon_min": -140.0, "lon_max": -125.0},
    {"lat_min": -30.0, "lat_max": -20.0, "lon_min": -130.0, "lon_max": -115.0},
)


class RandomMissions(StrictModel):
    """``[missions]``: random one-leg missions (see the module docstring)."""

    enabled: bool = True
    boxes: list[RegionBox] = Field(default_factory=lambda: [RegionBox(**b) for b in WORLD_BOXES], min_length=1)
    leg_km: tuple[float, float] = (150.0, 500.0)
    min_h_nt: float = Field(6000.0, ge=0.0)
    mag_noise_nt: float = Field(5.0, ge=0.0)
    heading_noise_deg: float = Field(2.0, ge=0.0)
    speed_sigma: float = Field(0.03, ge=0.0)
    anomaly_probability: float = Field(0.0, ge=0.0, le=1.0)

    @model_validator(mode="after")
    def _legs(self):
        lo, hi = self.leg_km
        if not (0.0 < lo <= hi):
            raise ValueError("leg_km needs 0 < min <= max")
        return self


def _point_at(proj: UTMProjection, lat, lon, km, bearing_deg):
    e, n = proj.forward(lat, lon)
    b = math.radians(bearing_deg)
    return proj.inverse(e + 1000.0 * km * math.sin(b), n + 1000.0 * km * math.cos(b))


def draw_mission(base: MissionSpec, cfg: RandomMissions, rng: np.random.Generator) -> MissionSpec:
    """One random one-leg mission on ``base``'s field, epoch and vehicle (see the module docstring)."""
    boxes = cfg.boxes
    area = np.array([(b.lat_max - b.lat_min) * (b.lon_max - b.lon_min) for b in boxes])
    for _ in range(MAX_DRAWS):
        box = boxes[int(rng.choice(len(boxes), p=area / area.sum()))]
        lat0 = float(rng.uniform(box.lat_min, box.lat_max))
        lon0 = float(rng.uniform(box.lon_min, box.lon_max))
        km = float(rng.uniform(*cfg.leg_km))
        bearing = float(rng.uniform(0.0, 360.0))
        proj = UTMProjection(utm_zone(lon0), lat0 >= 0.0)
        lat1, lon1 = (float(v) for v in _point_at(proj, lat0, lon0, km, bearing))
        if not (box.lat_min <= lat1 <= box.lat_max and box.lon_min <= lon1 <= box.lon_max):
            continue
        mid_lon = 0.5 * (lon0 + lon1)
        proj = UTMProjection(utm_zone(mid_lon), 0.5 * (lat0 + lat1) >= 0.0)
        plan = [(lat0, lon0), (lat1, lon1)]
        lat, lon = route_points(proj, plan, 10.0)
        model = getattr(base.field, "model", base.field)
        if hasattr(model, "xyz") and min_horizontal_nt(model, lat, lon, base.epoch, -base.depth_m) < cfg.min_h_nt:
            continue
        mag = base.magnetometer
        field = base.field
        if cfg.anomaly_probability and rng.random() < cfg.anomaly_probability:
            extra = anomalies_from_config(route_anomalies(rng, plan[0], plan[1]))
            if extra:
                field = GeomagneticField(base.field.model, (*base.field.anomalies, *extra))
        spec = dataclasses.replace(
            base, field=field, projection=proj, start=plan[0], waypoints=(plan[1],), epsilon=(base.epsilon[0],),
            magnetometer=Magnetometer(tuple(float(rng.uniform(0.0, cfg.mag_noise_nt)) for _ in range(3)),
                                      mag.bias, mag.dropout_probability, mag.outlier_probability,
                                      mag.outlier_nt, mag.blackout),
            execution=ExecutionErrors(float(rng.uniform(0.0, cfg.heading_noise_deg)), base.execution.speed_bias,
                                      float(rng.uniform(0.0, cfg.speed_sigma))),
        )
        try:
            spec.leg_objective(plan[0], plan[1])
        except InputError:
            continue
        assert leg_lengths_km(proj, plan)[0] > 0.0
        return spec
    raise InputError(f"no random mission found in {MAX_DRAWS} draws; widen the boxes or leg_km")
