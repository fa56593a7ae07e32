"""Validated training configuration (pydantic v2, TOML).

The hyper-parameters default to the paper's (§4.1). The data and inputs default to geomagnav's
region-free design (the ``geomagnav`` preset); the ``paper`` preset is the method as printed.

Example TOML (every key optional)::

    seed = 0
    epochs = 50
    [data]
    n_missions = 400
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import Field, ValidationError, model_validator

from geomagnav.core.config import StrictModel, read_toml, validate_file_table, validation_message
from geomagnav.core.errors import ConfigError
from geomagnav.field.elements import Element
from geomagnav.geo.box import Box

__all__ = ["FEATURE_GROUPS", "REGION_FREE", "training_presets", "DataConfig", "TrainingConfig", "load_training_config"]

# Map-free feature groups of an input element x_k (eq 18 plus documented extensions), 2 values each:
#   dr      : dead-reckoned displacement from the leg start, (north, east) km  (L_k, eq 19)
#   sig     : measured S_k = (D_k, I_k), degrees                             (S_k, eq 20)
#   sig_err : S_k - S_d, degrees
#   leg     : S_o - S_d, degrees (signature at the leg start minus the destination's)
#   origin  : S_o = (D_o, I_o), degrees (the leg start's signature: where in the region the leg is)
#   delta   : eq 7's step Δ_k, the displacement (north, east) km to S_d under the local linear model
#   anchor  : a robust dead-reckoned estimate of the displacement to the destination, (north, east) km
#   grad    : log10 of the measured field gradient (nT/km) and whether it is a main field's
# dr, sig, sig_err, leg and origin hold absolute values of one region's field or track; delta,
# anchor and grad mean the same anywhere the main field is regular (`REGION_FREE`).
FEATURE_GROUPS = ("dr", "sig", "sig_err", "leg", "origin", "delta", "anchor", "grad")
REGION_FREE = frozenset({"delta", "anchor", "grad"})
FeatureGroup = Literal["dr", "sig", "sig_err", "leg", "origin", "delta", "anchor", "grad"]


# Network sizes a config or a model sidecar may ask for (the paper: T = 20, 20 hidden units);
# larger ones would allocate gigabytes before any check could fail.
MAX_WINDOW = 1000
MAX_HIDDEN = 1024
MAX_FEATURES = 256


class _Strict(StrictModel):
    """A training-config table: unknown keys, NaN and ±inf are rejected (`geomagnav.core.config`)."""


class DataConfig(_Strict):
    """Training missions: INS/GPS survey runs between random start/destination pairs.

    ``legs = "pairs"`` draws both ends uniform in ``region`` (in the base scenario's UTM zone);
    ``"anywhere"`` draws the start uniform by area in ``region``, a uniform bearing and a length
    U(``min_leg_km``, ``max_leg_km``) on the ellipsoid, flies each leg in the UTM zone of its
    midpoint and keeps it only where H ≥ ``min_h_nt`` along it (outside NOAA's caution zones).

    The survey vehicle flies two probe moves (``probes``: Algorithm 1's θ1 = 0, θ2 = 90, or
    ∓ ``probe_spread_deg`` about the magnetic meridian towards the destination, as the
    navigators' ``probes`` option), then the true bearing to the destination plus an AR(1)
    course excursion (``excursion_deg`` stationary std, ``excursion_corr`` per-step
    correlation), so the windows cover off-course states and their corrections. Vehicle, sensors, epoch, field model and UTM zone come from ``base_scenario``
    with its anomalies removed (training is in the anomaly-free field, §4).

    Optional augmentation (``anomaly_fraction`` > 0, off by default): that share of the survey
    legs crosses one random eq 41 peaks anomaly centred on the leg, with a square box of side
    U(``anomaly_size_deg``) and per-component scales U(-max, max) nT, so the attention can learn
    to down-weight corrupted readings; the targets stay the true bearings.
    """

    base_scenario: str = "paper-clean"
    n_missions: int = Field(default=600, ge=10)
    region: Box = Box(lat_min=-60.0, lat_max=60.0, lon_min=-180.0, lon_max=180.0)
    exclude: tuple[Box, ...] = ()
    legs: Literal["pairs", "anywhere"] = "anywhere"
    min_h_nt: float = Field(default=6000.0, ge=0)
    min_leg_km: float = Field(default=150.0, gt=0)
    max_leg_km: float = Field(default=600.0, gt=0)
    probes: Literal["north-east", "meridian"] = "meridian"
    probe_spread_deg: float = Field(default=30.0, gt=0, lt=90)
    excursion_deg: float = Field(default=35.0, ge=0)
    excursion_corr: float = Field(default=0.95, ge=0, lt=1)
    max_steps: int = Field(default=300, ge=10)
    survey_epsilon: float | None = Field(default=None, gt=0, description="ε of the survey legs; None = the base scenario's")
    stride: int | None = Field(default=None, ge=1, description="window stride; None = T (eq 19)")
    anomaly_fraction: float = Field(default=0.5, ge=0, le=1)
    anomaly_max_nt: float = Field(default=800.0, ge=0)
    anomaly_size_deg: tuple[float, float] = (0.5, 2.5)
    features: tuple[FeatureGroup, ...] = ("delta", "anchor", "grad")
    signature: tuple[Element, Element] = Field(
        default=("F", "I"), description="the two elements of S in the signature features (eq 20 uses D, I)")
    pad: bool = Field(default=True, description="also train on the first T steps of a leg (front-padded windows) "
                      "and on targets that run past its end (masked)")

    @model_validator(mode="after")
    def _check(self):
        if self.min_leg_km >= self.max_leg_km:
            raise ValueError("min_leg_km must be < max_leg_km")
        if not self.features or len(set(self.features)) != len(self.features):
            raise ValueError("features must be a non-empty list without repeats")
        if self.signature[0] == self.signature[1]:
            raise ValueError("signature needs two different elements")
        return self


class TrainingConfig(_Strict):
    """TA-LSTM training (§4.1): T = 20, 50 epochs, 20 hidden units, batch 20, lr 0.005, drop
    factor 0.9 every ``lr_drop_period`` epochs (MATLAB piecewise schedule; its default period is
    10), training ratio 0.7 of the missions, of which 0.2 are held out for validation; Adam."""

    seed: int = Field(default=0, ge=0)
    window: int = Field(default=20, ge=2, le=MAX_WINDOW)
    hidden: int = Field(default=20, ge=1, le=MAX_HIDDEN)
    epochs: int = Field(default=50, ge=1)
    batch_size: int = Field(default=20, ge=1)
    learning_rate: float = Field(default=0.005, gt=0)
    lr_drop_factor: float = Field(default=0.9, gt=0, le=1)
    lr_drop_period: int = Field(default=10, ge=1)
    train_ratio: float = Field(default=0.7, gt=0, lt=1)
    validation_share: float = Field(default=0.2, gt=0, lt=1)
    attention: bool = True
    target: Literal["heading", "displacement"] = Field(
        default="displacement", description="what the (sin, cos) outputs of eq 31 are trained on: unit vectors of "
        "the true headings, or the true remaining displacement (east, north) / displacement_scale_km")
    displacement_scale_km: float = Field(default=100.0, gt=0)
    frame: Literal["north-east", "anchor"] = Field(
        default="anchor", description="windows as measured, or rotated and scaled into the frame of their last "
        "anchor (`geomagnav.learning.data.anchor_frame`; needs the anchor feature and the displacement target)")
    random_phase: bool = Field(default=False, description="redraw each fit leg's first window start "
                               "U{0..stride-1} every epoch (seeded), so the epochs cover every window phase")
    heading_inputs: bool = Field(default=False, description="feed the window's executed headings Y_n to the "
                                 "network (eq 23, 29); off, they are zero vectors, so a network trained on survey "
                                 "headings near the truth cannot learn to repeat its own course")
    threads: int = Field(default=1, ge=1)
    compile: bool = Field(default=False, description="fit with torch.compile (inductor; needs a C++ compiler): "
                          "the same weights on every run, about twice as fast once its build is cached "
                          "(TORCHINDUCTOR_CACHE_DIR, default ~/.cache/geomagnav/torchinductor), but not bitwise "
                          "the weights of an eager fit")
    calibration_one_sided: bool = True
    calibration_estimator: Literal["mle", "robust"] = Field(
        default="mle", description="how (μ, σ²) of eq 34 are fitted to the calibration errors: \"mle\", the "
        "normal MLE as printed (mean, mean squared deviation); \"robust\", the median and (1.4826·MAD)², "
        "the same parameters for normal errors, but not inflated by a few legs whose θ' and θ̄ disagree")
    calibration_legs: int = Field(default=20, ge=1, description="legs flown to fit eq 33-34")
    calibration_navigator: Literal["attention-dr", "attention-dr-paper"] = Field(
        default="attention-dr", description="the navigator whose θ' (eq 5-7) and prediction schedule the "
        "calibration legs fly with η = 1, so that eq 33-34 are fitted in the regime the model is flown in "
        "(\"attention-dr-paper\": (D, I) by eq 6's secant, a prediction every T steps)")
    calibration_routes: Literal["validation", "region"] = Field(  # of the network; hold-course: validation
        default="region", description="the validation split's legs, or fresh random legs anywhere in the "
        "region (the excluded boxes included: the calibration flies the anomaly-free field)")
    calibration_reached_only: bool = False
    calibration_window: int | None = Field(default=None, ge=1, description="steps averaged in e of eq 33; None = T")
    calibration_bands_km: tuple[float, ...] = Field(default=(25.0, 50.0, 100.0), description="upper edges of the "
                                                    "predicted distance-to-go bands of the eq 34 fit (displacement models)")
    data: DataConfig = DataConfig()

    @model_validator(mode="after")
    def _bands(self):
        edges = self.calibration_bands_km
        if any(not (math.isfinite(e) and e > 0) for e in edges) or list(edges) != sorted(set(edges)):
            raise ValueError(f"calibration_bands_km must be distinct, ascending distances > 0 km, got {list(edges)}")
        return self

    @model_validator(mode="after")
    def _frame(self):
        if self.frame == "anchor" and ("anchor" not in self.data.features or self.target != "displacement"):
            raise ValueError("frame = 'anchor' needs the 'anchor' feature and target = 'displacement'")
        return self


PRESETS_DIR = Path(__file__).with_name("presets")


def training_presets() -> tuple[str, ...]:
    """Names of the shipped training presets (``paper``: the method as printed; ``geomagnav``)."""
    return tuple(sorted(p.stem for p in PRESETS_DIR.glob("*.toml")))


def load_training_config(path: str | Path | None = None, preset: str | None = None) -> TrainingConfig:
    """Read a training TOML file or a shipped ``preset`` (both None → the ``geomagnav`` preset: the
    defaults, compiled). Bad files and unknown presets raise ConfigError."""
    if path is not None and preset is not None:
        raise ConfigError("give a training config file or a preset, not both")
    if preset is not None:
        if preset not in training_presets():
            raise ConfigError(f"unknown training preset {preset!r}; available: {', '.join(training_presets())}")
        path = PRESETS_DIR / f"{preset}.toml"
    path = path or PRESETS_DIR / "geomagnav.toml"
    raw = read_toml(path, "training config")
    try:
        return validate_file_table(TrainingConfig, raw)
    except ValidationError as exc:
        raise ConfigError(validation_message(exc, str(path))) from None
