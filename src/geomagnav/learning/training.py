"""Seeded, deterministic CPU training of the TA-LSTM (§4.1) and the MLE calibration fit (eq 33-34).

Pipeline (the `geomagnav train` command is `geomagnav.cli.train`): survey missions in the
anomaly-free field (`generate_legs`) → records and windows
(eq 18-22) → split by mission (fit / validation / test, no shared window or step) → feature
normalisation from the fit missions → Adam on the MSE of eq 32 with a piecewise learning-rate
drop → error model N(μ, σ²) of eq 33-34 fitted on the validation missions → model directory.
"""

from __future__ import annotations

import math
import os
import sysconfig
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from pydantic import ValidationError

from geomagnav.core.errors import ConfigError
from geomagnav.core.workers import default_workers, process_pool
from geomagnav.field import zone_warnings_silenced
from geomagnav.field.field import GeomagneticField
from geomagnav.learning.calibration import ErrorModel, fit_error_mle
from geomagnav.learning.config import REGION_FREE, TrainingConfig
from geomagnav.learning.io import ModelMeta, TrainingDomain
from geomagnav.learning.data import (LegRecords, SurveyNavigator, Windows, data_hash, leg_projection, make_windows,
                                     records_from_trajectory, sample_legs, split_missions, to_anchor_frame)
from geomagnav.navigators.gradient import GradientHeadingEstimator
from geomagnav.sim.mission import MissionSpec, mission_generators, run_mission
from geomagnav.sim.observation import Destination

__all__ = ["CompileWarning", "TrainResult", "generate_legs", "train", "set_determinism", "fit_calibrations", "calibrate",
           "recalibrate", "network_configs", "train_and_save"]


@dataclass(frozen=True)
class TrainResult:
    model: object
    meta: object
    history: list[dict]
    seconds: float
    timings: dict | None = None  # seconds per stage (not in the sidecar: the files stay reproducible)


def training_domain(cfg: TrainingConfig, base_spec: MissionSpec) -> TrainingDomain:
    """Where the survey was flown: the sidecar's ``domain`` (see `geomagnav.learning.domain`)."""
    d = cfg.data
    model = getattr(base_spec.field, "model", None)
    return TrainingDomain.model_validate(
        {"legs": d.legs, "region": d.region, "exclude": list(d.exclude), "leg_km": (d.min_leg_km, d.max_leg_km),
         "min_h_nt": d.min_h_nt, "field_model": getattr(model, "name", type(base_spec.field).__name__),
         "epoch": base_spec.epoch, "region_free": set(d.features) <= REGION_FREE}, strict=False)


def set_determinism(seed: int, threads: int) -> None:
    """Seed torch and make CPU kernels deterministic with a fixed thread count."""
    import torch

    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(threads)


def inductor_cache_dir() -> str:
    """Where torch.compile's build of the network is cached: TORCHINDUCTOR_CACHE_DIR, else
    $XDG_CACHE_HOME/geomagnav/torchinductor (~/.cache/... by default)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.environ.get("TORCHINDUCTOR_CACHE_DIR") or os.path.join(base, "geomagnav", "torchinductor")


def _import_inductor():
    """Import torch's inductor with its build cache at `inductor_cache_dir` (set before the import:
    inductor fixes its directory when first asked), quieting the torch-internal deprecation warning
    that its import of torch.utils.mkldnn raises."""
    if "TORCHINDUCTOR_CACHE_DIR" not in os.environ:
        directory = inductor_cache_dir()
        try:
            os.makedirs(directory, exist_ok=True)
            os.environ["TORCHINDUCTOR_CACHE_DIR"] = directory
        except OSError:
            pass  # an unwritable home: torch's default, under the temporary directory
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import torch._inductor.compile_fx  # noqa: F401
        from torch._inductor import cpp_builder
    return cpp_builder


def compile_unavailable() -> str | None:
    """Why torch.compile cannot build the network here (no C++ compiler, no Python headers), or None."""
    get_cpp_compiler = _import_inductor().get_cpp_compiler
    try:
        get_cpp_compiler()
    except Exception as exc:  # inductor raises its own types for a missing or broken compiler
        return f"no C++ compiler for torch.compile ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
    if not os.path.isfile(os.path.join(sysconfig.get_paths()["include"], "Python.h")):
        return "torch.compile needs the Python headers (Python.h), which are not installed"
    return None


class CompileWarning(UserWarning):
    """``compile = true`` but torch.compile cannot build here: the fit runs eagerly."""


def usable_config(cfg: TrainingConfig) -> TrainingConfig:
    """``cfg``, or with ``compile = false`` (and a CompileWarning) where torch.compile cannot build,
    so the sidecar's config says how the weights were fitted."""
    reason = compile_unavailable() if cfg.compile else None
    if reason is None:
        return cfg
    warnings.warn(f"{reason}; fitting without it (compile = false; slower, other weights than a compiled fit)",
                  CompileWarning, stacklevel=2)
    return cfg.model_copy(update={"compile": False})


def _fit_forward(model, cfg: TrainingConfig) -> Callable:
    """The forward the fit differentiates: (x, y) → the (B, T, 2) output of eq 31, compiled by
    inductor with ``cfg.compile`` (one static-shape graph: every batch has ``cfg.batch_size`` rows)."""
    import torch

    def forward(x, y):
        return model(x, y).unit

    if not cfg.compile:
        return forward
    _import_inductor()
    return torch.compile(forward, dynamic=False)


def _padded(idx, size: int):
    """Batch indices ``idx`` padded to ``size`` rows by repeating the first (their mask is cleared),
    so a compiled forward sees one shape; returns (indices, rows that count)."""
    import torch

    keep = torch.zeros(size, dtype=torch.bool)
    keep[: len(idx)] = True
    return torch.cat((idx, idx[:1].expand(size - len(idx)))), keep


def anomaly_free(spec: MissionSpec) -> MissionSpec:
    """The spec with the field's anomalies removed (training is in the anomaly-free field)."""
    field = spec.field
    if isinstance(field, GeomagneticField):
        field = GeomagneticField(field.model)
    return replace(spec, field=field)


def generate_legs(cfg: TrainingConfig, base_spec: MissionSpec, progress: bool = False, workers: int | None = None
                  ) -> list[LegRecords]:
    """Fly ``cfg.data.n_missions`` survey legs (seeded from ``cfg.seed``) and return their records,
    with the calculated heading θ' (eq 7) replayed along each leg by the gradient estimator.

    Every random draw is made first, in order, from the config's seed; the legs are then flown
    by ``workers`` forked processes (None: one per CPU), each leg from its own seed, so the
    records are the same for any number of workers."""
    from tqdm import tqdm

    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 0x5EED]))
    spec0 = anomaly_free(base_spec)
    pairs = sample_legs(cfg, spec0.projection, rng, spec0.field, spec0.epoch)
    seeds = rng.integers(0, 2**31 - 1, size=len(pairs))
    eps = (cfg.data.survey_epsilon,) if cfg.data.survey_epsilon else spec0.epsilon[:1]
    plans = []
    for (a, b), seed in zip(pairs, seeds):
        spec = leg_spec(spec0, a, b, cfg.data.legs, epsilon=eps, max_iterations=cfg.data.max_steps)
        if rng.random() < cfg.data.anomaly_fraction:
            spec = replace(spec, field=_random_anomaly_field(spec0.field, a, b, cfg, rng))
        plans.append((spec, int(seed)))
    workers = min(_survey_workers(workers), len(plans))
    bar = dict(total=len(plans), desc="survey missions", disable=not progress, leave=False)
    if workers <= 1:
        return [_fly_survey_leg(cfg.data, *plan) for plan in tqdm(plans, **bar)]
    # forked workers inherit the plans; each leg is flown by index
    with process_pool(workers, "fork", setup=_set_survey, setup_args=(cfg.data, plans)) as pool:
        return list(tqdm(pool.imap(_fly_planned_leg, range(len(plans)), chunksize=8), **bar))


_SURVEY: tuple = ()  # in a survey worker: (DataConfig, [(spec, seed)]) of the legs it may fly


def _set_survey(data, plans) -> None:
    global _SURVEY
    _SURVEY = (data, plans)


def _fly_planned_leg(i: int) -> LegRecords:
    data, plans = _SURVEY
    return _fly_survey_leg(data, *plans[i])


def leg_spec(spec: MissionSpec, a, b, legs: str = "pairs", **changes) -> MissionSpec:
    """``spec`` as the single leg a → b, in the projection `leg_projection` gives it."""
    return replace(spec, start=a, waypoints=(b,), projection=leg_projection(a, b, spec.projection, legs), **changes)


def _survey_workers(requested: int | None) -> int:
    """Worker processes for the survey legs: `default_workers`, or 1 without fork."""
    import multiprocessing as mp

    return default_workers(requested) if "fork" in mp.get_all_start_methods() else 1


def _fly_survey_leg(data, spec: MissionSpec, seed: int) -> LegRecords:
    gens = mission_generators(seed)
    with zone_warnings_silenced():  # a survey leg's excursions may graze a caution zone: data, not a mission
        result = run_mission(spec, SurveyNavigator(data.excursion_deg, data.excursion_corr, gens["navigator"],
                                                   data.probes, data.probe_spread_deg), generators=gens)
    a, b = spec.start, spec.waypoints[0]
    dest = Destination(spec.signature(*b), spec.signature(*a), spec.epsilon[0], spec.components, spec.measure)
    east, north = spec.projection.forward(*b)
    rec = _leg_records(result.trajectory, data.features, dest, data.signature, (float(north), float(east)))
    return replace(rec, leg=(a, b))


def _random_anomaly_field(field, a, b, cfg: TrainingConfig, rng: np.random.Generator):
    """The anomaly-free ``field`` plus one random peaks anomaly (eq 41) centred on the leg a → b."""
    from geomagnav.field.anomalies import anomalies_from_config

    f = float(rng.uniform(0.2, 0.8))
    lat, lon = a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])
    half = 0.5 * float(rng.uniform(*cfg.data.anomaly_size_deg))
    scale = [float(v) for v in rng.uniform(-cfg.data.anomaly_max_nt, cfg.data.anomaly_max_nt, 3)]
    peaks = {"type": "peaks", "lat_range": [lat - half, lat + half], "lon_range": [lon - half, lon + half], "scale": scale}
    return GeomagneticField(field.model, anomalies_from_config([peaks]))


def _leg_records(traj: dict, features, dest: Destination, signature, dest_utm) -> LegRecords:
    from geomagnav.learning.data import observations_from_trajectory

    est = GradientHeadingEstimator()
    est.reset(dest)
    theta_calc = np.array([est.update(o) for o in observations_from_trajectory(traj)])
    return records_from_trajectory(traj, features, dest, theta_calc, signature, dest_utm)


def fit_calibrations(model, meta, spec: MissionSpec, legs_ab, seeds, one_sided: bool, window: int,
                     reached_only: bool = False, bands_km=(), hold_legs_ab=None, legs: str = "pairs",
                     estimator: str = "mle", navigator: str = "attention-dr", hold: bool = True
                     ) -> tuple[ErrorModel, ErrorModel | None]:
    """Error models N(μ, σ²) of eq 33-34 in the regime they are used: each leg is flown in the
    anomaly-free field with η ≡ 1 (steering θ', as where the field is regular) while the
    predictor watches; e of eq 33 is recorded at every step (``reached_only``: only on the
    legs that reach, where θ' itself works), with the predicted distance to go for the
    ``bands_km`` fit, by ``estimator`` (`fit_error_mle`). Returns the models of the network (flown
    by ``navigator``, with its own θ' and prediction schedule, on ``legs_ab``) and of the
    hold-course predictor (mle-gate, one band, on ``hold_legs_ab``, default ``legs_ab``; None
    without ``hold``), each with its navigator's parameters (``navigator_params``)."""
    from geomagnav.core.registry import navigator_class
    from geomagnav.learning.navigators import MLEGate, Predictor

    predictor = Predictor(model.state_dict(), meta)
    fits = []
    runs = [(navigator_class(navigator), legs_ab)]
    if hold:
        runs.append((MLEGate, legs_ab if hold_legs_ab is None else hold_legs_ab))
    for cls, legs in runs:
        errors, togo, miss = [], [], []
        for (a, b), seed in zip(legs, seeds):
            gens = mission_generators(int(seed))
            # probes unset: those of the model's survey, whatever the navigator's default
            nav = cls(cls.Params(fixed_eta=1.0, calibration_window=window, probes=None), gens["navigator"],
                      predictor=predictor)
            leg = leg_spec(spec, a, b, legs, epsilon=spec.epsilon[:1])
            with zone_warnings_silenced():
                result = run_mission(leg, nav, generators=gens)
            if (result.reached or not reached_only) and "diag_error" in result.trajectory:  # absent: leg < T steps
                errors.append(result.trajectory["diag_error"])
                togo.append(result.trajectory.get("diag_togo_km", np.full(len(errors[-1]), np.nan)))
                miss.append(_position_error_km(result.trajectory, leg.projection.forward(*b)))
        if not errors:
            raise ConfigError("no calibration leg gave an eq 33 error (none reached its destination with η = 1, "
                              f"or all were shorter than the window of {window} steps); cannot fit eq 33-34")
        banded = cls.use_network and np.isfinite(np.concatenate(togo)).any()
        bands = bands_km if banded else ()
        miss_km = np.concatenate(miss)
        handover = float(np.percentile(miss_km[np.isfinite(miss_km)], 90)) if banded and np.isfinite(miss_km).any() else 0.0
        fit = fit_error_mle(np.concatenate(errors), one_sided, togo_km=np.concatenate(togo), edges_km=bands,
                            handover_km=handover, estimator=estimator)
        fits.append(replace(fit, navigator_params=nav.params.model_dump(mode="json")))
    return fits[0], fits[1] if hold else None


def calibrate(model, meta, cfg: TrainingConfig, base_spec: MissionSpec, hold_legs_ab=None,
              hold: bool = True) -> tuple[ErrorModel, ErrorModel | None]:
    """Eq 33-34 of a fitted network under ``cfg``'s ``calibration_*`` settings: its legs
    (``calibration_routes = "region"``: fresh legs anywhere in the training region, seeded by
    ``cfg.seed``; ``"validation"``: ``hold_legs_ab``) flown in ``base_spec``'s anomaly-free field
    (`fit_calibrations`); the hold-course model on ``hold_legs_ab``."""
    if cfg.calibration_routes == "region":  # the network's error off its training routes; hold-course has none
        cal_cfg = cfg.model_copy(update={"data": cfg.data.model_copy(update={"exclude": (), "n_missions": cfg.calibration_legs})})
        cal_legs = sample_legs(cal_cfg, base_spec.projection, np.random.default_rng(np.random.SeedSequence([cfg.seed, 0xCA2])),
                               base_spec.field, base_spec.epoch)
    elif hold_legs_ab is None:
        raise ConfigError("calibration_routes = 'validation' needs the survey's validation legs, which a model file "
                          "does not keep: retrain instead")
    else:
        cal_legs = hold_legs_ab
    cal_seeds = np.random.default_rng(np.random.SeedSequence([cfg.seed, 0xCA1])).integers(0, 2**31 - 1, len(cal_legs))
    return fit_calibrations(model, meta, anomaly_free(base_spec), cal_legs, cal_seeds, cfg.calibration_one_sided,
                            cfg.calibration_window or cfg.window, cfg.calibration_reached_only,
                            cfg.calibration_bands_km, hold_legs_ab, cfg.data.legs, cfg.calibration_estimator,
                            cfg.calibration_navigator, hold)


def recalibrate(directory, stem: str, out, navigator: str) -> ModelMeta:
    """Refit the network's eq 33-34 of the saved model ``stem`` in ``directory`` on legs flown by
    another calibration ``navigator`` (`TrainingConfig.calibration_navigator`), and save it as
    ``stem`` in ``out``: the weights, the data hash and the hold-course model (flown by mle-gate
    whatever the navigator) are kept, so the result equals a training with that navigator."""
    from geomagnav.learning.io import load_model, save_model
    from geomagnav.sim.scenario import load_scenario

    model, meta = load_model(directory, stem=stem)
    try:
        cfg = TrainingConfig.model_validate({**meta.config.model_dump(), "calibration_navigator": navigator})
    except ValidationError as e:
        raise ConfigError(f"calibration navigator {navigator!r}: {e.errors()[0]['msg']}") from None
    err_net, _ = calibrate(model, meta, cfg, load_scenario(cfg.data.base_scenario).spec, hold=False)
    meta = replace(meta, config=cfg, error_model=err_net)
    save_model(out, model, meta, stem=stem)
    return meta


def _targets(cfg: TrainingConfig, w):
    """The (M, T, 2) vectors eq 32 compares the outputs with, and the (M, T) mask of known ones."""
    import torch

    from geomagnav.learning.ta_lstm import headings_to_unit

    if cfg.target == "displacement":
        scale = w.frame_km[:, None, None] if cfg.frame == "anchor" else cfg.displacement_scale_km
        vec = torch.as_tensor(w.displacement[..., ::-1] / scale, dtype=torch.float32)  # (east, north)
    else:
        vec = headings_to_unit(torch.as_tensor(w.target, dtype=torch.float32))
    return vec, torch.isfinite(torch.as_tensor(w.target)) & torch.isfinite(vec).all(-1)


def _position_error_km(traj: dict, dest_en) -> np.ndarray:
    """Per reading, |predicted - true| remaining displacement (km) of a displacement network (from
    its diagnostics ``togo_km`` and ``theta_pred``; NaN where it made no prediction)."""
    if "diag_togo_km" not in traj:
        return np.full(len(traj["k"]), np.nan)
    rho, th = traj["diag_togo_km"], np.radians(traj["diag_theta_pred"])
    true_n = (dest_en[1] - traj["truth_north"]) / 1000.0
    true_e = (dest_en[0] - traj["truth_east"]) / 1000.0
    return np.hypot(rho * np.cos(th) - true_n, rho * np.sin(th) - true_e)


def _evaluate(model, cfg: TrainingConfig, X, w, batch: int = 512) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(eq 32 loss, mean absolute wrapped heading error in degrees, absolute heading error and
    distance-to-go (km, NaN if unknown) of each window's first prediction, the one steered in
    navigation) over the windows ``w`` with normalised features ``X``."""
    import torch

    from geomagnav.learning.ta_lstm import headings_to_unit, masked_mse, wrapped_error_deg

    vec, mask = _targets(cfg, w)
    losses, errs, first, n = 0.0, 0.0, [], 0
    with torch.inference_mode():
        for i in range(0, len(X), batch):
            xb = torch.as_tensor(X[i : i + batch], dtype=torch.float32)
            yb = headings_to_unit(torch.as_tensor(w.Y[i : i + batch], dtype=torch.float32))
            tb = torch.as_tensor(w.target[i : i + batch], dtype=torch.float32)
            mb = mask[i : i + batch]
            out = model(xb, yb)
            err = wrapped_error_deg(out.headings, tb).abs()
            losses += float(masked_mse(out.unit, vec[i : i + batch], mb)) * len(xb)
            errs += float(err[mb].mean()) * len(xb)
            first.append(err[:, 0].numpy())
            n += len(xb)
    if not n:
        return math.nan, math.nan, np.zeros(0), np.zeros(0)
    togo = np.hypot(w.displacement[:, 0, 0], w.displacement[:, 0, 1])
    return losses / n, errs / n, np.concatenate(first).astype(float), togo


def _by_distance(err: np.ndarray, togo: np.ndarray, edges=(0.0, 25.0, 100.0, math.inf)) -> dict:
    """Median and p90 of the first-heading error per distance-to-go band (km)."""
    out = {}
    for lo, hi in zip(edges[:-1], edges[1:]):
        e = err[(togo >= lo) & (togo < hi)]
        e = e[np.isfinite(e)]
        if e.size:
            out[f"{lo:g}-{hi:g}"] = {"median": float(np.median(e)), "p90": float(np.percentile(e, 90)), "windows": int(e.size)}
    return out


def mission_split(cfg: TrainingConfig, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fit, validation and test missions of ``n`` survey legs (`split_missions`, seeded)."""
    return split_missions(n, cfg.train_ratio, cfg.validation_share,
                          np.random.default_rng(np.random.SeedSequence([cfg.seed, 0x5B11])))


def training_windows(cfg: TrainingConfig, legs: list[LegRecords], ids, offsets=None,
                     stride: int | None = None) -> Windows:
    """The windows the network is fed from legs ``ids``: T records at ``stride`` (default the
    data's, else T), heading inputs zeroed unless ``cfg.heading_inputs``, in the anchor frame
    when ``cfg.frame`` says so."""
    stride = stride or cfg.data.stride or cfg.window
    w = make_windows(legs, cfg.window, stride, ids, offsets, pad=cfg.data.pad)
    if not cfg.heading_inputs:
        w = replace(w, Y=np.full_like(w.Y, math.nan))  # zero vectors
    return to_anchor_frame(w, cfg.data.features) if cfg.frame == "anchor" else w


def normalisation(cfg: TrainingConfig, legs: list[LegRecords], fit, w_fit: Windows
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Feature mean and std (floored at 1e-6) of what the network is fed over the fit windows
    ``w_fit``, and the range of the fit legs' raw features (with each leg's first), the
    sidecar's input range."""
    allx = np.concatenate([legs[i].x for i in fit])
    fx = w_fit.X.reshape(-1, w_fit.X.shape[-1]) if cfg.frame == "anchor" else allx
    seen = np.concatenate([allx, np.stack([legs[i].x[0] if legs[i].x0 is None else legs[i].x0 for i in fit])])
    return fx.mean(axis=0), np.maximum(fx.std(axis=0), 1e-6), seen.min(axis=0), seen.max(axis=0)


def train(cfg: TrainingConfig, base_spec: MissionSpec, progress: bool = True, legs: list[LegRecords] | None = None,
          workers: int | None = None, on_epoch: Callable[[], None] | None = None) -> TrainResult:
    """Train a TA-LSTM with ``cfg`` on survey missions flown in ``base_spec``'s setting (its
    vehicle, sensors, epoch, model and zone; anomalies removed). Same config → same weights.
    ``on_epoch`` is called after each epoch (progress reporting from a worker process)."""
    import torch
    from tqdm import tqdm

    from geomagnav.learning.io import package_version
    from geomagnav.learning.ta_lstm import TALSTM, headings_to_unit, masked_mse

    t0 = time.perf_counter()
    cfg = usable_config(cfg)
    set_determinism(cfg.seed, cfg.threads)
    if legs is None:
        legs = generate_legs(cfg, base_spec, progress, workers)
    t_data = time.perf_counter()
    T = cfg.window
    stride = cfg.data.stride or T
    fit, val, test = mission_split(cfg, len(legs))

    def windows(ids, offsets=None, stride=None):
        return training_windows(cfg, legs, ids, offsets, stride)

    w_fit, w_val, w_test = (windows(ids) for ids in (fit, val, test))
    if len(w_fit) == 0 or len(w_val) == 0:
        raise ConfigError(f"too few windows to train: {len(w_fit)} fit, {len(w_val)} validation (more or longer missions)")
    mean, std, input_min, input_max = normalisation(cfg, legs, fit, w_fit)
    norm = lambda w: ((w.X - mean) / std).astype(np.float32)  # noqa: E731
    tensors = lambda w: (torch.as_tensor(norm(w)), headings_to_unit(torch.as_tensor(w.Y, dtype=torch.float32)),  # noqa: E731
                         *_targets(cfg, w))
    X, Yu, tgt, mask = tensors(w_fit)

    model = TALSTM(X.shape[-1], T, cfg.hidden, attention=cfg.attention)
    forward = _fit_forward(model, cfg)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, fused=True)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=cfg.lr_drop_period, gamma=cfg.lr_drop_factor)
    gen = torch.Generator().manual_seed(cfg.seed)
    phase_rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 0xF4A5E]))
    history = []
    bar = tqdm(range(cfg.epochs), desc="training TA-LSTM", disable=not progress, leave=False)
    for epoch in bar:
        model.train()
        if cfg.random_phase:
            X, Yu, tgt, mask = tensors(windows(fit, offsets=phase_rng.integers(0, stride, len(fit))))
        perm = torch.randperm(len(X), generator=gen)
        total = 0.0
        for i in range(0, len(X), cfg.batch_size):
            idx = perm[i : i + cfg.batch_size]
            n = len(idx)
            m = mask[idx]
            if cfg.compile and n < cfg.batch_size:
                idx, keep = _padded(idx, cfg.batch_size)
                m = mask[idx] & keep.unsqueeze(1)
            opt.zero_grad()
            loss = masked_mse(forward(X[idx], Yu[idx]), tgt[idx], m)  # eq 32
            loss.backward()
            opt.step()
            total += loss.item() * n
        sched.step()
        model.eval()
        val_loss, val_deg, _, _ = _evaluate(model, cfg, norm(w_val), w_val)
        history.append({"epoch": epoch + 1, "train_loss": total / len(X), "val_loss": val_loss, "val_deg": val_deg,
                        "lr": opt.param_groups[0]["lr"]})
        bar.set_postfix(loss=f"{total / len(X):.4f}", val=f"{val_loss:.4f}")
        if on_epoch is not None:
            on_epoch()
    model.eval()
    t_fit = time.perf_counter()
    meta = ModelMeta(n_features=int(X.shape[-1]), window=T, hidden=cfg.hidden, attention=cfg.attention,
                     features=tuple(cfg.data.features), feature_mean=mean, feature_std=std,
                     error_model=ErrorModel(0.0, 1.0, 0), config=cfg,
                     data_hash=data_hash(legs), package_version=package_version(),
                     input_min=input_min, input_max=input_max, domain=training_domain(cfg, base_spec))
    err_net, err_hold = calibrate(model, meta, cfg, base_spec, [legs[i].leg for i in val[: cfg.calibration_legs]])
    t_cal = time.perf_counter()
    test_loss, test_deg, _, _ = _evaluate(model, cfg, norm(w_test), w_test)
    w_step = windows(test, stride=1)  # every navigation step's window (stride 1)
    first, togo = _evaluate(model, cfg, norm(w_step), w_step)[2:]
    seconds = time.perf_counter() - t0
    metrics = {"windows": {"fit": len(w_fit), "validation": len(w_val), "test": len(w_test)},
               "missions": {"fit": len(fit), "validation": len(val), "test": len(test)},
               "final": history[-1], "test_loss": test_loss, "test_deg": test_deg,
               "test_first_deg": {"median": float(np.median(first)) if len(first) else math.nan,
                                  "p90": float(np.percentile(first, 90)) if len(first) else math.nan,
                                  "windows": len(first)},
               "test_first_deg_by_km_to_go": _by_distance(first, togo),
               }
    meta = replace(meta, error_model=err_net, hold_error_model=err_hold, metrics=metrics)
    timings = {"survey_data": t_data - t0, "fit": t_fit - t_data, "calibration": t_cal - t_fit, "total": seconds}
    return TrainResult(model, meta, history, seconds, timings)


def network_configs(cfg: TrainingConfig, ablation: bool = True, stem: str = "model") -> dict[str, TrainingConfig]:
    """Model-file stem → training config: ``stem`` (``cfg``) and, with ``ablation``, the same
    network with uniform attention (``stem-no-attention``, the lstm-no-attention ablation's)."""
    runs = {stem: cfg}
    if ablation:
        runs[f"{stem}-no-attention"] = cfg.model_copy(update={"attention": False})
    return runs


def train_and_save(cfg: TrainingConfig, base_spec: MissionSpec, out, ablation: bool = True, progress: bool = True,
                   workers: int | None = None, stem: str = "model") -> dict[str, TrainResult]:
    """Train the TA-LSTM (stem ``model``) and, with ``ablation``, the same network with uniform
    attention (stem ``model-no-attention``) on the same survey data; save both into ``out``.

    ``workers`` processes (None: one per CPU) fly the survey legs, then train the networks side
    by side, one per process; the files are the same for any number of workers. Each result's
    timings count the shared survey legs.
    """
    t0 = time.perf_counter()
    cfg = usable_config(cfg)
    legs = generate_legs(cfg, base_spec, progress, workers)
    t_data = time.perf_counter() - t0
    configs = network_configs(cfg, ablation, stem)
    n = min(default_workers(workers), len(configs))
    if n > 1:
        results = _train_in_processes(configs, base_spec, legs, str(out), n, progress)
    else:
        results = {stem: _train_network(stem, c, base_spec, legs, str(out), progress) for stem, c in configs.items()}
    for stem, r in results.items():
        timings = {**r.timings, "survey_data": t_data, "total": r.timings["total"] + t_data}
        results[stem] = replace(r, seconds=timings["total"], timings=timings)
    return results


def _train_network(stem: str, cfg: TrainingConfig, base_spec: MissionSpec, legs: list[LegRecords], out: str,
                   progress: bool = False, on_epoch: Callable[[], None] | None = None) -> TrainResult:
    """Train one network on the survey ``legs`` and save it as ``stem`` in ``out``."""
    from geomagnav.learning.io import save_model

    result = train(cfg, base_spec, progress=progress, legs=legs, on_epoch=on_epoch)
    save_model(out, result.model, result.meta, stem=stem)
    return result


def _train_in_processes(configs: dict[str, TrainingConfig], base_spec: MissionSpec, legs: list[LegRecords],
                        out: str, n: int, progress: bool) -> dict[str, TrainResult]:
    """`_train_network` for each config in ``n`` spawned processes (torch is not fork-safe).
    Workers report each epoch on one pipe (a message is one write, so no lock is needed), so one
    progress bar covers every network."""
    import multiprocessing as mp

    from tqdm import tqdm

    from geomagnav.learning.io import load_model

    epochs, report = mp.get_context("spawn").Pipe(duplex=False)
    results: dict[str, TrainResult] = {}
    with tqdm(total=sum(c.epochs for c in configs.values()), desc=f"training {len(configs)} networks",
              disable=not progress, leave=False) as bar:
        with process_pool(n, "spawn", setup=_set_epoch_report, setup_args=(report,)) as pool:
            pending = {stem: pool.apply_async(_train_worker, (stem, c, base_spec, legs, out))
                       for stem, c in configs.items()}
            while pending:
                ready = pool.wait(pending.values())
                while epochs.poll():
                    epochs.recv_bytes()
                    bar.update()
                for stem in [s for s, r in pending.items() if r in ready]:
                    result = pending.pop(stem).get()  # re-raises a worker's error here
                    results[stem] = replace(result, model=load_model(out, stem=stem)[0])  # the saved file
    report.close()
    epochs.close()
    return {stem: results[stem] for stem in configs}


_EPOCH_REPORT = None  # in a training worker: the pipe its epochs are reported on


def _set_epoch_report(report) -> None:
    global _EPOCH_REPORT
    _EPOCH_REPORT = report


def _train_worker(stem: str, cfg: TrainingConfig, base_spec: MissionSpec, legs: list[LegRecords],
                  out: str) -> TrainResult:
    """Process entry of `_train_in_processes`: train and save one network; the result without
    its model (torch shares tensors by file descriptor), which the parent loads from the file."""
    result = _train_network(stem, cfg, base_spec, legs, out, on_epoch=lambda: _EPOCH_REPORT.send_bytes(b"."))
    return replace(result, model=None)
