"""Model files: safetensors + JSON sidecar, refusing corrupt, mismatched, torn or crafted files.

A model file that is a pickle (or a ``torch.save`` archive, a pickle in a zip) with a payload
that would write a marker file is refused with ModelFileError, even when its sidecar carries
the matching SHA-256, and the payload never runs; a save interrupted between the weights and
the sidecar is refused.
"""

import io as _io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from geomagnav.core.errors import ModelFileError
from geomagnav.learning import io as model_io
from geomagnav.learning.io import content_sha256, default_model_dir, load_model, model_files, save_model


@pytest.fixture(scope="module")
def saved(tmp_path_factory, tiny_result):
    r = tiny_result
    d = tmp_path_factory.mktemp("model")
    save_model(d, r.model, r.meta)
    return d, r


def _copy(saved, tmp_path):
    d, _ = saved
    for p in model_files(d):
        (tmp_path / p.name).write_bytes(p.read_bytes())
    return tmp_path


def test_round_trip_gives_identical_predictions(saved):
    d, r = saved
    model, meta = load_model(d)
    x = torch.randn(2, meta.window, meta.n_features)
    y = torch.randn(2, meta.window, 2)
    torch.testing.assert_close(model(x, y).unit, r.model(x, y).unit, rtol=0, atol=0)
    np.testing.assert_array_equal(meta.feature_mean, r.meta.feature_mean)
    assert meta.error_model == r.meta.error_model and meta.hold_error_model == r.meta.hold_error_model
    assert meta.data_hash == r.meta.data_hash and meta.config == r.meta.config
    side = json.loads(model_files(d)[1].read_text())
    assert side["package_version"] and side["features"] == list(meta.features)


def test_weights_are_safetensors_not_pickle(saved):
    raw = model_files(saved[0])[0].read_bytes()
    n = int.from_bytes(raw[:8], "little")  # safetensors: u64 header length, JSON header, raw tensors
    header = json.loads(raw[8 : 8 + n])
    assert header["__metadata__"]["format"] == "geomagnav-ta-lstm/1" and "V_y.weight" in header


def test_corrupt_weights_are_refused(saved, tmp_path):
    d = _copy(saved, tmp_path)
    w = model_files(d)[0]
    raw = bytearray(w.read_bytes())
    raw[-5] ^= 0xFF
    w.write_bytes(bytes(raw))
    with pytest.raises(ModelFileError, match="SHA-256"):
        load_model(d)


def test_mismatched_sidecar_is_refused(saved, tmp_path):
    d = _copy(saved, tmp_path)
    w, s = model_files(d)
    side = json.loads(s.read_text())

    def write(side):  # re-signed, so the checks behind the hash are reached
        s.write_text(json.dumps({**side, "sha256": content_sha256(side, w.read_bytes())}))

    side["architecture"]["hidden"] = 21
    write(side)
    with pytest.raises(ModelFileError, match="shape"):
        load_model(d)
    side["architecture"]["hidden"] = 20
    side["normalisation"]["std"] = side["normalisation"]["std"][:-1]
    write(side)
    with pytest.raises(ModelFileError, match="normalisation"):
        load_model(d)
    side.pop("calibration")
    write(side)
    with pytest.raises(ModelFileError, match="calibration"):
        load_model(d)
    s.write_text("{not json")
    with pytest.raises(ModelFileError, match="corrupt"):
        load_model(d)
    s.write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(ModelFileError, match="format"):
        load_model(d)


@pytest.mark.parametrize("dtype, name", [(torch.float64, "float64"), (torch.bfloat16, "BF16")])
def test_weights_of_another_dtype_are_refused_by_name(saved, tmp_path, dtype, name):
    from safetensors.torch import save

    d = _copy(saved, tmp_path)
    w, s = model_files(d)
    header_len = int.from_bytes(w.read_bytes()[:8], "little")
    metadata = json.loads(w.read_bytes()[8 : 8 + header_len])["__metadata__"]
    state = {k: v.to(dtype) for k, v in load_model(saved[0])[0].state_dict().items()}
    w.write_bytes(save(state, metadata=metadata))
    side = json.loads(s.read_text())
    s.write_text(json.dumps({**side, "sha256": content_sha256(side, w.read_bytes())}))  # re-signed
    with pytest.raises(ModelFileError, match=f"{name}.*architecture needs .*float32"):
        model_io.load_weights(d)
    with pytest.raises(ModelFileError, match="float32"):
        load_model(d)


def test_missing_files_are_refused(saved, tmp_path):
    with pytest.raises(ModelFileError, match="not found"):
        load_model(tmp_path)
    d = _copy(saved, tmp_path)
    model_files(d)[0].unlink()
    with pytest.raises(ModelFileError, match="weights not found"):
        load_model(d)


def test_shipped_default_models_load():
    model, meta = load_model()
    assert meta.window == 20 and meta.hidden == 20 and meta.attention
    assert meta.config.epochs == 50 and meta.config.learning_rate == 0.005
    ablation, m2 = load_model(default_model_dir(), stem="model-no-attention")
    assert not m2.attention and m2.data_hash == meta.data_hash


class _Payload:
    """Unpickling this calls Path.touch(marker): proof that the file ran code."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def _pickle_bytes(marker: Path) -> bytes:
    return pickle.dumps({"lstm.weight": _Payload(marker)})


def _torch_save_bytes(marker: Path) -> bytes:
    buf = _io.BytesIO()
    torch.save({"lstm.weight": _Payload(marker)}, buf)
    return buf.getvalue()


def _zip_of_pickle(marker: Path) -> bytes:
    buf = _io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("archive/data.pkl", _pickle_bytes(marker))
    return buf.getvalue()


def _plant(directory: Path, weights: bytes) -> None:
    """A copy of the shipped model whose weights are ``weights``, the sidecar's hash updated."""
    shutil.copytree(default_model_dir(), directory)
    wp, sp = model_files(directory)
    wp.write_bytes(weights)
    side = json.loads(sp.read_text())
    side["sha256"] = content_sha256(side, weights)
    sp.write_text(json.dumps(side))


@pytest.mark.parametrize("make", [_pickle_bytes, _torch_save_bytes, _zip_of_pickle])
def test_a_crafted_pickle_model_is_refused_without_running(tmp_path, make):
    marker = tmp_path / "payload-ran"
    _plant(tmp_path / "model", make(marker))
    with pytest.raises(ModelFileError, match="safetensors"):
        load_model(tmp_path / "model")
    assert not marker.exists()


def test_the_payload_is_live(tmp_path):
    pickle.loads(_pickle_bytes(tmp_path / "ran"))  # what a pickle-based loader would do
    assert (tmp_path / "ran").exists()


def test_the_shipped_model_loads_and_a_flipped_byte_is_refused(tmp_path):
    load_model()  # the control: the same loader accepts the genuine file
    shutil.copytree(default_model_dir(), tmp_path / "model")
    wp, _ = model_files(tmp_path / "model")
    raw = bytearray(wp.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    wp.write_bytes(bytes(raw))
    with pytest.raises(ModelFileError, match="SHA-256"):
        load_model(tmp_path / "model")


@pytest.mark.parametrize("key, value", [("hidden", 10**7), ("window", 10**9), ("n_features", 10**6)])
def test_a_sidecar_asking_for_a_huge_network_is_refused_before_allocating(tmp_path, key, value):
    shutil.copytree(default_model_dir(), tmp_path / "model")
    weights, sidecar = model_files(tmp_path / "model")
    side = json.loads(sidecar.read_text())
    side["architecture"][key] = value
    side["sha256"] = content_sha256(side, weights.read_bytes())  # past the hash, to the bounds
    sidecar.write_text(json.dumps(side))
    with pytest.raises(ModelFileError, match="architecture out of range"):
        load_model(tmp_path / "model")


class _Killed(BaseException):
    pass


def test_a_save_torn_between_weights_and_sidecar_is_refused(tmp_path, monkeypatch):
    target = tmp_path / "model"
    shutil.copytree(default_model_dir(), target)
    model, meta = load_model(target)
    with torch.no_grad():
        next(iter(model.parameters())).add_(1.0)  # a different model, so the weights change
    real_write = model_io.atomic_write_bytes

    def die_at_the_sidecar(path: Path, data: bytes) -> None:
        if path.suffix == ".json":
            raise _Killed
        real_write(path, data)

    monkeypatch.setattr(model_io, "atomic_write_bytes", die_at_the_sidecar)
    with pytest.raises(_Killed):
        save_model(target, model, meta)
    monkeypatch.undo()
    with pytest.raises(ModelFileError, match="SHA-256"):
        load_model(target)
    save_model(target, model, meta)  # redoing the save repairs it
    load_model(target)
