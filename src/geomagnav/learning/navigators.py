"""The learned navigators: `attention-dr` (Algorithm 1) and its ablations.

Per step k (Algorithm 1): the calculated heading θ'_k (eq 5-7, the shared gradient estimator,
which also flies the two probe moves: θ1 = 0, θ2 = 90 as printed, or either side of the magnetic
meridian towards the destination); the record (x_k, y_k) of the move into reading k
(`geomagnav.learning.data`); once T records exist, the TA-LSTM predicts the next window from the
last T (eq 23-31) and θ̄_k is its first heading (``prediction = "step"``, a sliding window of
stride 1) or the element of the window predicted every T steps (``"window"``, as printed); the
error e_k of eq 33 over the last T steps, η_k of eq 34 and the fused heading of eq 35 on the
circle. Before T records exist the heading is θ'.

Ablations (same loop): `ta-lstm-only` steers θ̄ (η = 0); `lstm-no-attention` is attention-dr with
the network trained with both attentions replaced by uniform weights; `mle-gate` blends θ' with a
hold-course predictor (the circular mean of the window's headings) instead of the network.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from functools import lru_cache
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from geomagnav.core.errors import ModelFileError
from geomagnav.learning.calibration import anomaly_weight, fuse_headings, window_error
from geomagnav.learning.config import REGION_FREE
from geomagnav.learning.data import FeatureBuilder, anchor_frame, mirror_across
from geomagnav.navigators.base import Navigator, NavigatorParams
from geomagnav.navigators.gradient import VECTOR, GradientHeadingEstimator, probe_headings, probes_about
from geomagnav.core.angles import bearing_deg, circular_mean_deg, wrap180
from geomagnav.sim.observation import Command, Destination, Element, Observation

__all__ = ["LearnedParams", "PaperParams", "theta_components", "AttentionDR", "AttentionDRPaper", "TALSTMOnly", "LSTMNoAttention", "MLEGate", "Predictor", "load_predictor"]

NO_ATTENTION_STEM = "model-no-attention"
PAPER_STEM = "model-paper"


def theta_components(objective: tuple[Element, ...]) -> tuple[Element, ...]:
    """The elements of S that θ' solves eq 7 on by default, for a mission's objective elements.

    The measured vector (Bx, By, Bz) where the objective has all three, else the objective's
    elements. D, I, H and F are functions of the vector and add no information of their own;
    under eq 8's weights 1/|S_0 − S_d| (``gradient_weighting = "objective"``) the elements that
    barely change over the leg, often D or I, dominate the least squares, and their
    linearisation far from the destination can point the step towards another place with the
    same D and I.
    """
    return VECTOR if set(VECTOR) <= set(objective) else tuple(objective)


class Predictor:
    """A loaded TA-LSTM ready for one-window inference: the anchor frame (if the model uses it),
    normalisation, eq 23-31 by the compiled kernel of `geomagnav.learning._ta_lstm_kernel`, outputs
    in degrees and km (see `__call__`)."""

    def __init__(self, state, meta):
        """``state``: the network's weights by parameter name (`geomagnav.learning.io.load_weights`,
        or a `TALSTM`'s ``state_dict()``); ``meta`` its `ModelMeta`."""
        from geomagnav.learning import _ta_lstm_kernel

        self.meta = meta
        self.window = meta.window
        cfg = meta.config
        self.padded = cfg.data.pad  # trained on the first T steps of a leg (front-padded windows)
        self.signature = tuple(cfg.data.signature)  # the two elements of the signature features
        self.heading_inputs = cfg.heading_inputs
        self._km_per_unit = cfg.displacement_scale_km if cfg.target == "displacement" else math.nan
        self.anchor_frame = cfg.frame == "anchor"
        # mirroring is defined where every input is an anchor-frame vector or a scalar
        self.mirrorable = self.anchor_frame and set(meta.features) <= REGION_FREE
        self._forward = _ta_lstm_kernel.forward
        self._attention = bool(meta.attention)
        self._weights = _ta_lstm_kernel.kernel_weights(state)

    def __call__(self, x: np.ndarray, y: np.ndarray, mirror_average: bool = False):
        """(headings (T,) deg, alpha diagonal (T,), beta of the last decoder step (T,), distance to
        go (T,) km, NaN for heading-trained models) for raw features ``x`` (T, F) and headings ``y``.

        ``mirror_average`` (`mirrorable` models only: anchor frame, region-free inputs): the mean
        of the outputs for the window and for its mirror image across the anchor's line,
        mirrored back,

            u = ½ (f(x) + M f(M x)),   M = diag(1, −1) on each (along, across) pair,

        which makes the prediction mirror-equivariant: a window with no preferred side (Δ on the
        anchor's line, the track along it) gives a heading along the anchor's line, whatever
        side the network's fit leans to.
        """
        if mirror_average and not self.mirrorable:
            raise ValueError("mirror_average needs a model whose inputs are region-free, in the anchor frame")
        x = np.asarray(x, float)
        phi, km = 0.0, self._km_per_unit
        if self.anchor_frame:
            xf, phis, rhos = anchor_frame(x[None], self.meta.features)
            x, phi, km = xf[0], float(phis[0]), float(rhos[0])
        y = np.radians(np.asarray(y, float)) if self.heading_inputs else np.full(len(y), math.nan)
        u, a, b = self._run(x, y)
        if mirror_average:
            um, am, bm = self._run(mirror_across(x, self.meta.features), np.radians(2.0 * phi) - y)  # headings about φ
            u = np.stack(((u[:, 0] - um[:, 0]) / 2.0, (u[:, 1] + um[:, 1]) / 2.0), axis=-1)
            a, b = (a + am) / 2.0, (b + bm) / 2.0
        headings = (np.degrees(np.arctan2(u[:, 0], u[:, 1])) + phi) % 360.0
        return headings, np.diagonal(a).copy(), b[-1].copy(), np.hypot(u[:, 0], u[:, 1]) * km

    def _run(self, x: np.ndarray, y: np.ndarray):
        """Eq 23-31 on normalised features ``x`` (T, F) and headings ``y`` (T,) rad (NaN: none):
        outputs u (T, 2) = (across or east, along or north), α (T, T), β (T, T)."""
        yu = np.nan_to_num(np.stack((np.sin(y), np.cos(y)), axis=-1), nan=0.0)  # NaN: the zero vector
        return self._forward(np.ascontiguousarray(self.meta.normalise(x), dtype=float), yu,
                             self._attention, *self._weights)

    def in_range(self, x: np.ndarray) -> bool:
        """Whether every raw feature of the window ``x`` (T, F) lies in the training inputs'
        [min, max] (`ModelMeta.input_min`, `input_max`); a model without ranges accepts all."""
        lo, hi = self.meta.input_min, self.meta.input_max
        return lo is None or bool(np.all((x >= lo) & (x <= hi)))


@lru_cache(maxsize=8)
def load_predictor(directory: str | None, stem: str = "model") -> Predictor:
    """Load a model directory once per process (None → the shipped default)."""
    from geomagnav.learning.io import load_weights

    return Predictor(*load_weights(directory, stem=stem))


class LearnedParams(NavigatorParams):
    """``[methods.<name>]`` of the learned navigators (each key's meaning: its description).

    ``trust_gate`` reads `geomagnav.learning.data.DestinationTrack`; the bent approach's geometry
    (positions from eq 7's step Δ) is `bend_heading`. ``approach = "bend"`` helps on paper-clean,
    not on random missions (``benchmarks/bench_approach.py``; docs/results.md, "The final
    approach"), so it is off by default.
    """

    model: str | None = Field(
        None, description="Directory of the model files (a path, relative to the scenario file, or to "
                          "the working directory for a shipped scenario given by name); unset = the "
                          "models shipped with the package.", json_schema_extra={"path": True})
    prediction: Literal["step", "window"] = Field(
        "step", description="\"step\": predict from a sliding window every step (stride 1) and "
                            "steer its first heading; \"window\": predict every T steps and steer "
                            "the window's k-th heading, as printed.")
    calibration_window: int | None = Field(
        default=None, ge=1,
        description="Steps averaged in the error e of eq 33; unset = the model's training setting "
                    "(T unless configured).")
    gradient_window: int = Field(default=2, ge=2, description="Moves in the eq 6 fit of the θ' "
                                                              "estimator, as in gradient-2d.")
    gradient_components: tuple[Element, ...] | None = Field(
        None, description="Elements of S in θ' (eq 5 uses D, I), solved by weighted least squares; "
                          "unset = the measured vector (Bx, By, Bz) where the mission's objective (eq 8) "
                          "has all three, else the objective's elements (`theta_components`).")
    gradient_weighting: Literal["objective", "noise"] = Field(
        "noise", description="Eq 7's least-squares weights in θ': \"noise\", each element's error in nT of "
                             "the measured vector (`geomagnav.navigators.gradient.noise_weights`: the "
                             "maximum-likelihood step under isotropic magnetometer noise); \"objective\", "
                             "eq 8's 1/|S_0 − S_d|, which favour the elements that change least over the leg.")
    gradient_update: Literal["secant", "broyden"] = Field(
        "broyden", description="How J is updated: \"secant\" (eq 6 over the last moves) or "
                               "\"broyden\" (the relaxed rank-one update after every move).")
    gradient_damping: float = Field(
        default=0.25, gt=0, le=1,
        description="η of the relaxed Broyden update (gradient_update = \"broyden\"), a memory of "
                    "about 1/η moves (1: the plain secant update).")
    gradient_quiet_damping: float | None = Field(
        default=None, gt=0, le=1,
        description="η of the update where the innovation is noise-like (not beyond 3 robust scales "
                    "on one side two moves in a row); unset: always gradient_damping.")
    restore_across: Literal["off", "features", "both"] = Field(
        "both", description="Where J is irregular only across the last move (an anomaly's gradient "
                           "left there by the last turn), take that part from the last regular J "
                           "(`geomagnav.navigators.gradient.AcrossRestorer`): \"features\" in the network "
                           "inputs' estimator, \"both\" also in θ'; the survey never does it.")
    min_angle_deg: float = Field(default=20.0, gt=0, lt=90,
                                 description="Eq 6 move spread of the θ' estimator, deg, as in "
                                             "gradient-2d.")
    one_sided: bool | None = Field(
        None, description="true: η = 1 while e <= μ; false: eq 34 as printed; unset = the model's "
                          "setting.")
    fixed_eta: float | None = Field(
        default=None, ge=0, le=1,
        description="Steer with this η instead of eq 34's (the calibration runs use 1: fly θ' "
                    "while the predictor watches); unset = eq 34.")
    probes: Literal["north-east", "straddle", "meridian"] | None = Field(
        None,
        description="unset: the probes the model's survey flew (its sidecar's data.probes); "
                    "\"north-east\": Algorithm 1's probes θ1 = 0, θ2 = 90; \"straddle\": θ̄_0 ∓ "
                    "probe_spread_deg around the network's first prediction (needs a model "
                    "trained with pad); \"meridian\": ∓ probe_spread_deg around the magnetic "
                    "meridian towards the destination's inclination "
                    "(`geomagnav.navigators.gradient.meridian_heading`). The last two make way "
                    "while they give J.")
    probe_spread_deg: float | None = Field(default=None, gt=0, lt=90,
                                           description="Half the angle between the straddle or meridian "
                                                       "probes, deg; unset: the model's survey's.")
    warmup_steps: int = Field(
        default=5, ge=0,
        description="η = 1 (θ' steers) while the network has fewer than this many records in its "
                    "window, unless the trust gate says the field is not regular: a network that "
                    "predicts from a front-padded window is least accurate there, and eq 34 would "
                    "read its disagreement as an anomaly (0: eq 34 from the first prediction); again "
                    "where a hold ends (rewarm_after_hold).")
    trust_gate: bool = Field(
        True, description="η = 0 (the network steers) at a step whose Δ the destination track did "
                          "not accept: a gradient above the main field's, or a Δ that disagrees "
                          "with the dead-reckoned destination (only models with region-free "
                          "inputs keep that track; for the others it has no effect).")
    track_innovation_gate: bool = Field(
        True, description="The destination track also ignores Δ where the features' estimator's "
                          "innovation ν = ΔS − J·Δp lies beyond 3 robust scales of its noise on "
                          "the same side two moves in a row (`geomagnav.navigators.gradient."
                          "InnovationGate`): a field that bends, as an anomaly's does before its "
                          "gradient exceeds the main field's bound; the survey never does it.")
    track_weighting: Literal["constant", "distance"] = Field(
        "distance",
        description="\"distance\": the destination track weighs each implied destination "
                    "p_k + Δ_k by its inverse variance, its spread (track_spread·|Δ_k| + 2 km) / "
                    "(1 − ρ_k) (eq 7's linearisation errs more far from the destination; ρ_k the "
                    "share of the signature error Δ_k leaves unexplained), and also admits one "
                    "within 3 of P̂'s own spreads (`geomagnav.learning.data.DestinationTrack`); "
                    "\"constant\": a weight of 0.2, the survey's rule.")
    track_spread: float = Field(
        0.1, gt=0, le=1, description="The spread of an implied destination per km of |Δ_k| "
                                     "(track_weighting = \"distance\").")
    track_rewind: int = Field(
        3, ge=0,
        description="Where the field turns irregular, undo the destination track's moves at "
                    "the last this many regular steps before it (an anomaly's field bends "
                    "before its gradient exceeds the main field's bound); 0: none, as in the survey.")
    track_source: Literal["features", "theta"] = Field(
        "theta", description="Whose eq 7 step Δ_k feeds the destination track and the mid-leg re-probe "
                             "rule: \"theta\", θ''s (gradient_components, gradient_weighting; the "
                             "features' Δ where θ' has none or probes); \"features\", the network "
                             "inputs' estimator (the objective's elements under eq 8's weights), as in "
                             "the survey. The network's delta input is the features' Δ either way.")
    reprobe_unexplained: float = Field(
        0.4, gt=0, le=1,
        description="Probe again, once per leg, where eq 7's step leaves more than this share ρ "
                    "of the signature error unexplained (`geomagnav.navigators.gradient."
                    "GradientHeadingEstimator.unexplained`) at 3 regular steps in a row whose Δ "
                    "the destination track accepted, more than 40 km out: the relaxed Broyden "
                    "update corrects J only along the moves, so across a straight track J stays "
                    "what the probes measured, and a wrong J there gives implied destinations "
                    "that agree with each other but not with the field. The vehicle turns 90° "
                    "from its last move and eq 6 over the two moves gives J afresh, for θ' and "
                    "the features; 1: never (ρ ≤ 1), as in the survey.")
    hold_until_regular: bool = Field(
        True, description="Hold the last move's heading while the leg has had no regular step "
                          "(it started inside an anomaly: J, Δ and the destination track are the "
                          "anomaly's, so neither θ' nor the network has anything to steer by); "
                          "only with restore_across = \"both\", whose re-probe of θ' ends the hold "
                          "once the field along the track is regular, and only for models with "
                          "region-free inputs, which keep the track.")
    rewarm_after_hold: bool = Field(
        True, description="Where a hold (hold_until_regular) ends, θ' steers again (η = 1) for the next "
                          "warmup_steps records, as at the start of a leg: the network's window still holds "
                          "the anomaly's records, and eq 34 reads its disagreement with θ' there as an "
                          "anomaly; false: eq 34 from the hold's end.")
    refute_estimate: bool = Field(
        True, description="Where the trust gate has closed (η = 0) and the network's predicted distance "
                          "to go is under the last move, the vehicle has reached the destination track's "
                          "P̂ without meeting the destination's signature: P̂ is wrong, and the network, "
                          "which steers towards it, points back. θ' steers (η = 1) from there until the "
                          "track accepts a Δ again; false: the network steers (only models with a "
                          "displacement target predict a distance to go).")
    contradiction_deg: float = Field(
        90.0, gt=0, le=180,
        description="θ' steers (η = 1; the diagnostic contradicts = 1) at a step whose Δ the destination track "
                    "accepted, more than contradiction_km from its P̂, where the network's heading lies "
                    "more than this far (deg) from P̂'s bearing: each input is within the training range, "
                    "but together they are not what the network was trained on, and it steers against the "
                    "estimate its own anchor input carries; eq 34 would read the disagreement with θ' as an "
                    "anomaly and follow the network. 180: never (eq 34 decides).")
    contradiction_km: float = Field(25.0, ge=0, description="See contradiction_deg: the least distance "
                                                            "from P̂, km, where the rule acts.")
    fallback_track: bool = Field(
        True, description="At a step whose inputs lie outside the training range (no prediction, θ' steers: "
                          "the diagnostic fallback = 1) and whose Δ the destination track did not accept, "
                          "steer towards the track's P̂ instead: θ' means nothing there (trust_gate), and P̂ is "
                          "what the network would steer towards (only models with region-free inputs keep the "
                          "track); false: θ' at every such step.")
    mirror_average: bool = Field(
        True, description="Average the network's prediction with that for the window's mirror image "
                          "across the anchor's line, mirrored back (`Predictor.__call__`), so that it "
                          "leans to neither side of the dead-reckoned destination where nothing in "
                          "the inputs says which; only for models whose inputs are all region-free "
                          "and in the anchor frame (ignored for the others).")
    approach: Literal["straight", "bend"] = Field(
        "straight",
        description="\"straight\": steer the fused heading to the end; \"bend\": from 3x to go "
                    "along the leg, while θ' is trusted (η = 1), steer to a via point x back from "
                    "the destination and x·tan(approach_angle_deg) to the side, so the stopping "
                    "set F <= ε (eq 10) is entered at an angle to the leg line.")
    approach_angle_deg: float = Field(default=20.0, gt=0, lt=90,
                                      description="Angle to the leg line of a bent approach, deg.")
    approach_radii: float = Field(default=2.0, gt=0,
                                  description="x of a bent approach: this many stopping radii "
                                              "(ε·L, √ε·L for mse; L the leg's length) back from "
                                              "the destination.")


class _Learned(Navigator):
    """Algorithm 1 loop shared by the learned navigators (see the module docstring)."""

    Params = LearnedParams
    stem: ClassVar[str] = "model"
    use_network: ClassVar[bool] = True
    fuse: ClassVar[bool] = True

    def __init__(self, params=None, rng=None, predictor: Predictor | None = None):
        super().__init__(params, rng)
        p = self.params
        self.predictor = predictor if predictor is not None else load_predictor(p.model, self.stem)
        meta = self.predictor.meta
        self.T = meta.window
        self.error_model = meta.error_model if self.use_network else meta.hold_error_model
        if self.fuse and p.fixed_eta is None and self.error_model is None:
            raise ModelFileError(f"model {p.model or 'default'} has no hold-course calibration for {self.name}")
        if self.error_model is not None and p.one_sided is not None:
            self.error_model = replace(self.error_model, one_sided=p.one_sided)
        self.estimator: GradientHeadingEstimator | None = None
        self.holds = p.hold_until_regular and p.restore_across == "both"  # without the re-probe a hold never ends
        self.mirror_average = p.mirror_average and self.predictor.mirrorable
        # `contradiction_deg` acts only where eq 34 decides η and the network has a P̂ to contradict
        self.checks_contradiction = (self.fuse and self.use_network and p.fixed_eta is None and p.contradiction_deg < 180.0
                                     and "anchor" in self.predictor.meta.features)
        self.cal_window = p.calibration_window or meta.config.calibration_window or self.T
        survey = meta.config.data
        self.probes = p.probes or survey.probes
        self.probe_spread_deg = p.probe_spread_deg or survey.probe_spread_deg
        self.straddle = self.probes == "straddle" and self.use_network
        self.predicts_from_start = self.predictor.padded and self.use_network
        if self.straddle and not self.predictor.padded:
            raise ModelFileError(f"model {p.model or 'default'} was trained without pad; "
                                 f"{self.name} needs probes = 'north-east' or 'meridian'")
        if self.straddle and self.predictor.anchor_frame:
            raise ModelFileError(f"model {p.model or 'default'} reads the field only after the probes (region-free inputs); "
                                 f"{self.name} needs probes = 'north-east' or 'meridian'")

    def reset(self, destination: Destination, first_observation: Observation) -> None:
        p = self.params
        components = p.gradient_components or theta_components(destination.components)
        if self.estimator is None or self.estimator.components != tuple(components):
            self.estimator = GradientHeadingEstimator(components, p.gradient_window, p.min_angle_deg, p.gradient_update,
                                                      damping=p.gradient_damping,
                                                      quiet_damping=p.gradient_quiet_damping,
                                                      restore_across=p.restore_across == "both",
                                                      weighting=p.gradient_weighting)
        self.estimator.reset(destination)
        self.refuted = False  # the leg's P̂ was reached without the signature (`refute_estimate`)
        self.held = False  # the hold is acting (`hold_until_regular`)
        self.warm_from = 0  # records before the warm-up: 0, or those at a hold's end (`rewarm_after_hold`)
        self.bend = _Bend(destination, self.params) if self.params.approach == "bend" else None
        self.features = FeatureBuilder(self.predictor.meta.features, destination, first_observation, self.predictor.signature,
                                       restore_across=p.restore_across != "off",
                                       innovation_gate=p.track_innovation_gate, track_rewind=p.track_rewind,
                                       track_spread=p.track_spread if p.track_weighting == "distance" else None,
                                       reprobe_unexplained=p.reprobe_unexplained,
                                       track_estimator=self.estimator if p.track_source == "theta" else None)
        self.x0 = self.features(first_observation)
        self.xs: deque = deque(maxlen=self.T)
        self.ys: deque = deque(maxlen=self.T)
        self.diffs: deque = deque(maxlen=self.cal_window)
        self.window_pred: np.ndarray | None = None
        self.window_age = 0
        if self.straddle:
            self.estimator.probe_headings = probes_about(self._predict()[0], self.probe_spread_deg)
            self.window_pred = None
        else:
            self.estimator.probe_headings = probe_headings(self.probes, self.probe_spread_deg,
                                                           first_observation.measured, destination.signature)

    def _window(self) -> tuple[np.ndarray, np.ndarray]:
        """The last T records, front-padded with x_0 and no heading while fewer exist."""
        xs, ys = list(self.xs), list(self.ys)
        missing = self.T - len(xs)
        return np.asarray([self.x0] * missing + xs), np.asarray([math.nan] * missing + ys, float)

    def _predict(self, window: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, dict]:
        """θ̄ (eq 31) and its diagnostics, from ``window`` (default `_window`)."""
        if not self.use_network:
            return circular_mean_deg(list(self.ys)), {}
        if self.params.prediction == "window" and self.window_pred is not None and self.window_age < self.T:
            theta = float(self.window_pred[self.window_age])
            togo = float(self.window_togo[self.window_age])
            self.window_age += 1
            return theta, {"togo_km": togo}
        x, y = window if window is not None else self._window()
        headings, alpha, beta, togo = self.predictor(x, y, mirror_average=self.mirror_average)
        self.window_pred, self.window_age = headings, 1
        self.window_togo = togo
        diag = {"togo_km": float(self.window_togo[0])}
        diag.update({f"alpha_{i + 1:02d}": float(v) for i, v in enumerate(alpha)})
        diag.update({f"beta_{i + 1:02d}": float(v) for i, v in enumerate(beta)})
        return float(headings[0]), diag

    def step(self, observation: Observation) -> Command:
        command = self._fused(observation)
        f = self.features
        if self.holds and f.unanchored and not self.estimator.probing and math.isfinite(observation.last_heading_deg):
            # the features' estimator probing again (θ''s, with other settings, may not): its probe turn
            theta = f.estimator.theta if f.estimator.probing else observation.last_heading_deg
            self.held = True
            return Command(theta, diagnostics={**command.diagnostics, "hold": 1.0})
        return command

    def _fused(self, observation: Observation) -> Command:
        """Algorithm 1's heading for ``observation``: the probes, then eq 35's fusion."""
        theta_c = self.estimator.update(observation)  # θ', eq 5-7 (probes first)
        x = self.features(observation)
        self.refuted = self.refuted and not self.features.trusted
        if observation.k >= 1:
            self.xs.append(x)
            self.ys.append(observation.last_heading_deg)
        if self.held and not self.features.unanchored:
            self.held = False  # the hold has ended: the network's window holds the anomaly's records
            self.warm_from = len(self.xs) if self.params.rewarm_after_hold else 0
        if self.features.reprobe_started:
            self.estimator.reprobe()  # θ''s J is the same probes' across the track
        if self.features.reprobing:
            theta = self.features.estimator.theta
            return Command(theta, diagnostics={"theta_calc": theta_c, "eta": math.nan, "reprobe": 1.0})
        ready = len(self.xs) >= self.T or self.predicts_from_start
        if not ready or self.estimator.probing:
            return Command(theta_c, diagnostics={"theta_calc": theta_c, "eta": math.nan})
        window = self._window() if self.use_network else None
        if window is not None and not self.predictor.in_range(window[0]):
            # inputs outside the training range: no prediction, θ' steers (η = 1), counted; where the track
            # refused Δ, θ' means nothing (`trust_gate`) and P̂, the network's own anchor, stands in for it
            to_estimate = self.features.to_estimate
            theta = (bearing_deg(*to_estimate) if self.params.fallback_track and to_estimate is not None
                     and not self.features.trusted else theta_c)
            return Command(theta, diagnostics={"theta_calc": theta_c, "eta": 1.0, "fallback": 1.0})
        theta_p, diag = self._predict(window)  # θ̄, eq 31
        if self._contradicts(theta_p):
            # the network heads against its own P̂: θ' steers, and eq 33 never sees the step
            return Command(theta_c, diagnostics={**diag, "theta_calc": theta_c, "theta_pred": theta_p, "eta": 1.0,
                                                 "contradicts": 1.0})
        self.diffs.append((theta_c, theta_p))
        error = window_error([d[0] for d in self.diffs], [d[1] for d in self.diffs])  # eq 33
        if not self.fuse:
            eta = 0.0
        elif self.params.fixed_eta is not None:
            eta = self.params.fixed_eta
        elif self.params.trust_gate and self.use_network and not self.features.trusted:
            # Δ is no main field's, or disagrees with the dead-reckoned destination: θ' means nothing,
            # unless the vehicle has reached P̂ without the signature: then P̂ means less
            self.refuted = self.refuted or (self.params.refute_estimate
                                            and diag.get("togo_km", math.nan) < observation.last_distance_m / 1000.0)
            eta = 1.0 if self.refuted else 0.0
            if self.refuted:
                diag["refuted"] = 1.0
        elif len(self.xs) - self.warm_from < self.params.warmup_steps:
            eta = 1.0  # the leg's first records (a padded window), or a hold's: θ' steers
        else:
            eta = anomaly_weight(error, self.error_model, diag.get("togo_km", math.nan))  # eq 34
        theta = fuse_headings(theta_c, theta_p, eta)  # eq 35
        diag.update({"theta_calc": theta_c, "theta_pred": theta_p, "error": error, "eta": eta})
        if self.bend is not None:
            theta = self.bend(theta, self.estimator.delta, eta >= 1.0, observation.last_distance_m, diag)
        return Command(theta, diagnostics=diag)

    def _contradicts(self, theta_p: float) -> bool:
        """Whether the network's heading ``theta_p`` contradicts the destination track's P̂ at a
        trusted step (`LearnedParams.contradiction_deg`)."""
        to_estimate = self.features.to_estimate
        if not self.checks_contradiction or to_estimate is None or not self.features.trusted:
            return False
        if math.hypot(*to_estimate) <= self.params.contradiction_km:
            return False
        return abs(wrap180(theta_p - bearing_deg(*to_estimate))) > self.params.contradiction_deg


def bend_heading(delta_ne, leg_deg: float, via_km: float, angle_deg: float, side: float) -> float:
    """Heading (deg) from the vehicle to the via point of a bent approach.

    With Δ = (north, east) km the vehicle → destination displacement, û the unit leg direction
    (bearing ``leg_deg``) and n̂ = û turned 90° clockwise, the via point lies x = ``via_km`` back
    along the leg from the destination and h = x·tan(``angle_deg``) to the ``side`` (±1) of the leg
    line: the vehicle steers Δ − x·û + side·h·n̂, and from the via point on the final leg meets
    the leg line at ``angle_deg``.
    """
    return bearing_deg(*_to_via(delta_ne, *_leg_basis(leg_deg), via_km, angle_deg, side))


def _leg_basis(leg_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(û, n̂): the unit leg direction of bearing ``leg_deg`` and it turned 90° clockwise, (north, east)."""
    b = math.radians(leg_deg)
    return np.array([math.cos(b), math.sin(b)]), np.array([-math.sin(b), math.cos(b)])


def _to_via(delta_ne, u: np.ndarray, n: np.ndarray, via_km: float, angle_deg: float, side: float) -> np.ndarray:
    """The (north, east) vector from the vehicle to the via point of `bend_heading`, km."""
    return np.asarray(delta_ne, float) - via_km * u + side * via_km * math.tan(math.radians(angle_deg)) * n


class _Bend:
    """State of one leg's bent approach (``LearnedParams.approach = "bend"``).

    The stopping set F ≤ ε is elongated along the leg: eq 8 scales each component by its change
    over the leg, so along the leg all F_i fall alike and the set reaches r = ε·L out (√ε·L for
    the ``mse`` measure), while across it the components that barely change over the leg grow
    fast (paper-clean: 8.2 km along, 1.2 km across; docs/results.md, "The stopping set"). A straight approach stops
    near r; entering at an angle stops closer. The leg direction and length L are eq 7's first
    step Δ after the probes. The bend starts at 3x to go (where eq 7's linear model is good)
    and ends at the via point (within 1.5 moves of it) or x to go.
    """

    def __init__(self, destination: Destination, params: LearnedParams):
        self.eps = destination.epsilon if destination.measure == "rms" else math.sqrt(destination.epsilon)
        self.angle, self.radii = params.approach_angle_deg, params.approach_radii
        self.leg_deg = self.via_km = self.side = None
        self.done = False

    def __call__(self, theta: float, delta_m, trusted: bool, step_m: float, diag: dict) -> float:
        if self.done or delta_m is None or not trusted:  # Δ is only trusted where θ' is (η = 1)
            return theta
        d = np.asarray(delta_m, float) / 1000.0
        if self.leg_deg is None:
            self.leg_deg = bearing_deg(*d)
            self.u, self.n = _leg_basis(self.leg_deg)
            self.via_km = self.radii * self.eps * float(np.hypot(*d))
        along = float(d @ self.u)
        if along <= self.via_km or (self.side is not None and np.hypot(
                *_to_via(d, self.u, self.n, self.via_km, self.angle, self.side)) <= 1.5e-3 * step_m):
            self.done = True
            return theta
        if along > 3.0 * self.via_km:
            return theta
        if self.side is None:
            self.side = -1.0 if d @ self.n > 0 else 1.0  # the vehicle's own side of the leg line
        diag["bend"] = 1.0
        return bearing_deg(*_to_via(d, self.u, self.n, self.via_km, self.angle, self.side))  # `bend_heading`


class AttentionDR(_Learned):
    """Attention-DR (Algorithm 1): TA-LSTM prediction fused with θ' by the MLE weight η."""

    name = "attention-dr"


class PaperParams(LearnedParams):
    """``[methods.attention-dr-paper]``: `LearnedParams` with the printed method's defaults:
    Algorithm 1's probes θ1 = 0, θ2 = 90, θ' of eq 5-7 on (D, I) by eq 6's secant, a prediction
    every T steps (eq 19's windows), eq 34 from the first prediction, J as measured (no
    `AcrossRestorer`), no course held, no innovation gate, no re-probe mid-leg, the survey's
    destination track, the model ``model-paper`` (eq 18-22 inputs, heading target; eq 34
    two-sided from its sidecar)."""

    prediction: Literal["step", "window"] = Field(
        "window", description=LearnedParams.model_fields["prediction"].description)
    gradient_components: tuple[Element, ...] | None = Field(
        ("D", "I"), description=LearnedParams.model_fields["gradient_components"].description)
    gradient_weighting: Literal["objective", "noise"] = Field(
        "objective", description=LearnedParams.model_fields["gradient_weighting"].description)
    gradient_update: Literal["secant", "broyden"] = Field(
        "secant", description=LearnedParams.model_fields["gradient_update"].description)
    gradient_damping: float = Field(
        default=1.0, gt=0, le=1, description=LearnedParams.model_fields["gradient_damping"].description)
    probes: Literal["north-east", "straddle", "meridian"] | None = Field(
        "north-east", description=LearnedParams.model_fields["probes"].description)
    warmup_steps: int = Field(
        default=0, ge=0, description=LearnedParams.model_fields["warmup_steps"].description)
    restore_across: Literal["off", "features", "both"] = Field(
        "off", description=LearnedParams.model_fields["restore_across"].description)
    track_innovation_gate: bool = Field(
        False, description=LearnedParams.model_fields["track_innovation_gate"].description)
    hold_until_regular: bool = Field(
        False, description=LearnedParams.model_fields["hold_until_regular"].description)
    track_weighting: Literal["constant", "distance"] = Field(
        "constant", description=LearnedParams.model_fields["track_weighting"].description)
    track_rewind: int = Field(
        0, ge=0, description=LearnedParams.model_fields["track_rewind"].description)
    reprobe_unexplained: float = Field(
        1.0, gt=0, le=1, description=LearnedParams.model_fields["reprobe_unexplained"].description)


class AttentionDRPaper(_Learned):
    """Attention-DR exactly as printed (Algorithm 1 with eq 18-35), trained by the ``paper`` preset."""

    name = "attention-dr-paper"
    Params = PaperParams
    stem = PAPER_STEM


class TALSTMOnly(_Learned):
    """Ablation: steer the TA-LSTM's θ̄ alone (η = 0)."""

    name = "ta-lstm-only"
    fuse = False


class LSTMNoAttention(_Learned):
    """Ablation: attention-dr with a network trained with uniform attention weights."""

    name = "lstm-no-attention"
    stem = NO_ATTENTION_STEM


class MLEGate(_Learned):
    """Ablation: η-blend of θ' with a hold-course predictor instead of the network."""

    name = "mle-gate"
    use_network = False
