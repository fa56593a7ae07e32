"""Training data for the TA-LSTM: survey missions, per-step records and windows (eq 18-22).

Records. A leg with readings r = 0..N gives records j = 1..N; record j holds

    x_j : features measured at reading j (see `FeatureBuilder`)                      # eq 18-20
    y_j : θ_{j-1}, the heading commanded for the move into reading j (odometry)       # eq 22
    t_j : the ground-truth heading of that move, the true bearing from reading j-1's
          position to the destination (an INS/GPS survey knows it)

so that, at navigation step k, the last T records are known and the first element of the next
window's truth, t_{k+1}, is the heading to steer from reading k.

Each record also keeps r_j, the true remaining displacement (north, east) in km from reading j-1
to the destination, the target of the ``displacement`` training mode, and the leg keeps x_0, the
features at reading 0.

Windows (eq 18-22). X_n = x over records s..s+T-1, Y_n = y over the same records, target
Y*_{n+1} = t over records s+T..s+2T-1; starts s = 1, 1 + stride, ... (stride T is eq 19's
non-overlapping (n-1)·T + k). With ``pad`` the starts begin at -T, so the network also learns the
first T steps of a leg, where fewer than T records exist: a missing record is x_0 with no heading
(y = NaN, embedded as the zero vector), and targets past the leg's end are NaN (masked in the loss).
"""

from __future__ import annotations

import hashlib
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from geomagnav.learning.config import FEATURE_GROUPS, TrainingConfig
from geomagnav.navigators.base import Navigator
from geomagnav.navigators.gradient import (PROBE_HEADINGS, REGULAR_GRADIENT_NT_KM, GradientHeadingEstimator,
                                           gradient_nt_km, probe_headings)
from geomagnav.core.angles import bearing_deg, wrap360
from geomagnav.sim.observation import Command, Destination, Observation
from geomagnav.sim.routes import leg_lengths_km, min_horizontal_nt

__all__ = ["FeatureBuilder", "LegRecords", "Windows", "SurveyNavigator", "window_starts", "make_windows",
           "split_missions", "data_hash", "records_from_trajectory", "observations_from_trajectory", "sample_legs", "leg_projection",
           "anchor_frame", "mirror_across", "to_anchor_frame", "DestinationTrack"]

ANCHOR_VECTORS = ("delta", "anchor")  # the (north, east) km groups that the anchor frame rotates
DELTA_CAP_KM = 1000.0  # |Δ| beyond this is clipped (eq 7 under an ill-conditioned or corrupted J)
REPROBE_STEPS = 3  # steps in a row of an unexplained signature error before the re-probe across
REPROBE_FAR_KM = 40.0  # ... each with |Δ| beyond this (nearer, noise alone leaves much of e unexplained)


def _capped_km(v) -> tuple[float, float]:
    """A (north, east) vector in metres → km, its length clipped to `DELTA_CAP_KM`."""
    n, e = v[0] / 1000.0, v[1] / 1000.0
    r = math.hypot(n, e)
    s = DELTA_CAP_KM / r if r > DELTA_CAP_KM else 1.0
    return n * s, e * s


class DestinationTrack:
    """A robust running estimate P̂ of the destination's position in the vehicle's DR frame, km.

    Each step gives an implied destination P_k = p_k + Δ_k (DR position plus eq 7's step). Where
    the field is regular the P_k agree up to noise and the linearisation error of eq 7, which
    grows with the distance |Δ_k|; in an anomaly they scatter. P̂ starts at the first P_k and
    moves towards each P_k that lies within ``gate`` · |P̂ - p_k| (+ ``floor_km``) of it; a P_k
    outside is ignored, so P̂ holds (the vehicle dead-reckons) through an anomaly. When the last
    ``agree`` implied destinations all lie within that tolerance of their own mean but not of P̂
    (the start was in an anomaly, or the field has settled elsewhere), P̂ is reset to their mean.

    How far P̂ moves. With ``spread`` unset (the survey's rule, on which the networks were
    trained), by ``weight``. With ``spread`` set, by the gain of a fading-memory inverse-variance
    fusion, each P_k of spread σ_k = (spread·|Δ_k| + spread_floor_km) / (1 - ρ_k), ρ_k the share
    of the signature error that Δ_k leaves unexplained (``unexplained``,
    `GradientHeadingEstimator.unexplained`), and P̂ of variance v:

        v⁻ = v / (1 - weight),   K = v⁻ / (v⁻ + σ_k²),   P̂ ← P̂ + K (P_k - P̂),   v ← (1 - K) v⁻

    (at a constant σ_k, K tends to ``weight``; a nearer P_k, more accurate, weighs more), and the
    tolerance also admits ``sigmas`` · √v⁻ of P̂'s own uncertainty, so that P_k near the end can
    correct a P̂ formed far away. ``rewind``: where the field turns irregular, the moves of P̂ at
    the last ``rewind`` regular steps before it are undone (an anomaly's field bends before its
    gradient exceeds the bound, and those steps' P_k lean towards it); 0: none.
    """

    def __init__(self, weight: float = 0.2, gate: float = 0.5, floor_km: float = 5.0, agree: int = 5,
                 spread: float | None = None, spread_floor_km: float = 2.0, sigmas: float = 3.0, rewind: int = 0):
        self.weight, self.gate, self.floor_km = float(weight), float(gate), float(floor_km)
        self.spread, self.spread_floor_km, self.sigmas = spread, float(spread_floor_km), float(sigmas)
        self.recent: deque = deque(maxlen=int(agree))
        self.before: deque = deque(maxlen=int(rewind))  # (P̂, v) before each of the last regular steps
        self.estimate: np.ndarray | None = None
        self.variance = math.nan  # v, km² (with spread)
        self.held = 0
        self.accepted = False  # whether the last step's implied destination agreed with P̂

    def _variance(self, distance_km: float, rho: float) -> float:
        """σ² of an implied destination ``distance_km`` out whose Δ leaves the share ``rho``
        unexplained (NaN without ``spread``)."""
        if self.spread is None:
            return math.nan
        return ((self.spread * distance_km + self.spread_floor_km) / (1.0 - rho)) ** 2

    def update(self, p_km, delta_km, regular: bool = True, unexplained: float = 0.0) -> np.ndarray:
        """Add the step's DR position and Δ (north, east) km and the share ρ of the signature error
        Δ leaves unexplained (NaN: 0; at most 0.999); returns P̂. A step whose field is not ``regular`` (its
        gradient exceeds the main field's) leaves P̂ where it is, after the rewind."""
        p, delta = np.asarray(p_km, float), np.asarray(delta_km, float)
        rho = min(float(unexplained), 0.999) if math.isfinite(unexplained) else 0.0
        self.accepted = False
        if not regular:
            self.recent.clear()
            self.held += 1
            kept = [b for b in self.before if b[0] is not None]
            if kept:
                self.estimate, self.variance = kept[0]
            self.before.clear()
            return p + delta if self.estimate is None else self.estimate
        if self.before.maxlen:
            self.before.append((self.estimate, self.variance))
        implied = p + delta
        self.recent.append(implied)
        if self.estimate is None:
            self.estimate, self.accepted, self.variance = implied, True, self._variance(float(np.hypot(*delta)), rho)
            return self.estimate
        prior = self.variance / (1.0 - self.weight)
        tol = self.gate * float(np.hypot(*(self.estimate - p))) + self.floor_km
        if self.spread is not None:
            tol += self.sigmas * math.sqrt(prior)
        if float(np.hypot(*(implied - self.estimate))) <= tol:
            gain = self.weight
            if self.spread is not None:
                gain = prior / (prior + self._variance(float(np.hypot(*delta)), rho))
                self.variance = (1.0 - gain) * prior
            self.estimate = self.estimate + gain * (implied - self.estimate)
            self.held, self.accepted = 0, True
            return self.estimate
        self.held += 1
        if len(self.recent) == self.recent.maxlen and self.held >= self.recent.maxlen:
            pts = np.asarray(self.recent)
            mean = pts.mean(axis=0)
            tol_new = self.gate * float(np.hypot(*(mean - p))) + self.floor_km
            if float(np.max(np.hypot(*(pts - mean).T))) <= tol_new:
                self.estimate, self.held, self.accepted = mean, 0, True
                self.variance = self._variance(float(np.hypot(*(mean - p))), rho)
        return self.estimate


class FeatureBuilder:
    """Map-free features of one leg's readings, in the order of ``groups`` (2 values each).

    ``dr``: DR displacement from the leg's first reading (north, east) in km (L_k, eq 19);
    ``sig``: S_k, the ``signature`` elements of the reading ((D, I) in eq 20); ``sig_err``:
    S_k - S_d; ``leg``: S_o - S_d; ``origin``: S_o (S_o is the signature of the leg's planned
    origin given in the `Destination`). Units those of `FieldElements` (nT, degrees).
    ``delta``: eq 7's Δ_k (north, east) km from a gradient estimator fed with the same readings
    (the relaxed Broyden update on the destination's objective elements; 0 while it probes); ``anchor``: P̂ - p_k, the vehicle's running estimate
    P̂ of the destination in its own DR frame minus its DR position p_k (`DestinationTrack`, fed
    only where the field is regular); where the track did not accept Δ_k (``trusted`` False),
    ``delta`` repeats the anchor, so an anomaly's Δ never reaches the network. Both are clipped
    to |·| ≤ `DELTA_CAP_KM`. ``grad``: log10
    of the estimator's horizontal gradient of (Bx, By, Bz) in nT/km, and 1 where it is at most
    `REGULAR_GRADIENT_NT_KM` (a regular field), else 0.
    A NaN reading (dropout) repeats the last finite signature (the leg's first reading must be
    finite; otherwise the destination's signature is used until a reading arrives).
    ``restore_across``: the estimator's (`GradientHeadingEstimator`'s ``restore_across``);
    ``innovation_gate``: the track also ignores Δ_k where the estimator's innovation is loud
    (`JacobianEstimator.loud`: a field that bends, as an anomaly's does before its gradient
    exceeds the bound); ``track_spread``, ``track_rewind``: the track's ``spread`` and ``rewind``
    (`DestinationTrack`); ``track_estimator``: another estimator, already updated with the same
    reading, whose Δ_k and ρ_k feed the track and the re-probe rule in place of this one's (where
    it has a Δ and is not probing; the ``delta`` feature stays this one's);
    ``reprobe_unexplained``: once per leg, where Δ_k leaves more than this share ρ of the
    signature error unexplained (`GradientHeadingEstimator.unexplained`) at
    `REPROBE_STEPS` regular steps in a row whose Δ_k the track accepted, each with
    |Δ_k| > `REPROBE_FAR_KM`, the estimator probes again from there (``reprobing``: the vehicle
    should steer its probe heading ``estimator.theta``; ``reprobe_started``: this step began it).
    All are off in the survey, so the training data do not depend on them.
    """

    def __init__(self, groups, destination: Destination, first: Observation, signature=("D", "I"),
                 restore_across: bool = False, innovation_gate: bool = False, track_spread: float | None = None,
                 track_rewind: int = 0, reprobe_unexplained: float | None = None,
                 track_estimator: GradientHeadingEstimator | None = None):
        unknown = [g for g in groups if g not in FEATURE_GROUPS]
        if unknown:
            raise ValueError(f"unknown feature groups {unknown}")
        if len(signature) != 2:
            raise ValueError(f"a signature has 2 elements, got {signature!r}")
        self.groups = tuple(groups)
        self.signature = tuple(signature)
        self.n0, self.e0 = first.dr_north_m, first.dr_east_m
        a, b = self.signature
        sd, so = destination.signature, destination.start_signature
        self.sd = (float(getattr(sd, a)), float(getattr(sd, b)))
        self.origin = (float(getattr(so, a)), float(getattr(so, b)))
        self.leg = (self.origin[0] - self.sd[0], self.origin[1] - self.sd[1])
        self.last = self.sd
        self.estimator = None
        if {"delta", "anchor", "grad"} & set(self.groups):
            self.estimator = GradientHeadingEstimator(destination.components, 2, 20.0, "broyden", damping=0.25,
                                                      restore_across=restore_across, judge_innovations=True)
            self.estimator.reset(destination)
            self.track = DestinationTrack(spread=track_spread, rewind=track_rewind)
        self.innovation_gate = innovation_gate
        self.regular = True  # the last gradient was a main field's (`REGULAR_GRADIENT_NT_KM`)
        self.trusted = True  # ... and its Δ agreed with the destination track
        self.p_km: tuple[float, float] | None = None  # the last reading's DR position (north, east), km
        self.reprobe_unexplained = reprobe_unexplained
        self.track_estimator = track_estimator
        self.unexplained_steps = 0  # regular, accepted steps in a row with ρ above reprobe_unexplained
        self.reprobed = False  # the leg's one re-probe has begun
        self.reprobe_started = False

    @property
    def n_features(self) -> int:
        return 2 * len(self.groups)

    @property
    def unanchored(self) -> bool:
        """Whether the leg has had no regular step yet while the field reads irregular: the
        destination track holds no P̂, so Δ and the anchor are the field's as measured (False
        without a track)."""
        return self.estimator is not None and self.track.estimate is None and not self.regular

    @property
    def reprobing(self) -> bool:
        """Whether the estimator probes again mid-leg (the destination track holds a P̂)."""
        return self.estimator is not None and self.estimator.probing and self.track.estimate is not None

    @property
    def to_estimate(self) -> tuple[float, float] | None:
        """P̂ − p_k (north, east) km at the last reading, unclipped; None where the destination
        track holds no P̂ (or there is no track)."""
        if self.estimator is None or self.track.estimate is None or self.p_km is None:
            return None
        est = self.track.estimate
        return float(est[0] - self.p_km[0]), float(est[1] - self.p_km[1])

    def _anchor(self, est, p) -> tuple[float, float]:
        return _capped_km((1000.0 * (est[0] - p[0]), 1000.0 * (est[1] - p[1])))

    def _reprobe_due(self, delta, rho: float) -> bool:
        """Whether this step's ρ completes the run that calls for the leg's re-probe."""
        if self.reprobe_unexplained is None or self.reprobed:
            return False
        unexplained = (self.regular and self.trusted and math.hypot(*delta) > REPROBE_FAR_KM
                       and rho > self.reprobe_unexplained)
        self.unexplained_steps = self.unexplained_steps + 1 if unexplained else 0
        return self.unexplained_steps >= REPROBE_STEPS

    def _displacements(self, obs: Observation) -> dict[str, tuple[float, float]]:
        self.estimator.update(obs)
        self.reprobe_started = False
        p = self.p_km = (obs.dr_north_m / 1000.0, obs.dr_east_m / 1000.0)
        if self.estimator.delta is None:
            if self.track.estimate is None:
                return {"delta": (0.0, 0.0), "anchor": (0.0, 0.0), "grad": (0.0, 1.0)}
            anchor = self._anchor(self.track.estimate, p)  # a re-probe: P̂ holds
            return {"delta": anchor, "anchor": anchor, "grad": (0.0, 1.0)}
        g = gradient_nt_km(self.estimator)
        delta = _capped_km(self.estimator.delta)
        self.regular = not g > REGULAR_GRADIENT_NT_KM
        source = self.track_estimator
        if source is None or source.delta is None or source.probing:
            source = self.estimator
        track_delta = _capped_km(source.delta)
        uses_rho = self.track.spread is not None or self.reprobe_unexplained is not None  # the survey: neither
        rho = source.unexplained if uses_rho else 0.0
        est = self.track.update(p, track_delta, self.regular and not (self.innovation_gate and self.estimator.jac.loud),
                                rho)
        self.trusted = self.track.accepted
        if self._reprobe_due(track_delta, rho):
            self.estimator.reprobe()
            self.reprobed = True
            self.reprobe_started = True
        anchor = self._anchor(est, p)
        return {"delta": delta if self.trusted else anchor, "anchor": anchor,
                "grad": (math.log10(max(g, 0.1)) if math.isfinite(g) else 0.0, float(self.regular))}

    def __call__(self, obs: Observation) -> np.ndarray:
        d, i = (float(getattr(obs.measured, c)) for c in self.signature)
        if math.isfinite(d) and math.isfinite(i):
            self.last = (d, i)
        d, i = self.last
        parts = {
            "dr": ((obs.dr_north_m - self.n0) / 1000.0, (obs.dr_east_m - self.e0) / 1000.0),
            "sig": (d, i),
            "sig_err": (d - self.sd[0], i - self.sd[1]),
            "leg": self.leg,
            "origin": self.origin,
        }
        if self.estimator is not None:
            parts.update(self._displacements(obs))
        return np.array([v for g in self.groups for v in parts[g]], dtype=float)


@dataclass(frozen=True)
class LegRecords:
    """Records 1..N of one leg: features x (N, F), headings y (N,), truth t (N,), and θ' (N,),
    the calculated heading (eq 7) the gradient estimator gave at reading j-1 (NaN if none);
    ``leg`` is the leg's ((lat, lon) start, (lat, lon) destination) when known; ``x0`` (F,) the
    features at reading 0 (default x_1) and ``r`` (N, 2) the remaining displacement (north, east)
    km from reading j-1 (NaN when unknown)."""

    x: np.ndarray
    y: np.ndarray
    t: np.ndarray
    theta_calc: np.ndarray
    leg: tuple | None = None
    x0: np.ndarray | None = None
    r: np.ndarray | None = None

    def padded(self, pad: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, t, r) with ``pad`` missing records in front (x_0, y = NaN) and ``pad`` NaN
        targets behind, so record j of the leg is row j + pad."""
        n, F = self.x.shape
        x0 = self.x[0] if self.x0 is None else self.x0
        r = np.full((n, 2), math.nan) if self.r is None else self.r
        nan = np.full(pad, math.nan)
        x = np.concatenate([np.tile(x0, (pad, 1)), self.x]) if pad else self.x
        y = np.concatenate([nan, self.y])
        t = np.concatenate([self.t, nan])
        rr = np.concatenate([r, np.full((pad, 2), math.nan)])
        return x, y, t, rr

    def __len__(self) -> int:
        return len(self.y)


@dataclass(frozen=True)
class Windows:
    """Stacked windows: X (M, T, F), Y (M, T), target (M, T) headings of the next window,
    mission (M,) index of the leg each window came from, start (M,) first record index (negative
    for padded windows), displacement (M, T, 2) the remaining displacement (north, east) km
    matching each target heading."""

    X: np.ndarray
    Y: np.ndarray
    target: np.ndarray
    mission: np.ndarray
    start: np.ndarray
    displacement: np.ndarray
    frame_km: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.Y)


def anchor_frame(X: np.ndarray, groups) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Windows X (M, T, F) in the frame of each window's last anchor A = (north, east) km.

    The ``delta`` and ``anchor`` vectors of every row are rotated by the bearing φ of the last
    row's A, so that A points along the first axis, and divided by ρ = max(|A|, 1 km): the
    window then reads the same whatever the leg's direction and length. Returns (X', φ (M,)
    degrees, ρ (M,) km); other groups are unchanged.
    """
    col = {g: 2 * i for i, g in enumerate(groups)}
    a = X[:, -1, col["anchor"] : col["anchor"] + 2]
    rho = np.maximum(np.hypot(a[:, 0], a[:, 1]), 1.0)
    phi = np.arctan2(a[:, 1], a[:, 0])
    c, s, inv = np.cos(phi)[:, None], np.sin(phi)[:, None], 1.0 / rho[:, None]
    out = np.array(X, dtype=float, copy=True)
    for g in ANCHOR_VECTORS:
        if g in col:
            n, e = X[..., col[g]], X[..., col[g] + 1]
            out[..., col[g]] = (n * c + e * s) * inv
            out[..., col[g] + 1] = (e * c - n * s) * inv
    return out, np.degrees(phi), rho


def mirror_across(X: np.ndarray, groups) -> np.ndarray:
    """Windows X (..., T, F) in the anchor frame (`anchor_frame`) reflected across the anchor's
    line: the across component of every ``delta`` and ``anchor`` vector negated; other groups,
    scalars, are unchanged."""
    col = {g: 2 * i for i, g in enumerate(groups)}
    out = np.array(X, dtype=float, copy=True)
    for g in ANCHOR_VECTORS:
        if g in col:
            out[..., col[g] + 1] *= -1.0
    return out


def to_anchor_frame(w: Windows, groups) -> Windows:
    """`anchor_frame` applied to windows: X rotated and scaled, target headings made relative to
    φ, displacements (north, east) rotated into (along, across) km, ``frame_km`` = ρ. Windows that
    end before the first anchor (the probe moves, A = 0; never predicted from in navigation) are
    dropped."""
    col = 2 * list(groups).index("anchor")
    keep = np.hypot(w.X[:, -1, col], w.X[:, -1, col + 1]) > 0.0
    X, phi, rho = anchor_frame(w.X[keep], groups)
    c, s = np.cos(np.radians(phi))[:, None], np.sin(np.radians(phi))[:, None]
    d = w.displacement[keep]
    disp = np.stack([d[..., 0] * c + d[..., 1] * s, d[..., 1] * c - d[..., 0] * s], axis=-1)
    return Windows(X, w.Y[keep], (w.target[keep] - phi[:, None]) % 360.0, w.mission[keep], w.start[keep], disp, rho)


def observations_from_trajectory(traj: dict) -> list[Observation]:
    """The navigator's view of each reading of a single-leg `MissionResult.trajectory`."""
    from geomagnav.field.elements import ELEMENT_NAMES, FieldElements

    return [
        Observation(int(traj["k"][r]), float(traj["time_h"][r]),
                    FieldElements(*(float(traj[c][r]) for c in ELEMENT_NAMES)),
                    float(traj["dr_north"][r]), float(traj["dr_east"][r]),
                    float(traj["heading_cmd"][r - 1]) if r else math.nan,
                    float(np.hypot(traj["dr_north"][r] - traj["dr_north"][r - 1],
                                   traj["dr_east"][r] - traj["dr_east"][r - 1])) if r else 0.0)
        for r in range(len(traj["k"]))
    ]


def records_from_trajectory(traj: dict, groups, destination: Destination, theta_calc=None, signature=("D", "I"),
                            destination_utm=None) -> LegRecords:
    """Records of a single-leg trajectory (a `MissionResult.trajectory`), see the module docstring;
    ``destination_utm`` (north, east) metres gives the remaining displacements r."""
    obs = observations_from_trajectory(traj)
    n = len(obs)
    fb = FeatureBuilder(groups, destination, obs[0], signature)
    feats = [fb(o) for o in obs]
    tc = np.full(n, math.nan) if theta_calc is None else np.asarray(theta_calc, float)
    r = None
    if destination_utm is not None:
        r = np.stack([destination_utm[0] - traj["truth_north"][:-1], destination_utm[1] - traj["truth_east"][:-1]], 1) / 1000.0
    return LegRecords(
        x=np.asarray(feats[1:], float).reshape(n - 1, fb.n_features),
        y=np.asarray(traj["heading_cmd"][:-1], float),
        t=np.asarray(traj["bearing_true"][:-1], float),
        theta_calc=tc[:-1],
        x0=np.asarray(feats[0], float),
        r=r,
    )


def window_starts(n_records: int, window: int, stride: int, offset: int = 0, pad: bool = False) -> np.ndarray:
    """Start indices (0-based into the records) of every (X_n, Y*_{n+1}) pair that fits, the
    first at ``offset``; with ``pad`` they begin at ``offset - window`` and run while the target
    has at least its first element."""
    if window < 1 or stride < 1 or offset < 0:
        raise ValueError("window and stride must be >= 1, offset >= 0")
    if pad:
        return np.arange(offset - window, n_records - window, stride, dtype=int)
    return np.arange(offset, max(n_records - 2 * window + 1, 0), stride, dtype=int)


def make_windows(legs: list[LegRecords], window: int, stride: int, ids=None, offsets=None, pad: bool = False) -> Windows:
    """Eq 18-22 over the legs ``ids`` (default all); windows never mix legs. ``offsets`` (one per
    id, default 0) shifts each leg's first window start; ``pad`` adds the leg's first T steps and
    its last, partially known targets (module docstring)."""
    ids = range(len(legs)) if ids is None else ids
    offsets = np.zeros(len(ids), int) if offsets is None else offsets
    X, Y, tg, ds, mi, st = [], [], [], [], [], []
    P = window if pad else 0
    for i, off in zip(ids, offsets):
        rec = legs[i]
        x, y, t, r = rec.padded(P)
        for s in window_starts(len(rec), window, stride, int(off), pad):
            X.append(x[s + P : s + P + window])
            Y.append(y[s + P : s + P + window])
            tg.append(t[s + window : s + 2 * window])
            ds.append(r[s + window : s + 2 * window])
            mi.append(i)
            st.append(s)
    F = legs[0].x.shape[1] if legs else 0
    if not X:
        return Windows(np.zeros((0, window, F)), np.zeros((0, window)), np.zeros((0, window)),
                       np.zeros(0, int), np.zeros(0, int), np.zeros((0, window, 2)))
    return Windows(np.stack(X), np.stack(Y), np.stack(tg), np.asarray(mi, int), np.asarray(st, int), np.stack(ds))


def split_missions(n: int, train_ratio: float, validation_share: float, rng: np.random.Generator):
    """Split mission indices: a ``train_ratio`` share is the training data, of which
    ``validation_share`` is held out for validation; the rest is the test set. Returns sorted
    (fit, validation, test) index arrays, disjoint, each non-empty."""
    if n < 3:
        raise ValueError(f"need at least 3 missions to split, got {n}")
    perm = rng.permutation(n)
    n_train = min(max(int(round(train_ratio * n)), 2), n - 1)
    n_val = min(max(int(round(validation_share * n_train)), 1), n_train - 1)
    return np.sort(perm[n_val:n_train]), np.sort(perm[:n_val]), np.sort(perm[n_train:])


def data_hash(legs: list[LegRecords]) -> str:
    """SHA-256 over every record array (identifies the training data in the sidecar)."""
    h = hashlib.sha256()
    for rec in legs:
        for a in (rec.x, rec.y, rec.t, rec.theta_calc):
            h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


class SurveyNavigator(Navigator):
    """The survey vehicle that flies the training missions (not map-free: INS/GPS-equipped).

    Headings: the two probe moves (`probe_headings`: Algorithm 1's θ1 = 0, θ2 = 90, or either
    side of the magnetic meridian), then the true bearing to the destination plus an AR(1)
    excursion ε_k = ρ ε_{k-1} + sqrt(1 - ρ²) σ w_k, w_k ~ N(0, 1).
    """

    map_free = False

    def __init__(self, excursion_deg: float, excursion_corr: float, rng: np.random.Generator,
                 probes: str = "north-east", probe_spread_deg: float = 30.0):
        super().__init__(None, rng)
        self.sigma, self.rho = float(excursion_deg), float(excursion_corr)
        self.probes, self.spread = probes, float(probe_spread_deg)
        self.probe_headings = PROBE_HEADINGS
        self._truth = None
        self._eps = 0.0

    def attach_truth(self, callback) -> None:
        self._truth = callback

    def reset(self, destination: Destination, first_observation: Observation) -> None:
        self.probe_headings = probe_headings(self.probes, self.spread, first_observation.measured, destination.signature)
        self._eps = self.sigma * float(self.rng.standard_normal())

    def step(self, observation: Observation) -> Command:
        if observation.k < len(self.probe_headings):
            return Command(self.probe_headings[observation.k])
        tn, te, dn, de = self._truth()
        self._eps = self.rho * self._eps + math.sqrt(1.0 - self.rho**2) * self.sigma * float(self.rng.standard_normal())
        return Command(wrap360(bearing_deg(dn - tn, de - te) + self._eps))


def _segment_hits(box, a, b, n=64) -> bool:
    return bool(np.any(box.contains(np.linspace(a[0], b[0], n), np.linspace(a[1], b[1], n))))


def _geod():
    import pyproj

    return pyproj.Geod(ellps="WGS84")


def leg_projection(a, b, base, legs: str = "pairs"):
    """The UTM projection a survey leg a → b is flown in: ``base`` for ``legs = "pairs"``, else
    the zone (and hemisphere) of the leg's geodesic midpoint on ``base``'s ellipsoid."""
    from geomagnav.geo.utm import UTMProjection, utm_zone

    if legs == "pairs":
        return base
    lon, lat = _geod().npts(a[1], a[0], b[1], b[0], 1)[0]
    return UTMProjection(utm_zone(lon), lat >= 0.0, base.ellipsoid)


def _sample_anywhere(cfg: TrainingConfig, rng: np.random.Generator, field, epoch: float) -> list:
    """`sample_legs` for ``legs = "anywhere"`` (see `DataConfig`)."""
    d, r = cfg.data, cfg.data.region
    geod = _geod()
    s_lo, s_hi = math.sin(math.radians(r.lat_min)), math.sin(math.radians(r.lat_max))
    out = []
    while len(out) < d.n_missions:
        lat = math.degrees(math.asin(rng.uniform(s_lo, s_hi)))  # uniform by area
        lon = float(rng.uniform(r.lon_min, r.lon_max))
        az, km = float(rng.uniform(0.0, 360.0)), float(rng.uniform(d.min_leg_km, d.max_leg_km))
        lon_b, lat_b, _ = geod.fwd(lon, lat, az, 1000.0 * km)
        a, b = (lat, (lon + 180.0) % 360.0 - 180.0), (float(lat_b), float(lon_b))
        if not r.contains(*b) or any(_segment_hits(box, a, b) for box in d.exclude):
            continue
        route = np.array([(a[0], a[1])] + [(p[1], p[0]) for p in geod.npts(a[1], a[0], b[1], b[0], 7)] + [b])
        if field is not None and min_horizontal_nt(field, route[:, 0], route[:, 1], epoch) < d.min_h_nt:
            continue  # NOAA caution zone (H small) on the route
        out.append((a, b))
    return out


def sample_legs(cfg: TrainingConfig, projection, rng: np.random.Generator, field=None, epoch: float = 2021.0
                ) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """``n_missions`` random (start, destination) pairs whose straight segment avoids every
    excluded box: for ``legs = "pairs"`` both ends in the region with a UTM length (on
    ``projection``) within [min_leg_km, max_leg_km]; for ``"anywhere"`` see `DataConfig`
    (``field.xyz`` at ``epoch`` gives H for the caution-zone test)."""
    d, r = cfg.data, cfg.data.region
    if d.legs == "anywhere":
        return _sample_anywhere(cfg, rng, field, epoch)
    out = []
    while len(out) < d.n_missions:
        a = (float(rng.uniform(r.lat_min, r.lat_max)), float(rng.uniform(r.lon_min, r.lon_max)))
        b = (float(rng.uniform(r.lat_min, r.lat_max)), float(rng.uniform(r.lon_min, r.lon_max)))
        if not d.min_leg_km <= leg_lengths_km(projection, (a, b))[0] <= d.max_leg_km:
            continue
        if any(_segment_hits(box, a, b) for box in d.exclude):
            continue
        out.append((a, b))
    return out
