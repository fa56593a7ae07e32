"""Training: determinism with a seed, the split, the learning-rate schedule and the calibration
fit.
"""

import math

import numpy as np
import pytest
import torch

from geomagnav.learning.navigators import LearnedParams
from geomagnav.learning.training import train


@pytest.mark.slow
def test_same_seed_gives_identical_weights(tiny_config, base_spec, tiny_legs, tiny_result):
    a = tiny_result
    b = train(tiny_config, base_spec, progress=False, legs=list(tiny_legs))
    for k, v in a.model.state_dict().items():
        assert torch.equal(v, b.model.state_dict()[k]), k
    assert a.history == b.history
    c = train(tiny_config.model_copy(update={"seed": 1}), base_spec, progress=False, legs=list(tiny_legs))
    assert not torch.equal(a.model.state_dict()["V_y.weight"], c.model.state_dict()["V_y.weight"])


def test_survey_legs_do_not_depend_on_the_worker_count(tiny_config, base_spec, tiny_legs):
    from geomagnav.learning.data import data_hash
    from geomagnav.learning.training import generate_legs

    serial = generate_legs(tiny_config, base_spec, workers=1)
    assert data_hash(serial) == data_hash(list(tiny_legs))  # default: one process per CPU
    assert data_hash(generate_legs(tiny_config, base_spec, workers=3)) == data_hash(serial)


def test_training_reports_split_and_calibration(tiny_config, tiny_result):
    r = tiny_result
    m = r.meta.metrics
    assert sum(m["missions"].values()) == tiny_config.data.n_missions
    assert m["windows"]["fit"] > 0 and m["windows"]["validation"] > 0
    assert len(r.history) == tiny_config.epochs
    assert r.history[1]["lr"] == tiny_config.learning_rate  # drop period 10 epochs not reached
    em = r.meta.error_model
    assert em.n > 0 and math.isfinite(em.mu) and em.sigma2 > 0
    for fit in (em, r.meta.hold_error_model):  # what the calibration flights flew: the defaults, η = 1
        assert set(fit.navigator_params) == set(LearnedParams.model_fields)
        assert fit.navigator_params["fixed_eta"] == 1.0 and fit.navigator_params["probes"] is None
    assert em.navigator_params["calibration_window"] == tiny_config.window
    assert r.meta.feature_mean.shape == (r.meta.n_features,)


def test_learning_rate_drops_piecewise(tiny_config, base_spec, tiny_legs):
    r = train(tiny_config.model_copy(update={"epochs": 3, "lr_drop_period": 1}), base_spec, progress=False,
              legs=list(tiny_legs))
    np.testing.assert_allclose([h["lr"] for h in r.history], [0.005 * 0.9, 0.005 * 0.81, 0.005 * 0.729])


@pytest.mark.slow
def test_random_phase_is_seeded_and_changes_the_windows(tiny_config, base_spec, tiny_legs, tiny_result):
    cfg = tiny_config.model_copy(update={"random_phase": True})
    a = train(cfg, base_spec, progress=False, legs=list(tiny_legs))
    b = train(cfg, base_spec, progress=False, legs=list(tiny_legs))
    assert a.history == b.history
    assert a.history != tiny_result.history


def test_hold_course_calibration_flies_its_own_legs(tiny_config, base_spec, tiny_legs, tiny_result):
    from geomagnav.learning.training import anomaly_free, fit_calibrations

    r = tiny_result
    legs = [leg.leg for leg in tiny_legs[:3]]
    spec = anomaly_free(base_spec)
    kw = dict(one_sided=True, window=tiny_config.window)
    net_a, hold_a = fit_calibrations(r.model, r.meta, spec, legs[:1], [1, 2], **kw)
    net_b, hold_b = fit_calibrations(r.model, r.meta, spec, legs[:1], [1, 2], hold_legs_ab=legs[1:], **kw)
    assert net_a == net_b  # the network's gate is fitted on legs_ab alone
    assert hold_b.n != hold_a.n  # the hold-course gate on its own legs


def test_a_recalibrated_model_equals_one_trained_with_that_calibration_navigator(tiny_config, base_spec, tiny_legs,
                                                                                  tiny_result, tmp_path):
    from geomagnav.core.errors import ConfigError
    from geomagnav.learning.io import load_model, save_model
    from geomagnav.learning.training import recalibrate

    assert tiny_result.meta.config.calibration_navigator == "attention-dr"
    save_model(tmp_path / "a", tiny_result.model, tiny_result.meta)
    meta = recalibrate(tmp_path / "a", "model", tmp_path / "b", "attention-dr-paper")
    printed = train(tiny_config.model_copy(update={"calibration_navigator": "attention-dr-paper"}), base_spec,
                    progress=False, legs=list(tiny_legs))
    assert meta.config == printed.meta.config
    assert meta.error_model == printed.meta.error_model != tiny_result.meta.error_model  # its own θ' gives its own e
    assert meta.hold_error_model == printed.meta.hold_error_model == tiny_result.meta.hold_error_model
    model, saved = load_model(tmp_path / "b")
    assert saved.error_model == meta.error_model and saved.data_hash == tiny_result.meta.data_hash
    for k, v in model.state_dict().items():
        assert torch.equal(v, printed.model.state_dict()[k]), k
    with pytest.raises(ConfigError, match="calibration navigator 'nope'"):
        recalibrate(tmp_path / "a", "model", tmp_path / "c", "nope")


def test_a_padded_batch_has_the_loss_and_gradients_of_the_unpadded_one():
    from geomagnav.learning.ta_lstm import TALSTM, masked_mse
    from geomagnav.learning.training import _padded

    torch.manual_seed(0)
    model = TALSTM(3, window=4, hidden=5)
    x, y, t = torch.randn(7, 4, 3), torch.randn(7, 4, 2), torch.randn(7, 4, 2)
    mask = torch.rand(7, 4) > 0.2
    idx = torch.tensor([5, 1, 2])

    def loss_and_grads(i, m):
        model.zero_grad()
        loss = masked_mse(model(x[i], y[i]).unit, t[i], m)
        loss.backward()
        return loss.detach(), [p.grad.clone() for p in model.parameters()]

    plain = loss_and_grads(idx, mask[idx])
    padded_idx, keep = _padded(idx, 6)
    assert padded_idx.tolist() == [5, 1, 2, 5, 5, 5] and keep.tolist() == [True] * 3 + [False] * 3
    padded = loss_and_grads(padded_idx, mask[padded_idx] & keep.unsqueeze(1))
    torch.testing.assert_close(padded[0], plain[0])
    for a, b in zip(padded[1], plain[1]):
        torch.testing.assert_close(a, b)


def test_compile_falls_back_to_eager_with_a_warning_where_it_cannot_build(tiny_config, monkeypatch):
    from geomagnav.learning import training

    cfg = tiny_config.model_copy(update={"compile": True})
    monkeypatch.setattr(training, "compile_unavailable", lambda: "no C++ compiler for torch.compile (none found)")
    with pytest.warns(training.CompileWarning, match="no C.. compiler .* fitting without it"):
        assert training.usable_config(cfg) == tiny_config
    monkeypatch.setattr(training, "compile_unavailable", lambda: None)
    assert training.usable_config(cfg) is cfg


def test_the_inductor_cache_is_under_the_users_cache_unless_set(monkeypatch, tmp_path):
    from geomagnav.learning.training import inductor_cache_dir

    monkeypatch.delenv("TORCHINDUCTOR_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert inductor_cache_dir() == str(tmp_path / "geomagnav" / "torchinductor")
    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", "/elsewhere")
    assert inductor_cache_dir() == "/elsewhere"


@pytest.mark.slow  # one inductor build of a tiny network, uncached
def test_a_compiled_fit_is_seeded_and_learns(tiny_config, base_spec, tiny_legs, tmp_path, monkeypatch):
    from geomagnav.learning.training import compile_unavailable

    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", str(tmp_path / "inductor"))  # not the user's cache
    if compile_unavailable():
        pytest.skip(compile_unavailable())
    cfg = tiny_config.model_copy(update={"compile": True, "window": 2, "hidden": 2, "epochs": 3})
    a = train(cfg, base_spec, progress=False, legs=list(tiny_legs))
    b = train(cfg, base_spec, progress=False, legs=list(tiny_legs))
    assert a.meta.config.compile and a.history == b.history
    for k, v in a.model.state_dict().items():
        assert torch.equal(v, b.model.state_dict()[k]), k
    assert a.history[-1]["train_loss"] < a.history[0]["train_loss"]
