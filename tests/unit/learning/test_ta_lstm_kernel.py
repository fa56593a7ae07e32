"""The compiled one-window inference (eq 23-31) against `TALSTM.forward`, its reference."""

import numpy as np
import pytest
import torch

from geomagnav.learning import _ta_lstm_kernel as kernel
from geomagnav.learning.data import ANCHOR_VECTORS, anchor_frame
from geomagnav.learning.io import load_model, load_weights
from geomagnav.learning.navigators import Predictor
from geomagnav.learning.ta_lstm import TALSTM, headings_to_unit
from helpers.geometry import reflect_across


def _window(rng, T, F):
    x = rng.normal(size=(T, F))
    theta = rng.uniform(0.0, 360.0, T)
    return x, headings_to_unit(torch.tensor(theta)).numpy()


@pytest.mark.parametrize("attention", [True, False])
@pytest.mark.parametrize("T, F, H", [(20, 6, 20), (7, 5, 9)])
def test_kernel_is_the_torch_forward_in_float64(attention, T, F, H):
    torch.manual_seed(1)
    model = TALSTM(F, T, H, attention=attention).double().eval()
    weights = kernel.kernel_weights(model.state_dict())
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, y = _window(rng, T, F)
        with torch.no_grad():
            ref = model(torch.tensor(x[None]), torch.tensor(y[None]))
        unit, alpha, beta = kernel.forward(x, y, attention, *weights)
        np.testing.assert_allclose(unit, ref.unit[0].numpy(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(alpha, ref.alpha[0].numpy(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(beta, ref.beta[0].numpy(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("stem", ["model", "model-no-attention", "model-paper"])
def test_predictor_matches_the_shipped_float32_network(stem):
    model, meta = load_model(None, stem=stem)[:2]
    model.eval()
    predictor = Predictor(model.state_dict(), meta)
    rng = np.random.default_rng(3)
    T, F = meta.window, meta.n_features
    for _ in range(5):
        x = rng.normal(size=(T, F)) * meta.feature_std + meta.feature_mean
        theta = rng.uniform(0.0, 360.0, T)
        theta[:3] = np.nan  # padded records: no heading, the zero vector
        headings, alpha_diag, beta_last, _ = predictor(x, theta)
        xn, phi = x, 0.0
        if predictor.anchor_frame:
            xf, phis, _ = anchor_frame(x[None], meta.features)
            xn, phi = xf[0], float(phis[0])
        y = theta if predictor.heading_inputs else np.full(T, np.nan)
        with torch.no_grad():
            ref = model(torch.tensor(meta.normalise(xn)[None], dtype=torch.float32),
                        headings_to_unit(torch.tensor(y, dtype=torch.float32))[None])
        wrapped = (headings - (ref.headings[0].double().numpy() + phi) + 180.0) % 360.0 - 180.0
        assert np.abs(wrapped).max() < 1e-3
        np.testing.assert_allclose(alpha_diag, torch.diagonal(ref.alpha[0]).numpy(), atol=1e-5)
        np.testing.assert_allclose(beta_last, ref.beta[0, -1].numpy(), atol=1e-5)


@pytest.mark.parametrize("T, F, H", [(20, 6, 20), (7, 5, 9)])
def test_weight_shapes_are_the_modules(T, F, H):
    expected = {name: tuple(t.shape) for name, t in TALSTM(F, T, H).state_dict().items()}
    assert kernel.weight_shapes(F, T, H) == expected
    assert set(kernel.WEIGHT_NAMES) == set(expected)


@pytest.mark.parametrize("stem", ["model", "model-no-attention", "model-paper"])
def test_numpy_weights_are_the_torch_models(stem):
    weights, meta = load_weights(None, stem)
    model, meta_t = load_model(None, stem=stem)
    assert repr(meta) == repr(meta_t)
    for name, t in model.state_dict().items():
        np.testing.assert_array_equal(weights[name], t.numpy())
    x = np.random.default_rng(0).normal(size=(meta.window, meta.n_features)) * meta.feature_std + meta.feature_mean
    y = np.linspace(0.0, 350.0, meta.window)
    for a, b in zip(Predictor(weights, meta)(x, y), Predictor(model.state_dict(), meta)(x, y)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("stem", ["model", "model-no-attention"])
def test_mirror_average_is_mirror_equivariant_and_the_plain_network_is_not(stem):
    predictor = Predictor(*load_weights(None, stem))
    meta = predictor.meta
    assert predictor.mirrorable
    col = 2 * list(meta.features).index("anchor")
    rng = np.random.default_rng(5)
    T, F = meta.window, meta.n_features
    y = np.full(T, np.nan)
    lean = []
    for _ in range(5):
        x = rng.normal(size=(T, F)) * meta.feature_std + meta.feature_mean
        phi = float(np.degrees(np.arctan2(x[-1, col + 1], x[-1, col])))
        xm = reflect_across(x, meta.features, phi)
        h, _, _, togo = predictor(x, y, mirror_average=True)
        hm, _, _, togo_m = predictor(xm, y, mirror_average=True)
        wrapped = (h + hm - 2.0 * phi + 180.0) % 360.0 - 180.0  # h' = 2φ − h
        assert np.abs(wrapped).max() < 1e-9
        np.testing.assert_allclose(togo, togo_m, rtol=1e-12)
        # a window on the anchor's line (every vector along it) is its own mirror image
        on_line = x.copy()
        for g in ANCHOR_VECTORS:
            c = 2 * list(meta.features).index(g)
            r = np.hypot(x[:, c], x[:, c + 1])
            on_line[:, c], on_line[:, c + 1] = r * np.cos(np.radians(phi)), r * np.sin(np.radians(phi))
        h_line = predictor(on_line, y, mirror_average=True)[0][-1]
        assert abs(np.sin(np.radians(h_line - phi))) < 1e-9  # along the line, one way or the other
        lean.append(abs(np.sin(np.radians(predictor(on_line, y)[0][-1] - phi))))
    assert max(lean) > 1e-3  # the fit alone leans to a side: the average is not a no-op


def test_mirror_average_needs_region_free_anchor_frame_inputs():
    predictor = Predictor(*load_weights(None, "model-paper"))
    assert not predictor.mirrorable
    with pytest.raises(ValueError, match="region-free"):
        predictor(np.zeros((predictor.window, predictor.meta.n_features)), np.zeros(predictor.window), mirror_average=True)
