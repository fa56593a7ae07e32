"""Saving and loading a trained TA-LSTM without pickle.

A model directory holds ``<stem>.safetensors`` (the weights) and ``<stem>.json`` (the sidecar;
stem ``model`` by default, ``model-no-attention`` for the ablation's network):
architecture, feature names and normalisation, the fitted error model of eq 33-34, the training
config, a hash of the training data, one SHA-256 over the weights file and the rest of the
sidecar (`content_sha256`: an edited, swapped or torn pair is refused), the package version, and
the training domain: the region, leg lengths, field model and epoch the survey was flown in and
the [min, max] of every input feature (`geomagnav.learning.domain`). The sidecar is read into
`Sidecar`, a pydantic model in strict mode (no type is coerced, no unknown key is accepted), its
``config`` into `TrainingConfig`; loading checks all of it and raises `ModelFileError` naming
what does not match.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from geomagnav.core.config import validation_message
from geomagnav.core.errors import ModelFileError
from geomagnav.core.fileio import atomic_write_bytes, package_version
from geomagnav.geo.box import Box
from geomagnav.learning.calibration import ErrorModel
from geomagnav.learning.config import FEATURE_GROUPS, MAX_FEATURES, MAX_HIDDEN, MAX_WINDOW, TrainingConfig

__all__ = ["ModelMeta", "Sidecar", "TrainingDomain", "save_model", "load_model", "default_model_dir",
           "package_version", "model_files", "content_sha256", "read_signed_files", "FORMAT"]

FORMAT = "geomagnav-ta-lstm/1"
M = TypeVar("M", bound=BaseModel)


class _Table(BaseModel):
    """A sidecar table: strict types, unknown keys rejected, frozen (±inf allowed: band edges)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Architecture(_Table):
    n_features: int
    window: int
    hidden: int
    attention: bool


class Normalisation(_Table):
    mean: list[float]
    std: list[float]


class Calibration(_Table):
    """An `ErrorModel` (eq 33-34) as stored."""

    mu: float
    sigma2: float
    n: int
    one_sided: bool = True
    bands: list[tuple[float, float, float, int]] = []
    handover_km: float = 0.0
    navigator_params: dict[str, Any] | None = None

    def error_model(self) -> ErrorModel:
        return ErrorModel(mu=self.mu, sigma2=self.sigma2, n=self.n, one_sided=self.one_sided,
                          bands=tuple(self.bands), handover_km=self.handover_km,
                          navigator_params=self.navigator_params)

    @classmethod
    def of(cls, em: ErrorModel) -> "Calibration":
        return cls.model_validate(em.as_dict(), strict=False)


class InputRange(_Table):
    min: list[float]
    max: list[float]


class TrainingDomain(_Table):
    """Where the survey legs were flown (`geomagnav.learning.domain`): the region and excluded
    boxes (deg), the leg lengths (km), the caution limit on H (nT), the field model and epoch, and
    whether every input feature is region-free."""

    legs: Literal["pairs", "anywhere"]
    region: Box
    exclude: list[Box] = []
    leg_km: tuple[float, float]
    min_h_nt: float = 0.0
    field_model: str
    epoch: float
    region_free: bool = False


class Sidecar(_Table):
    """The JSON sidecar of a model file."""

    format: Literal["geomagnav-ta-lstm/1"]
    package_version: str
    architecture: Architecture
    features: list[Literal[FEATURE_GROUPS]]
    normalisation: Normalisation
    calibration: Calibration
    calibration_hold_course: Calibration | None = None
    config: dict[str, Any]
    data_hash: str
    sha256: str
    metrics: dict[str, Any] = {}
    domain: TrainingDomain | None = None
    input_range: InputRange | None = None


def default_model_dir() -> Path:
    """The trained model shipped with the package."""
    return Path(__file__).with_name("default_model")


@dataclass(frozen=True)
class ModelMeta:
    """Everything besides the weights needed to use a trained model."""

    n_features: int
    window: int
    hidden: int
    attention: bool
    features: tuple[str, ...]
    feature_mean: np.ndarray
    feature_std: np.ndarray
    error_model: ErrorModel
    config: TrainingConfig
    data_hash: str
    metrics: dict[str, Any] = field(default_factory=dict)
    package_version: str = ""
    hold_error_model: ErrorModel | None = None
    input_min: np.ndarray | None = None
    input_max: np.ndarray | None = None
    domain: TrainingDomain | None = None

    def normalise(self, x: np.ndarray) -> np.ndarray:
        return (x - self.feature_mean) / self.feature_std


def model_files(directory: str | Path, stem: str = "model") -> tuple[Path, Path]:
    """(weights, sidecar) paths of model ``stem`` in ``directory``."""
    d = Path(directory)
    return d / f"{stem}.safetensors", d / f"{stem}.json"


def content_sha256(sidecar: dict[str, Any], weights: bytes) -> str:
    """SHA-256 over the weights file's bytes and the canonical JSON of the sidecar without its
    ``sha256`` field: what a model's files must match to load."""
    body = {k: v for k, v in sidecar.items() if k != "sha256"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(weights + b"\0" + text.encode()).hexdigest()


def save_model(directory: str | Path, model, meta: ModelMeta, stem: str = "model") -> Path:
    """Write weights + sidecar into ``directory`` (created if needed); returns the directory."""
    from safetensors.torch import save

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    wp, sp = model_files(d, stem)
    tensors = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    weights = save(tensors, metadata={"format": FORMAT})
    atomic_write_bytes(wp, weights)
    sidecar = {
        "format": FORMAT,
        "package_version": meta.package_version or package_version(),
        "architecture": {"n_features": meta.n_features, "window": meta.window, "hidden": meta.hidden,
                         "attention": meta.attention},
        "features": list(meta.features),
        "normalisation": {"mean": [float(v) for v in meta.feature_mean],
                          "std": [float(v) for v in meta.feature_std]},
        "calibration": meta.error_model.as_dict(),
        "calibration_hold_course": meta.hold_error_model.as_dict() if meta.hold_error_model else None,
        "config": meta.config.model_dump(mode="json"),
        "data_hash": meta.data_hash,
        "metrics": meta.metrics,
        "domain": None if meta.domain is None else meta.domain.model_dump(mode="json"),
        "input_range": None if meta.input_min is None else {"min": [float(v) for v in meta.input_min],
                                                             "max": [float(v) for v in meta.input_max]},
    }
    sidecar["sha256"] = content_sha256(sidecar, weights)
    atomic_write_bytes(sp, (json.dumps(sidecar, indent=2, sort_keys=True) + "\n").encode())
    return d


def read_signed_files(weights_path: Path, sidecar_path: Path, model: type[M], fmt: str,
                      what: str = "model") -> tuple[M, bytes]:
    """The sidecar (parsed as ``model``) and the weights bytes of a pair of files written with
    `content_sha256`: the sidecar's format and the pair's SHA-256 are checked before the
    sidecar is read in strict mode. `ModelFileError` names what is wrong.

    The text is parsed twice: as plain JSON for the hash, then by pydantic's JSON mode, where
    strict mode still fills tuples from arrays.
    """
    try:
        text = sidecar_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ModelFileError(f"{sidecar_path}: {what} sidecar not found") from None
    except IsADirectoryError:
        raise ModelFileError(f"{sidecar_path}: {what} sidecar is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{sidecar_path}: cannot read the {what} sidecar: {exc}") from None
    try:
        head = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"{sidecar_path}: corrupt {what} sidecar: {exc}") from None
    except RecursionError:
        raise ModelFileError(f"{sidecar_path}: corrupt {what} sidecar: nested too deeply") from None
    if not isinstance(head, dict) or head.get("format") != fmt:
        got = head.get("format") if isinstance(head, dict) else None
        raise ModelFileError(f"{sidecar_path}: not a {fmt} sidecar (format={got!r})")
    if "sha256" not in head and "weights_sha256" in head:
        raise ModelFileError(f"{sidecar_path}: written by an older geomagnav (its hash covers the weights "
                             f"only); retrain the {what}")
    try:
        weights = weights_path.read_bytes()
    except FileNotFoundError:
        raise ModelFileError(f"{weights_path}: {what} weights not found") from None
    except OSError as exc:
        raise ModelFileError(f"{weights_path}: cannot read the {what} weights ({exc.strerror or exc})") from None
    if head.get("sha256") != content_sha256(head, weights):
        raise ModelFileError(f"{sidecar_path}: the weights and the sidecar do not match their SHA-256 (one was "
                             f"edited, corrupted or swapped)")
    try:
        return model.model_validate_json(text, strict=True), weights
    except ValidationError as exc:
        raise ModelFileError(f"{sidecar_path}: {what} sidecar: {validation_message(exc)}") from None


def _meta_from_sidecar(side: Sidecar, where: Path) -> ModelMeta:
    arch = side.architecture
    n_features, window, hidden = arch.n_features, arch.window, arch.hidden
    if not (1 <= n_features <= MAX_FEATURES and 2 <= window <= MAX_WINDOW and 1 <= hidden <= MAX_HIDDEN):
        raise ModelFileError(f"{where}: architecture out of range: n_features {n_features} (1..{MAX_FEATURES}), "
                             f"window {window} (2..{MAX_WINDOW}), hidden {hidden} (1..{MAX_HIDDEN})")
    missing = sorted(set(TrainingConfig.model_fields) - set(side.config))
    if missing:
        raise ModelFileError(f"{where}: model sidecar: config lacks {', '.join(missing)}")
    try:
        config = TrainingConfig.model_validate(side.config)
        error_model = side.calibration.error_model()
        hold = side.calibration_hold_course
        hold_model = hold.error_model() if hold is not None else None
    except ValidationError as exc:
        raise ModelFileError(f"{where}: model sidecar: {validation_message(exc, key='config')}") from None
    except ValueError as exc:  # InputError of an ErrorModel
        raise ModelFileError(f"{where}: model sidecar: calibration: {exc}") from None
    mean = np.asarray(side.normalisation.mean, dtype=float)
    std = np.asarray(side.normalisation.std, dtype=float)
    rng = side.input_range
    lo = None if rng is None else np.asarray(rng.min, dtype=float)
    hi = None if rng is None else np.asarray(rng.max, dtype=float)
    if tuple(side.features) != tuple(config.data.features):
        raise ModelFileError(f"{where}: model sidecar: features {side.features} are not the config's "
                             f"{list(config.data.features)}")
    if mean.shape != (n_features,) or std.shape != (n_features,):
        raise ModelFileError(f"{where}: normalisation has {mean.size}/{std.size} values, architecture needs {n_features}")
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(std)) and np.all(std > 0)):
        raise ModelFileError(f"{where}: normalisation must be finite with std > 0")
    if lo is not None and not (lo.shape == hi.shape == (n_features,) and np.all(lo <= hi)):
        raise ModelFileError(f"{where}: input_range needs {n_features} ordered (min, max) values")
    return ModelMeta(n_features=n_features, window=window, hidden=hidden, attention=arch.attention,
                     features=tuple(side.features), feature_mean=mean, feature_std=std,
                     error_model=error_model, config=config, data_hash=side.data_hash,
                     metrics=dict(side.metrics), package_version=side.package_version,
                     hold_error_model=hold_model, input_min=lo, input_max=hi,
                     domain=side.domain)


def load_weights(directory: str | Path | None = None, stem: str = "model") -> tuple[dict[str, np.ndarray], ModelMeta]:
    """Load (float32 weights by `TALSTM` parameter name, ModelMeta) from ``directory`` (None →
    the shipped default) with NumPy alone, for inference without PyTorch.

    Raises ModelFileError when a file is missing or corrupt, the weights do not match the
    sidecar's hash, or a tensor's name, shape or dtype does not match the architecture
    (`geomagnav.learning._ta_lstm_kernel.weight_shapes`), or holds a non-finite value.
    """
    from safetensors import SafetensorError
    from safetensors.numpy import load

    from geomagnav.learning._ta_lstm_kernel import weight_shapes

    wp, sp = model_files(directory if directory is not None else default_model_dir(), stem)
    side, raw = read_signed_files(wp, sp, Sidecar, FORMAT)
    meta = _meta_from_sidecar(side, sp)
    try:
        tensors = load(raw)
    except (SafetensorError, ValueError, RuntimeError) as exc:
        raise ModelFileError(f"{wp}: corrupt safetensors file: {exc}") from None
    except KeyError as exc:  # safetensors.numpy: a dtype NumPy has no type for (BF16, F8_*)
        raise ModelFileError(f"{wp}: a tensor has dtype {exc.args[0]}, architecture needs float32") from None
    expected = weight_shapes(meta.n_features, meta.window, meta.hidden)
    if set(tensors) != set(expected):
        missing, extra = sorted(set(expected) - set(tensors)), sorted(set(tensors) - set(expected))
        raise ModelFileError(f"{wp}: tensor names do not match the architecture (missing {missing}, unexpected {extra})")
    for name, t in tensors.items():
        if t.shape != expected[name] or t.dtype != np.float32:
            raise ModelFileError(f"{wp}: tensor {name} has shape {t.shape} {t.dtype}, "
                                 f"architecture needs {expected[name]} float32")
        if not np.all(np.isfinite(t)):
            raise ModelFileError(f"{wp}: tensor {name} has non-finite values")
    return tensors, meta


def load_model(directory: str | Path | None = None, stem: str = "model"):
    """Load (TALSTM in eval mode, ModelMeta) from ``directory`` (None → the shipped default),
    checked as `load_weights` checks it."""
    import torch

    from geomagnav.learning.ta_lstm import TALSTM

    tensors, meta = load_weights(directory, stem)
    model = TALSTM(meta.n_features, meta.window, meta.hidden, attention=meta.attention)
    model.load_state_dict({name: torch.from_numpy(t.copy()) for name, t in tensors.items()})
    model.eval()
    return model, meta
