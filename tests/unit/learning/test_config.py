"""Training configs: the defaults and presets, bad files refused on one line, and every key
edited one at a time (accepted with every number finite, or one ConfigError naming the file
and the key).
"""

from __future__ import annotations

import pytest
from hypothesis import given

from geomagnav.core.errors import ConfigError
from geomagnav.learning.config import (
    DataConfig,
    TrainingConfig,
    load_training_config,
    training_presets,
)
from geomagnav.learning.io import load_model

from helpers.config_edits import MORE, all_finite, edit_failures, load_edited, mutations


def test_config_defaults_are_the_papers_and_bad_files_raise(tmp_path):
    c = TrainingConfig()
    assert (c.window, c.epochs, c.hidden, c.batch_size, c.learning_rate, c.lr_drop_factor) == (20, 50, 20, 20, 0.005, 0.9)
    assert (c.train_ratio, c.validation_share) == (0.7, 0.2)
    assert load_training_config(None) == c.model_copy(update={"compile": True}) == load_training_config(preset="geomagnav")
    p = tmp_path / "t.toml"
    p.write_text("epochs = 3\n[data]\nn_missions = 40\n")
    assert load_training_config(p).epochs == 3 and load_training_config(p).data.n_missions == 40
    p.write_text("epoch = 3\n")
    with pytest.raises(ConfigError, match="epoch"):
        load_training_config(p)
    p.write_text("[data]\nmin_leg_km = 500\nmax_leg_km = 100\n")
    with pytest.raises(ConfigError, match="min_leg_km"):
        load_training_config(p)
    p.write_text("epochs = [\n")
    with pytest.raises(ConfigError, match="TOML"):
        load_training_config(p)
    with pytest.raises(ConfigError, match="no such training config file"):
        load_training_config(tmp_path / "missing.toml")
    with pytest.raises(Exception):
        DataConfig(features=("dr", "dr"))


@pytest.mark.parametrize("value", ["inf", "nan"])
def test_non_finite_training_values_are_refused(tmp_path, value):
    p = tmp_path / "t.toml"
    p.write_text(f"learning_rate = {value}\n")
    with pytest.raises(ConfigError, match="learning_rate"):
        load_training_config(p)


def test_calibration_routes_are_validated(tmp_path):
    assert TrainingConfig().calibration_routes == "region"
    p = tmp_path / "t.toml"
    p.write_text('calibration_routes = "everywhere"\n')
    with pytest.raises(ConfigError, match="calibration_routes"):
        load_training_config(p)


def test_the_geomagnav_preset_writes_out_the_defaults_and_the_paper_preset_is_eq_18_22():
    assert set(training_presets()) >= {"geomagnav", "paper"}
    assert load_training_config(preset="geomagnav") == TrainingConfig(compile=True)
    paper = load_training_config(preset="paper")
    assert paper.data.features == ("dr", "sig") and paper.data.signature == ("D", "I")  # eq 18-20
    assert paper.target == "heading" and paper.heading_inputs and not paper.data.pad  # eq 21-22
    assert not paper.calibration_one_sided and paper.frame == "north-east"  # eq 34 as printed
    assert paper.calibration_navigator == "attention-dr-paper"  # eq 33-34 fitted on the printed θ'
    assert load_model(stem="model-paper")[1].config == paper  # the shipped model is the preset's
    assert (paper.window, paper.hidden, paper.batch_size, paper.epochs) == (20, 20, 20, 50)


def test_unknown_preset_and_both_sources_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="unknown training preset 'nope'; available: geomagnav, paper"):
        load_training_config(preset="nope")
    with pytest.raises(ConfigError, match="not both"):
        load_training_config(tmp_path / "x.toml", preset="paper")


# --- edited one key at a time ------------------------------------------------------------------


def _training_base() -> dict:
    return TrainingConfig().model_dump(mode="json")


@MORE
@given(edit=mutations(_training_base()))
def test_mutated_training_configs(tmp_path, edit):
    cfg = load_edited(tmp_path, "train.toml", edit, load_training_config)
    if cfg is not None:
        assert edit[1] != "extra"
        assert all_finite(cfg.model_dump())


def _training_ok(cfg, op, path) -> bool:
    return op != "extra" and all_finite(cfg.model_dump())


def test_every_single_edit_of_a_training_config(tmp_path):
    n, failures = edit_failures(tmp_path, _training_base(), load_training_config, _training_ok)
    assert n > 500 and failures == []


def test_calibration_estimator_is_validated_and_the_presets_fit_as_printed(tmp_path):
    assert TrainingConfig().calibration_estimator == "mle"
    assert {load_training_config(preset=name).calibration_estimator for name in training_presets()} == {"mle"}
    p = tmp_path / "t.toml"
    p.write_text('calibration_estimator = "robust"\n')
    assert load_training_config(p).calibration_estimator == "robust"
    p.write_text('calibration_estimator = "median"\n')
    with pytest.raises(ConfigError, match="calibration_estimator"):
        load_training_config(p)
