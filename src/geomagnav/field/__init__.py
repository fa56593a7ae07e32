"""Geomagnetic field: main-field models (B_m), anomalies (B_e, B_d) and their sum (eq 1, 2)."""

from geomagnav.field.anomalies import (
    Anomaly,
    CrustAnomaly,
    DipoleAnomaly,
    ExternalDisturbance,
    PeaksAnomaly,
    anomalies_from_config,
    load_anomalies,
)
from geomagnav.field.elements import ELEMENT_NAMES, ELEMENT_UNITS, FieldElements, elements_from_xyz
from geomagnav.field.field import GeomagneticField
from geomagnav.field.models import (
    BlackoutWarning,
    CautionWarning,
    MainFieldModel,
    available_models,
    get_model,
    zone_warnings_silenced,
)

__all__ = [
    "ELEMENT_NAMES",
    "ELEMENT_UNITS",
    "FieldElements",
    "elements_from_xyz",
    "MainFieldModel",
    "get_model",
    "available_models",
    "BlackoutWarning",
    "CautionWarning",
    "zone_warnings_silenced",
    "Anomaly",
    "PeaksAnomaly",
    "DipoleAnomaly",
    "CrustAnomaly",
    "ExternalDisturbance",
    "load_anomalies",
    "anomalies_from_config",
    "GeomagneticField",
]
