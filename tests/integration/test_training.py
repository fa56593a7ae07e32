"""Training end to end: networks trained side by side in worker processes equal those trained one
after the other, a failing worker stops training with its error, the ``train`` command writes a
model (and refuses bad configs), and the shipped model was trained on this code's survey data.
"""

import json

import pytest
from typer.testing import CliRunner

from geomagnav.cli import app
from geomagnav.learning.io import load_model


@pytest.mark.slow  # the shipped model's whole survey: 11 s
def test_shipped_model_was_trained_on_this_codes_data():
    """The survey regenerates to the sidecar's normalisation and input range to 1e-9: its last
    bits differ between CPUs (numba compiles the field kernel for the host, numpy dispatches its
    vectorised functions by CPU), so the data's bitwise hash (``data_hash``) holds only on a
    machine like the one that trained the model."""
    import numpy as np

    from geomagnav.sim.scenario import load_scenario
    from geomagnav.learning.config import TrainingConfig
    from geomagnav.learning.training import generate_legs, mission_split, normalisation, training_windows

    _, meta = load_model()
    cfg = meta.config
    assert isinstance(cfg, TrainingConfig)
    legs = generate_legs(cfg, load_scenario(cfg.data.base_scenario).spec)
    fit = mission_split(cfg, len(legs))[0]
    got = normalisation(cfg, legs, fit, training_windows(cfg, legs, fit))
    for a, b in zip(got, (meta.feature_mean, meta.feature_std, meta.input_min, meta.input_max)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


@pytest.mark.slow  # four trainings, two in worker processes: 11 s
def test_networks_trained_side_by_side_equal_those_trained_one_after_the_other(tmp_path, tiny_config, base_spec):
    from geomagnav.learning.io import model_files
    from geomagnav.learning.training import train_and_save

    cfg = tiny_config.model_copy(update={"epochs": 1})
    serial = train_and_save(cfg, base_spec, tmp_path / "serial", progress=False, workers=1)
    parallel = train_and_save(cfg, base_spec, tmp_path / "parallel", progress=False, workers=2)
    assert list(parallel) == list(serial) == ["model", "model-no-attention"]
    for stem in serial:
        files = [model_files(tmp_path / d, stem=stem) for d in ("serial", "parallel")]
        assert [f.read_bytes() for f in files[0]] == [f.read_bytes() for f in files[1]], stem
        assert parallel[stem].history == serial[stem].history


def test_a_failing_worker_stops_training_with_its_error(tmp_path, tiny_config, base_spec):
    from geomagnav.core.errors import ConfigError
    from geomagnav.learning.training import train_and_save

    cfg = tiny_config.model_copy(update={"epochs": 1, "window": 100, "calibration_legs": 2})  # longer than every leg
    with pytest.raises(ConfigError, match="too few windows to train: 0 fit"):
        train_and_save(cfg, base_spec, tmp_path / "m", progress=False, workers=2)


def test_train_command_writes_model_and_rejects_bad_config(tmp_path):
    cfg = tmp_path / "train.toml"
    cfg.write_text("epochs = 1\n[data]\nn_missions = 12\nmin_leg_km = 150\nmax_leg_km = 250\n")
    out = tmp_path / "model"
    res = CliRunner().invoke(app, ["train", "--config", str(cfg), "--out", str(out), "--json", "--no-ablation"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary["models"]["model"]["windows"]["fit"] > 0
    assert (out / "model.safetensors").is_file() and (out / "model.json").is_file()
    cfg.write_text("epochs = 1\n[data]\nn_missions = 10\nmax_steps = 15\npad = false\n")
    res = CliRunner().invoke(app, ["train", "--config", str(cfg), "--out", str(out), "--no-ablation"])
    assert res.exit_code == 2 and "too few windows" in res.output
    cfg.write_text("epochs = 0\n")
    res = CliRunner().invoke(app, ["train", "--config", str(cfg), "--out", str(out)])
    assert res.exit_code == 2 and "epochs" in res.output
