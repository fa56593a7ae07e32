"""MLE anomaly calibration of §3.3 (eq 33-35).

The error e^n between the calculated heading θ' (eq 7) and the TA-LSTM's θ̄ (eq 31) is, where the
field is regular, a small positive number with a stable distribution. Its mean μ and variance σ²
are fitted by maximum likelihood on that error (not on the headings: a heading near 120° against
an error of a few degrees would make η ≈ 0 everywhere; docs/paper.md, "Eq 33-34: what the MLE
estimates"); the anomaly weight

    η^n = exp(-(e^n - μ)² / σ²)                                   # eq 34

then falls towards 0 when θ' departs from the prediction far more than usual, and the heading is
the blend of eq 35 taken on the circle (unit vectors), not on the raw angle values. Angles in
degrees clockwise from north.

Distance bands (an extension): a prediction that is a few km off in position is a few degrees off
in heading far from the destination and tens of degrees off close to it, so one N(μ, σ²) is too
wide far out (an anomaly goes unnoticed) and too narrow close in (η drops in a regular field).
With ``edges_km`` the MLE is also made per band of the predicted distance to go, and eq 34 uses
the band the vehicle is in. Inside ``handover_km``, the calibrated position error of the network's
own displacement prediction, its heading carries no direction, so η = 1 there (θ' steers).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from geomagnav.core.errors import InputError
from geomagnav.core.angles import bearing_deg, wrap180

__all__ = ["ErrorModel", "window_error", "fit_error_mle", "anomaly_weight", "fuse_headings"]


@dataclass(frozen=True, slots=True)
class ErrorModel:
    """N(μ, σ²) of the window error e^n (degrees, degrees²), fitted from ``n`` windows.

    ``one_sided`` keeps η = 1 for e^n ≤ μ (closer agreement than usual is no anomaly); False
    is eq 34 as printed, which also lowers η when e^n < μ. ``bands`` are (upper edge km, μ, σ²,
    n) per band of predicted distance to go, ascending (the last edge may be inf); empty = one
    distribution. ``handover_km``: within this predicted distance to go η = 1.
    ``navigator_params``: the ``[methods.<name>]`` table of the navigator whose calibration
    flights gave the errors (JSON values; None where not recorded, as in models trained before
    it was).
    """

    mu: float
    sigma2: float
    n: int
    one_sided: bool = True
    bands: tuple[tuple[float, float, float, int], ...] = ()
    handover_km: float = 0.0
    navigator_params: dict[str, Any] | None = None

    def __post_init__(self):
        for mu, s2 in [(self.mu, self.sigma2), *((b[1], b[2]) for b in self.bands)]:
            if not (math.isfinite(mu) and math.isfinite(s2) and s2 > 0.0):
                raise InputError(f"error model needs finite mu and sigma2 > 0, got mu={mu!r} sigma2={s2!r}")
        if not (math.isfinite(self.handover_km) and self.handover_km >= 0.0):
            raise InputError(f"error model handover_km must be finite and >= 0, got {self.handover_km!r}")
        edges = [b[0] for b in self.bands]
        if edges != sorted(edges):
            raise InputError(f"error model bands must ascend, got edges {edges}")

    def at(self, togo_km: float = math.nan) -> tuple[float, float]:
        """(μ, σ²) for a predicted distance to go (NaN or no bands → the pooled fit)."""
        if self.bands and math.isfinite(togo_km):
            for edge, mu, s2, _ in self.bands:
                if togo_km < edge:
                    return mu, s2
        return self.mu, self.sigma2

    def as_dict(self) -> dict:
        return asdict(self)


def window_error(theta_calc_deg, theta_pred_deg) -> float:
    """Eq 33: e^n = (1/T) Σ_k |θ'_k - θ̄_k| over one window, angle differences wrapped to ±180°.

    NaN pairs (no reading) are skipped; an all-NaN window gives NaN.
    """
    d = np.abs(wrap180(np.asarray(theta_calc_deg, float) - np.asarray(theta_pred_deg, float)))
    d = d[np.isfinite(d)]
    return float(np.mean(d)) if d.size else math.nan


def _mle(e: np.ndarray, min_sigma_deg: float) -> tuple[float, float]:
    mu = float(np.mean(e))
    return mu, max(float(np.mean((e - mu) ** 2)), min_sigma_deg**2)


MAD_TO_SIGMA = 1.4826  # σ = 1.4826·MAD for a normal distribution (1 / Φ⁻¹(3/4))


def _robust(e: np.ndarray, min_sigma_deg: float) -> tuple[float, float]:
    mu = float(np.median(e))
    return mu, max(MAD_TO_SIGMA * float(np.median(np.abs(e - mu))), min_sigma_deg) ** 2


ESTIMATORS = {"mle": _mle, "robust": _robust}


def fit_error_mle(errors, one_sided: bool = True, min_sigma_deg: float = 0.5, togo_km=None,
                  edges_km=(), handover_km: float = 0.0, estimator: str = "mle") -> ErrorModel:
    """Normal distribution N(μ, σ²) of the window errors (eq 33-34).

    ``estimator`` ``"mle"`` (eq 34 as printed): μ̂ = mean(e), σ̂² = mean((e - μ̂)²);
    ``"robust"``: μ̂ = median(e), σ̂ = 1.4826·median|e - μ̂|, which estimate the same
    parameters where e is normal and are not inflated by a few gross errors. σ̂ is floored at
    ``min_sigma_deg`` so a perfectly consistent fit set cannot make η a step function. With
    ``togo_km`` (one predicted distance to go per error) and ``edges_km`` (ascending upper
    edges; a last band up to inf is added), the same fit is also made per band; a band with
    fewer than 2 errors takes the pooled fit.
    """
    if estimator not in ESTIMATORS:
        raise InputError(f"unknown eq 34 estimator {estimator!r}; expected one of {sorted(ESTIMATORS)}")
    fit = ESTIMATORS[estimator]
    e = np.asarray(errors, dtype=float).ravel()
    ok = np.isfinite(e)
    if ok.sum() < 2:
        raise InputError(f"MLE of the heading error needs at least 2 finite windows, got {int(ok.sum())}")
    mu, sigma2 = fit(e[ok], min_sigma_deg)
    bands = []
    if togo_km is not None and len(edges_km):
        d = np.asarray(togo_km, dtype=float).ravel()
        if d.shape != e.shape:
            raise InputError(f"need one distance to go per error, got {d.size} for {e.size}")
        lo = 0.0
        for hi in [*map(float, edges_km), math.inf]:
            sel = ok & (d >= lo) & (d < hi)
            b_mu, b_s2 = fit(e[sel], min_sigma_deg) if sel.sum() >= 2 else (mu, sigma2)
            bands.append((hi, b_mu, b_s2, int(sel.sum())))
            lo = hi
    return ErrorModel(mu=mu, sigma2=sigma2, n=int(ok.sum()), one_sided=one_sided, bands=tuple(bands),
                      handover_km=float(handover_km))


def anomaly_weight(error_deg, model: ErrorModel, togo_km: float = math.nan):
    """Eq 34: η = exp(-(e - μ)² / σ²), (μ, σ²) of the distance band ``togo_km`` (see
    `ErrorModel.at`); NaN error (no comparison possible) gives η = 0; η = 1 within
    ``model.handover_km``."""
    if togo_km < model.handover_km:
        return 1.0
    e = np.asarray(error_deg, dtype=float)
    mu, sigma2 = model.at(togo_km)
    d = e - mu
    if model.one_sided:
        d = np.maximum(d, 0.0)
    eta = np.where(np.isfinite(e), np.exp(-(d**2) / sigma2), 0.0)
    return float(eta) if eta.ndim == 0 else eta


def fuse_headings(theta_calc_deg, theta_pred_deg, eta):
    """Eq 35 on the circle: the direction of η·u(θ') + (1 - η)·u(θ̄), u(θ) = (cos θ, sin θ).

    When the two unit vectors cancel (opposite headings, η = 0.5) the heading with the larger
    weight is kept (θ' on a tie). A NaN θ' with η = 0 gives θ̄.
    """
    a = np.radians(np.asarray(theta_calc_deg, float))
    b = np.radians(np.asarray(theta_pred_deg, float))
    w = np.asarray(eta, float)
    ca = np.where(w > 0.0, np.cos(a), 0.0)
    sa = np.where(w > 0.0, np.sin(a), 0.0)
    n = w * ca + (1.0 - w) * np.cos(b)
    e = w * sa + (1.0 - w) * np.sin(b)
    out = np.asarray(bearing_deg(n, e), float)
    tie = np.hypot(n, e) < 1e-9
    out = np.where(tie, np.where(w >= 0.5, np.degrees(a) % 360.0, np.degrees(b) % 360.0), out)
    out = np.where(out >= 360.0, 0.0, out)  # float rounding of a tiny negative angle
    return float(out) if out.ndim == 0 else out
