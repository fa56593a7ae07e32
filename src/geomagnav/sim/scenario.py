"""Scenario files: a mission, its field, vehicle, sensors and per-method settings, as TOML.

A scenario is a shipped name (``paper-clean``, ``paper-anomaly``, ``paper-multi``, and each with
``-crust``, the same mission over WMMHR2025's real crustal field: the files in
``geomagnav/scenarios/``) or the path of a user's own TOML file with the same schema. Unknown
keys are rejected; every error is one line naming the file, the key and the problem.
`mission_reference` is the reference of every key (``geomagnav schema``, docs/missions.md),
generated from the models below.
"""

from __future__ import annotations

import copy
import math
import tomllib
import warnings
from collections.abc import Sequence
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from geomagnav.core.config import (Row, StrictModel, model_reference, read_toml, validate_file_table,
                                   validation_message)
from geomagnav.core.errors import ConfigError, GeomagnavError
from geomagnav.field import GeomagneticField, anomalies_from_config, available_models, get_model, load_anomalies
from geomagnav.field.anomalies import ExternalDisturbance
from geomagnav.field.anomalies import MIN_BOX_DEG, AnomalyConfig, shipped_anomaly_files
from geomagnav.field.elements import ELEMENT_NAMES
from geomagnav.field.models import (BLACKOUT_H_NT, CAUTION_H_NT, BlackoutWarning, CautionWarning,
                                    horizontal_intensity_warning, zone_warnings_silenced)
from geomagnav.geo import UTMProjection
from geomagnav.geo.utm import utm_zone
from geomagnav.core.registry import available_navigators, get_navigator, navigator_class
from geomagnav.sim.routes import route_points
from geomagnav.sim import (
    BlackoutBox,
    ExecutionErrors,
    Magnetometer,
    MissionSpec,
    OceanCurrent,
    SpeedLaw,
)

__all__ = [
    "Scenario",
    "ScenarioFile",
    "load_scenario",
    "parse_scenario",
    "shipped_scenarios",
    "apply_overrides",
    "warn_zone",
    "mission_reference",
]

ZONES = {"blackout": (BlackoutWarning, BLACKOUT_H_NT, "declination is unreliable"),
         "caution": (CautionWarning, CAUTION_H_NT, "declination accuracy is degraded")}


def warn_zone(what: str, H, lat, lon) -> None:
    """One BlackoutWarning or CautionWarning naming ``what`` when any H (nT) is in NOAA's zones."""
    H, lat, lon = np.asarray(H, dtype=float), np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    finite = np.isfinite(H)
    H, lat, lon = H[finite], lat[finite], lon[finite]
    level = horizontal_intensity_warning(H)
    if level is None:
        return
    category, limit, effect = ZONES[level]
    i = int(np.argmin(H))
    inside = int(np.sum(H < limit))
    warnings.warn(f"{what}: {inside} of {H.size} points in NOAA's {level} zone (H < {limit:.0f} nT; "
                  f"lowest {H[i]:.0f} nT at {lat[i]:.2f}°, {lon[i]:.2f}°): {effect}", category,
                  stacklevel=2)


class _Strict(StrictModel):
    """A scenario table: unknown keys, NaN and ±inf are rejected (`geomagnav.core.config`)."""


class Point(_Strict):
    """A position: ``{ lat = ..., lon = ... }`` (deg)."""

    lat: float = Field(ge=-90.0, le=90.0, description="Latitude, deg north (geodetic).")
    lon: float = Field(ge=-180.0, le=360.0,
                       description="Longitude, deg east (-160 and 200 are the same meridian).")


class MissionConfig(_Strict):
    """``[mission]``: start, destinations and termination (eq 10)."""

    start: Point = Field(description="Start position, an inline table `{ lat = ..., lon = ... }` (deg).")
    waypoints: list[Point] = Field(
        min_length=1,
        description="Destinations, visited in order, as inline tables `[{ lat = ..., lon = ... }, ...]` "
                    "(deg): one leg per waypoint, from the previous point (the start for the first).")
    epoch: float = Field(
        2021.0,
        description="Decimal year at the start of the mission; the field is evaluated at epoch + the "
                    "elapsed mission time. Must lie in the main-field model's validity (wmm2020: "
                    "2020.0 to 2025.0).")
    depth_m: float = Field(  # the deepest ocean is about 10.9 km
        0.0, ge=0.0, le=11_000.0,
        description="Depth of the vehicle below sea level, m: the field is evaluated at altitude "
                    "-depth_m.")
    epsilon: float | list[float] = Field(
        0.02,
        description="Stopping threshold ε of eq 10 (dimensionless, in (0, 1): F is 1 at a leg's "
                    "start): a leg is reached at the first reading whose objective F (eq 8-9, "
                    "`[objective]`) is <= ε. One number for every leg, or an array with one value "
                    "per waypoint (leg), in order.")
    max_iterations: int = Field(  # a run always ends
        300, ge=1, le=100_000,
        description="Iteration (move) limit per leg, not per mission: a leg not reached after this "
                    "many moves ends with end_reason \"max_iterations\" and the mission goes on to the "
                    "next waypoint from where the vehicle is.")

    @model_validator(mode="after")
    def _eps(self):
        eps = self.epsilon if isinstance(self.epsilon, list) else [self.epsilon]
        if isinstance(self.epsilon, list) and len(eps) != len(self.waypoints):
            raise ValueError(f"epsilon lists {len(eps)} values for {len(self.waypoints)} waypoints")
        if any(not (math.isfinite(e) and 0 < e < 1) for e in eps):
            raise ValueError(f"epsilon must lie in (0, 1) (F is 1 at a leg's start), got {self.epsilon}")
        return self

    def epsilons(self) -> tuple[float, ...]:
        if isinstance(self.epsilon, list):
            return tuple(self.epsilon)
        return (float(self.epsilon),) * len(self.waypoints)


class FieldConfig(_Strict):
    """``[field]``: main-field model and an optional anomaly file (relative to the scenario)."""

    model: str = Field("wmm2020", description="Main-field model B_m of eq 1.")
    anomalies: str | None = Field(
        None,
        description="An anomaly TOML file of `[[anomaly]]` tables, added to this file's own: a path "
                    "(relative to the scenario file's directory) or the name of a shipped anomaly "
                    "file (see `[[anomaly]]`).")

    @field_validator("model")
    @classmethod
    def _model(cls, v):
        if v not in available_models():
            raise ValueError(f"unknown model {v!r}; available: {', '.join(available_models())}")
        return v


class ProjectionConfig(_Strict):
    """``[projection]``: the mission's UTM zone (paper: 53N, International 1924)."""

    zone: int | None = Field(
        None, ge=1, le=60,
        description="UTM zone in which the vehicle dead-reckons and distances are measured; unset = "
                    "the zone of the start point's longitude (the run notes it). The route must stay "
                    "within the zone's usable width. The paper's is 53 (132-138°E), which the shipped "
                    "scenarios give.")
    northern: bool = Field(True, description="Hemisphere of the zone: true = northern (false "
                                             "northing 0 m), false = southern (10 000 km).")
    ellipsoid: str = Field("intl", description="pyproj ellipsoid name (\"intl\", \"WGS84\", "
                                               "\"GRS80\", ...); \"intl\" (International 1924) is "
                                               "the paper's. Coordinates are taken on it as given "
                                               "(no datum shift).")


class ObjectiveConfig(_Strict):
    """``[objective]``: eq 8-9 measure and components."""

    measure: Literal["rms", "mse"] = Field(
        "rms",
        description="How the F_i of eq 8 combine into F: \"rms\" = sqrt(mean F_i) (matches the "
                    "paper's deviations), \"mse\" = mean F_i (eq 9 as printed).")
    components: list[str] = Field(
        ["Bx", "By", "Bz", "D", "I"],
        description="Distinct field elements of M in eq 8-9; each must differ between every leg's "
                    "origin and destination. The navigators are given them with the destination.")

    @field_validator("components")
    @classmethod
    def _components(cls, v):
        bad = [c for c in v if c not in ELEMENT_NAMES]
        if bad or not v or len(set(v)) != len(v):
            raise ValueError(f"components must be distinct names from {list(ELEMENT_NAMES)}, got {v}")
        return v


class DecayConfig(_Strict):
    """``[vehicle.decay]``: eq 36-38 (see `geomagnav.sim.vehicle.SpeedLaw`)."""

    kind: Literal["none", "step", "objective"] = Field(
        "step",
        description="\"step\": slow down inside a box around the destination (eq 36, with the "
                    "step-decay reading of eq 38); \"objective\": slow down where the measured F "
                    "<= objective_threshold (map-free); \"none\": always speed_kn.")
    box_deg: float = Field(
        0.5, gt=0.0,
        description="Half-width of the eq 36 box, deg: |lat - lat_d| <= box_deg and |lon - lon_d| "
                    "<= box_deg, tested on the dead-reckoned position (kind = \"step\").")
    rate: float = Field(
        0.9, gt=0.0, le=1.0,
        description="Decay factor d of eq 38: speed = speed_kn · rate^floor(j / interval), j = "
                    "iterations spent in the zone on this leg.")
    interval: int = Field(5, ge=1, description="Iterations in the zone per decay step (sd of eq 38).")
    min_speed_kn: float = Field(5.4, gt=0.0,
                                description="Floor of the decayed speed, kn (capped at speed_kn).")
    objective_threshold: float = Field(
        0.1, gt=0.0,
        description="F (eq 8-9, dimensionless) at or below which the speed decays (kind = "
                    "\"objective\").")


class VehicleConfig(_Strict):
    """``[vehicle]``: cruise speed V0 and the iteration length (5 km per 6-minute step)."""

    speed_kn: float = Field(27.0, gt=0.0, le=200.0,  # the fastest underwater craft: ~200 kn
                            description="Cruise speed V0, kn.")
    step_minutes: float = Field(
        6.0, gt=0.0, le=1440.0,
        description="Duration of one iteration (a move and a reading), minutes: a move covers "
                    "speed · step_minutes / 60 nautical miles (27 kn for 6 min: 5.0 km).")
    decay: DecayConfig = Field(DecayConfig(),
                               description="The near-destination speed law of eq 36-38.")


class BlackoutConfig(_Strict):
    """``[[sensors.blackout]]``: a lat/lon box (deg) where the magnetometer reads nothing."""

    lat_range: tuple[float, float] = Field(description="[min, max] latitude of the box, deg "
                                                       "(inclusive).")
    lon_range: tuple[float, float] = Field(
        description="[min, max] longitude of the box, deg (inclusive), east from min to max, so "
                    "a box across 180°E is written [170, 190].")

    @model_validator(mode="after")
    def _box(self):
        (la0, la1), (lo0, lo1) = self.lat_range, self.lon_range
        if not (-90.0 <= la0 < la1 <= 90.0 and -180.0 <= lo0 < lo1 <= 360.0):
            raise ValueError(f"blackout box needs -90 <= lat_range[0] < lat_range[1] <= 90 and "
                             f"-180 <= lon_range[0] < lon_range[1] <= 360, got {list(self.lat_range)}, "
                             f"{list(self.lon_range)}")
        return self


Triple = tuple[float, float, float]


class SensorsConfig(_Strict):
    """``[sensors]``: magnetometer and execution errors."""

    magnetometer_noise_nt: Triple = Field(
        (0.0, 0.0, 0.0),
        description="Standard deviation of the white noise on (Bx, By, Bz), nT per axis (NED); "
                    "one number applies to all three axes. D, I, F, H follow from the noisy vector "
                    "(eq 2).")
    magnetometer_bias_nt: Triple = Field(
        (0.0, 0.0, 0.0),
        description="Constant bias added to (Bx, By, Bz), nT per axis; one number applies to all "
                    "three axes.")
    dropout_probability: float = Field(
        0.0, ge=0.0, le=1.0,
        description="Probability that a reading is lost (every element NaN), per reading.")
    outlier_probability: float = Field(
        0.0, ge=0.0, le=1.0,
        description="Probability that a reading gets an outlier spike (outlier_nt), per reading.")
    outlier_nt: float = Field(
        0.0, ge=0.0,
        description="Standard deviation of an outlier spike, nT: N(0, outlier_nt²) added to each "
                    "of Bx, By, Bz.")
    heading_noise_deg: float = Field(
        0.0, ge=0.0,
        description="Standard deviation of the heading execution error, deg: the vehicle steers "
                    "the commanded heading + N(0, σ²); dead reckoning uses the commanded one.")
    speed_bias: float = Field(
        0.0, gt=-1.0,
        description="Fractional error of the distance actually covered: executed = commanded · "
                    "(1 + speed_bias + N(0, speed_sigma²)), e.g. -0.05 = 5 % short; dead reckoning "
                    "uses the commanded distance.")
    speed_sigma: float = Field(
        0.0, ge=0.0,
        description="Standard deviation of the fractional distance error (see speed_bias), e.g. "
                    "0.01 = 1 %.")
    blackout: list[BlackoutConfig] = Field(
        [], description="Boxes where the magnetometer returns no reading (every element NaN).")

    @field_validator("magnetometer_noise_nt", "magnetometer_bias_nt", mode="before")
    @classmethod
    def _per_axis(cls, v):
        """One number applies to all three axes (handy in sweeps)."""
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return (v, v, v)
        return tuple(v) if isinstance(v, list) else v

    @field_validator("magnetometer_noise_nt")
    @classmethod
    def _noise(cls, v):
        if any(x < 0 for x in v):
            raise ValueError("noise must be >= 0 nT")
        return v


class CurrentConfig(_Strict):
    """``[current]``: ocean current (m/s)."""

    kind: Literal["none", "uniform", "gauss-markov"] = Field(
        "none",
        description="\"none\": still water; \"uniform\": a constant velocity (north_mps, east_mps); "
                    "\"gauss-markov\": that mean plus a first-order Gauss-Markov perturbation per "
                    "axis. The current moves the true position, not the dead-reckoned one.")
    north_mps: float = Field(0.0, ge=-10.0, le=10.0,  # the fastest tidal races: ~5 m/s
                             description="Mean velocity towards north, m/s (not with kind = \"none\").")
    east_mps: float = Field(0.0, ge=-10.0, le=10.0,
                            description="Mean velocity towards east, m/s (not with kind = \"none\").")
    sigma_mps: float = Field(
        0.0, ge=0.0,
        description="Standard deviation of the perturbation per axis, m/s (kind = \"gauss-markov\").")
    correlation_h: float = Field(
        6.0, gt=0.0,
        description="Correlation time of the perturbation, hours (kind = \"gauss-markov\").")


class ScenarioFile(_Strict):
    """The whole scenario TOML."""

    name: str = Field(description="Name of the scenario, recorded with every result.")
    description: str = Field("", description="Free text: what the scenario is for.")
    seed: int = Field(0, ge=0, description="Run seed when none is given (`geomagnav run --seed`): "
                                           "seeds the magnetometer, execution, current and "
                                           "navigator random streams.")
    mission: MissionConfig = Field(description="Start, destinations and termination.")
    field: FieldConfig = Field(FieldConfig(), description="The main-field model and an anomaly file.")
    projection: ProjectionConfig = Field(ProjectionConfig(), description="The mission's UTM zone.")
    objective: ObjectiveConfig = Field(ObjectiveConfig(),
                                       description="The convergence objective F of eq 8-9.")
    vehicle: VehicleConfig = Field(VehicleConfig(), description="Speed and iteration length.")
    sensors: SensorsConfig = Field(SensorsConfig(),
                                   description="Magnetometer and execution errors.")
    current: CurrentConfig = Field(CurrentConfig(), description="Ocean current.")
    anomaly: list[dict[str, Any]] = Field(
        [], description="Anomalies added to the main field (B_e, B_d of eq 1), each with a `type`.")
    methods: dict[str, dict[str, Any]] = Field(
        {}, description="Per-navigator parameters: `[methods.<name>]` is used when navigator <name> "
                        "runs (`--method <name>`), checked against it when the file loads.")


STORM_ONSET_RANGE_YR = 1.0  # a storm's onset this far from the mission's epoch is surely a mistake


def _check_storm_onsets(anomalies, epoch: float) -> None:
    """A storm (B_d) whose decimal-year ``onset`` lies a year or more from the mission's epoch never
    meets it: most likely hours were meant (``onset_hours``)."""
    for i, a in enumerate(anomalies):
        if isinstance(a, ExternalDisturbance) and abs(a.config.onset - epoch) >= STORM_ONSET_RANGE_YR:
            raise ConfigError(f"anomaly[{i}].onset: {a.config.onset:g} is a decimal year, "
                              f"{abs(a.config.onset - epoch):.0f} years from the mission's epoch {epoch:g}, so the "
                              f"storm never meets the mission; for hours after the start give onset_hours")


def _zone_hint(lat, lon, projection: ProjectionConfig) -> str:
    """Which zone holds the whole route (the zone of its middle longitude), or that none does."""
    mid = math.degrees(math.atan2(np.mean(np.sin(np.radians(lon))), np.mean(np.cos(np.radians(lon)))))
    zone = utm_zone(mid)
    if UTMProjection(zone, projection.northern, projection.ellipsoid).usable_width_note(lat, lon) is None:
        return f"zone = {zone} holds the whole route"
    return "no single zone holds the whole route: split it into missions of shorter east-west extent"


def _keyed(key: str, check, *args):
    """``check(*args)``, with the config key put before the message of a GeomagnavError."""
    try:
        return check(*args)
    except GeomagnavError as err:
        raise ConfigError(f"{key}: {err}") from None


class Scenario:
    """A validated scenario: its configuration, source and the objects a mission needs."""

    def __init__(self, config: ScenarioFile, source: str, base_dir: Path | None, raw: dict[str, Any]):
        self.config = config
        self.source = source
        self.base_dir = base_dir
        self.raw = raw
        self.notes: list[str] = []  # what the run's output should tell the user (e.g. a default taken)
        c = config
        try:
            anomalies = anomalies_from_config(c.anomaly, c.mission.epoch) if c.anomaly else ()
            if c.field.anomalies:
                path = Path(c.field.anomalies)
                if not path.is_absolute() and base_dir is not None:
                    path = base_dir / path
                anomalies = (*anomalies, *_keyed("field.anomalies", load_anomalies, path, c.mission.epoch))
            model = get_model(c.field.model)
            _keyed("mission.epoch", model.validate_year, c.mission.epoch)
            _check_storm_onsets(anomalies, c.mission.epoch)
            self.field = GeomagneticField(model, anomalies)
            zone = c.projection.zone
            if zone is None:
                zone = utm_zone(c.mission.start.lon)
                self.notes.append(f"[projection] zone not given: zone {zone}, the start point's "
                                  f"({c.mission.start.lon:g}°E)")
            self.projection = UTMProjection(zone, c.projection.northern, c.projection.ellipsoid)
            d = c.vehicle.decay
            s = c.sensors
            self.spec = MissionSpec(
                field=self.field,
                projection=self.projection,
                start=(c.mission.start.lat, c.mission.start.lon),
                waypoints=tuple((w.lat, w.lon) for w in c.mission.waypoints),
                epoch=c.mission.epoch,
                depth_m=c.mission.depth_m,
                epsilon=c.mission.epsilons(),
                max_iterations=c.mission.max_iterations,
                components=tuple(c.objective.components),
                measure=c.objective.measure,
                step_minutes=c.vehicle.step_minutes,
                speed_law=SpeedLaw(c.vehicle.speed_kn, d.kind, d.box_deg, d.rate, d.interval,
                                   min(d.min_speed_kn, c.vehicle.speed_kn), d.objective_threshold),
                magnetometer=Magnetometer(
                    s.magnetometer_noise_nt, s.magnetometer_bias_nt, s.dropout_probability,
                    s.outlier_probability, s.outlier_nt,
                    tuple(BlackoutBox(*b.lat_range, *b.lon_range) for b in s.blackout),
                ),
                execution=ExecutionErrors(s.heading_noise_deg, s.speed_bias, s.speed_sigma),
                current=OceanCurrent(c.current.kind, c.current.north_mps, c.current.east_mps,
                                     c.current.sigma_mps, c.current.correlation_h),
            )
            with zone_warnings_silenced():  # the route's check below names the scenario
                self.spec.signature(*self.spec.start)
            self.route = route_points(self.projection, [self.spec.start, *self.spec.waypoints])
            self.route_h_nt()
            lat, lon = self.route
            note = self.projection.usable_width_note(lat, lon)
            if note is not None:
                raise ConfigError(f"projection.zone: the route leaves zone {zone}'s usable width: {note}; "
                                  + _zone_hint(lat, lon, c.projection))
        except ConfigError as err:
            raise ConfigError(f"{source}: {err}") from None
        except (GeomagnavError, ValueError) as err:
            raise ConfigError(f"{source}: {err}") from None

    @property
    def name(self) -> str:
        return self.config.name

    def route_h_nt(self) -> float:
        """The main field's smallest H (nT) along the planned route (``route``: (lat, lon) arrays
        of a point every 5 km along the legs, `route_points`) at the mission's epoch and depth;
        warns once, naming the scenario, inside NOAA's zones."""
        lat, lon = self.route
        bx, by, _ = self.field.model.xyz(lat, lon, -self.spec.depth_m, self.spec.epoch)
        H = np.hypot(bx, by)
        warn_zone(f"{self.source}: the planned route", H, lat, lon)
        return float(np.min(H))

    def method_params(self, method: str) -> dict[str, Any]:
        """The ``[methods.<method>]`` table (empty when absent). A relative path in a key that the
        navigator's ``Params`` marks as a path (``json_schema_extra={"path": True}``: the learned
        navigators' ``model``, the RL navigators' ``policy``) is resolved against the scenario
        file's directory, as ``[field] anomalies`` is."""
        params = dict(self.config.methods.get(method, {}))
        if self.base_dir is None or not params:
            return params
        fields = navigator_class(method).Params.model_fields
        for key, value in params.items():
            extra = fields[key].json_schema_extra if key in fields else None
            if isinstance(value, str) and isinstance(extra, dict) and extra.get("path") and not Path(value).is_absolute():
                params[key] = str(self.base_dir / value)
        return params

    def navigator(self, method: str, rng=None):
        """Build ``method`` with this scenario's settings for it."""
        return get_navigator(method, self.method_params(method), rng, where=self.source)


def _shipped_dir():
    return resources.files("geomagnav") / "scenarios"


def shipped_scenarios() -> tuple[str, ...]:
    """Names of the scenarios shipped with the package."""
    return tuple(sorted(p.name[:-5] for p in _shipped_dir().iterdir() if p.name.endswith(".toml")))


def apply_overrides(raw: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``raw`` with dotted keys set (``{"mission.epsilon": 0.05}``)."""
    out = copy.deepcopy(raw)
    for key, value in (overrides or {}).items():
        parts = str(key).split(".")
        node = out
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise ConfigError(f"override {key!r}: {p!r} is not a table")
            node = nxt
        node[parts[-1]] = value
    return out


def load_scenario(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Load and validate a shipped scenario (by name) or a scenario TOML file."""
    text_name = str(name_or_path)
    path = Path(text_name).expanduser()
    if path.suffix != ".toml" and not path.exists():
        if text_name not in shipped_scenarios():
            raise ConfigError(
                f"unknown scenario {text_name!r}: not a file; shipped: {', '.join(shipped_scenarios())}"
            )
        raw = tomllib.loads((_shipped_dir() / f"{text_name}.toml").read_text(encoding="utf-8"))
        return parse_scenario(raw, text_name, None, overrides)
    return parse_scenario(read_toml(path, "scenario"), str(path), path.resolve().parent, overrides)


def parse_scenario(raw: dict[str, Any], source: str = "scenario", base_dir: Path | None = None,
                   overrides: dict[str, Any] | None = None) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML); ``source`` names it in errors and
    relative anomaly paths resolve against ``base_dir``."""
    raw = apply_overrides(raw, overrides or {})
    try:
        config = validate_file_table(ScenarioFile, raw)
    except ValidationError as err:
        raise ConfigError(validation_message(err, source)) from None
    for method, table in config.methods.items():
        try:
            validate_file_table(navigator_class(method).Params, table)
        except ValidationError as err:
            raise ConfigError(validation_message(err, source, f"methods.{method}")) from None
        except ConfigError as err:
            raise ConfigError(f"{source}: methods: {err}") from None
    return Scenario(config, source, base_dir, raw)


# --- the mission-file reference (`geomagnav schema`, docs/missions.md) ------------------------

_MINIMAL = '''name = "my-mission"

[mission]
start = { lat = 22.6, lon = 132.9 }
waypoints = [{ lat = 20.8, lon = 136.0 }]
'''


def _validated_bounds() -> dict[str, str]:
    """Bounds that validators check (not field metadata), by dotted key, for the reference."""
    lat_box = f"-90 <= min, max <= 90, max - min >= {MIN_BOX_DEG:g}"
    lon_box = f"-180 <= min <= 360, {MIN_BOX_DEG:g} <= max - min <= 360"
    return {
        "mission.epsilon": "> 0, < 1; an array has one value per waypoint",
        "field.model": "one of " + ", ".join(f'"{m}"' for m in available_models()),
        "objective.components": ("at least 1, distinct, each one of "
                                 + ", ".join(f'"{c}"' for c in ELEMENT_NAMES)),
        "methods.broyden.components": ("at least 2, distinct, each one of "
                                       + ", ".join(f'"{c}"' for c in ELEMENT_NAMES)),
        "sensors.magnetometer_noise_nt": "each >= 0",
        "sensors.blackout[].lat_range": "-90 <= min < max <= 90",
        "sensors.blackout[].lon_range": "-180 <= min < max <= 360",
        "anomaly[].lat_range": lat_box,
        "anomaly[].lon_range": lon_box,
    }


# Types that a "before" validator widens: one number stands for all three axes.
_VALIDATED_TYPES = {"sensors.magnetometer_noise_nt": "float or array of 3 floats",
                    "sensors.magnetometer_bias_nt": "float or array of 3 floats"}


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _table(rows) -> list[str]:
    out = ["| key | type | default | bounds | meaning |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        default = r.default if r.default in ("required", "unset", "optional") else f"`{r.default}`"
        out.append(f"| `{r.key}` | {r.type} | {_cell(default)} | {_cell(r.bounds)} | "
                   f"{_cell(r.description)} |")
    return out


def _heading(section: str) -> str:
    return f"`[[{section[:-2]}]]`" if section.endswith("[]") else f"`[{section}]`"


def _summary(cls: type) -> str:
    """The first paragraph of a class docstring, on one line, in Markdown's backticks."""
    doc = (cls.__doc__ or "").strip().split("\n\n")[0]
    return " ".join(doc.split()).replace("``", "`")


def _validated(rows: list[Row]) -> list[Row]:
    """``rows`` with the types and bounds that validators give (`_VALIDATED_TYPES`,
    `_validated_bounds`) added to those of the fields' annotations and metadata."""
    bounds = _validated_bounds()
    rows = [replace(r, type=_VALIDATED_TYPES[r.key]) if r.key in _VALIDATED_TYPES else r
            for r in rows]
    return [replace(r, bounds=", ".join(b for b in (r.bounds, bounds[r.key]) if b))
            if r.key in bounds else r for r in rows]


def mission_reference(navigators: Sequence[str] | None = None) -> str:
    """The mission-file (scenario TOML) reference as Markdown: docs/missions.md.

    Generated from the models (`ScenarioFile` and its tables, the ``[[anomaly]]`` configs of
    `geomagnav.field.anomalies`, each navigator's ``Params``), so it cannot drift from them.
    ``navigators`` are the names of the ``[methods.<name>]`` sections (default: every registered
    navigator, `available_navigators`, sorted).
    """
    rows = _validated(model_reference(ScenarioFile))
    intro = {r.key: r.description for r in rows}
    names = sorted(available_navigators() if navigators is None else navigators)
    out = [
        "# Mission files",
        "",
        "<!-- Generated from the pydantic models by `geomagnav schema --out docs/missions.md`; "
        "do not edit by hand. -->",
        "",
        "A mission file (a scenario) is a TOML file: where the vehicle starts, the waypoints it "
        "visits in order, the field it flies through, its sensors' and its steering's errors, and "
        "each navigator's settings. Run one with any registered navigator:",
        "",
        "```sh",
        "geomagnav run my_mission.toml --method broyden",
        "```",
        "",
        "`geomagnav run <name>` runs a shipped scenario instead ("
        + ", ".join(f"`{n}`" for n in shipped_scenarios())
        + "; the files in `src/geomagnav/scenarios/` are good starting points). Only `name` and "
        "`[mission]`'s `start` and `waypoints` are required; every other key has a default (the "
        "paper's where it has one). A minimal file:",
        "",
        "```toml",
        *_MINIMAL.rstrip("\n").split("\n"),
        "```",
        "",
        "Unknown keys, `nan`, `inf` and values of another TOML type than the one listed (an "
        "integer is a float too, a float is not an int) are rejected; every error is one line "
        "naming the file, the key and the problem (`geomagnav` exits with status 2). A sweep's "
        "`[grid]` sets keys by the dotted names below (e.g. `\"sensors.heading_noise_deg\"`).",
        "",
        "Columns: **key** is the dotted key (`a.b` is key `b` of table `[a]`; `[]` marks the "
        "tables of an array, e.g. `mission.waypoints[].lat`); **type** its TOML type; "
        "**default** its value when absent (*required*: must be given; *unset*: absent unless "
        "given; *optional*: a table whose keys all have defaults); **bounds** what the file is "
        "checked against when it loads; **meaning** what it does, with its unit.",
        "",
        "## Top level",
        "",
    ]
    for section in dict.fromkeys(r.section for r in rows):
        if section:
            out += ["", f"## {_heading(section)}", "", intro[section.removesuffix("[]")], ""]
        out += _table(r for r in rows if r.section == section)

    shipped = ", ".join(f"`{n}`" for n in sorted(shipped_anomaly_files()))
    kinds = get_args(get_args(AnomalyConfig)[0])
    out += [
        "",
        "## `[[anomaly]]`",
        "",
        intro["anomaly"] + " The `type` (" + ", ".join(
            f'`"{k.model_fields["type"].default}"`' for k in kinds)
        + ") selects the table's other keys. The same tables make an anomaly file "
        "(`[field] anomalies`); shipped anomaly files, by name: " + shipped
        + " (`src/geomagnav/scenarios/anomalies/`).",
    ]
    for kind in kinds:
        name = kind.model_fields["type"].default
        kind_rows = [replace(r, default="required") if r.key == "anomaly[].type" else r
                     for r in _validated(model_reference(kind, "anomaly[]"))]
        out += ["", f'### `type = "{name}"`', "", kind_rows[0].description, "", *_table(kind_rows)]

    out += [
        "",
        "## `[methods.<name>]`",
        "",
        intro["methods"] + " A table for a navigator that is not run is still checked. "
        "Registered navigators: "
        + ", ".join(f"`{n}`" for n in names) + ".",
    ]
    first_of: dict[type, str] = {}
    for name in names:
        cls = navigator_class(name)
        out += ["", f"### `[methods.{name}]`", "", _summary(cls), ""]
        params = cls.Params
        if params in first_of:
            out.append(f"The same keys as `[methods.{first_of[params]}]` "
                       f"(`methods.{name}.<key>`), with the same defaults.")
        elif not params.model_fields:
            out.append("No parameters.")
        else:
            out += _table(_validated(model_reference(params, f"methods.{name}")))
        first_of.setdefault(params, name)
    return "\n".join(out) + "\n"
