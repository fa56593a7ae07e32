"""One-window TA-LSTM inference (eq 23-31) as a numba kernel, in float64.

The network is trained and defined in `geomagnav.learning.ta_lstm` (PyTorch); a navigation step
predicts one window at a time, where PyTorch's cost is the dispatch of some 470 small operations
(benchmarks/bench_ta_lstm.py). This kernel evaluates the same equations on the trained weights
in one compiled call. It agrees with `TALSTM.forward` to float32 rounding (tested), not bit for
bit: it computes in float64, in a fixed loop order, with no BLAS.

Weights follow PyTorch's layouts: a linear map is (out, in) with its bias; an ``nn.LSTMCell`` has
W_ih (4H, in), W_hh (4H, H) and biases b_ih, b_hh, gate rows in the order i, f, g, o (eq 11-17).
Compilation is lazy (first call) and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Order of the weight arrays `forward` takes; the names are TALSTM's parameter names.
WEIGHT_NAMES = (
    "encoder.weight_ih", "encoder.weight_hh", "encoder.bias_ih", "encoder.bias_hh",
    "W_e.weight", "U_e.weight", "U_e.bias", "V_e.weight",
    "W_d.weight", "U_d.weight", "U_d.bias", "V_d.weight",
    "W_n.weight", "W_n.bias",
    "decoder.weight_ih", "decoder.weight_hh", "decoder.bias_ih", "decoder.bias_hh",
    "W_y.weight", "W_y.bias", "V_y.weight", "V_y.bias",
)


def weight_shapes(n_features: int, window: int, hidden: int) -> dict[str, tuple[int, ...]]:
    """The shape of each `TALSTM` parameter for F = ``n_features``, T = ``window`` and
    H = ``hidden`` (eq 11-31; tested against the module's own)."""
    F, T, H = n_features, window, hidden
    cell = lambda name, n_in: {f"{name}.weight_ih": (4 * H, n_in), f"{name}.weight_hh": (4 * H, H),  # noqa: E731
                               f"{name}.bias_ih": (4 * H,), f"{name}.bias_hh": (4 * H,)}
    return {**cell("encoder", F), **cell("decoder", H),
            "W_e.weight": (H, 2 * H), "U_e.weight": (H, F + 2), "U_e.bias": (H,), "V_e.weight": (1, H),
            "W_d.weight": (H, 2 * H), "U_d.weight": (H, H), "U_d.bias": (H,), "V_d.weight": (1, H),
            "W_n.weight": (H, F + H + 2), "W_n.bias": (H,),
            "W_y.weight": (H, 2 * H), "W_y.bias": (H,), "V_y.weight": (2 * T, H), "V_y.bias": (2 * T,)}


def kernel_weights(state) -> tuple[np.ndarray, ...]:
    """``forward``'s weight arguments, float64 and C-contiguous, from a mapping of `TALSTM`
    parameter name → array: a model file's (`geomagnav.learning.io.load_weights`) or a module's
    ``state_dict()``."""
    return tuple(np.ascontiguousarray(np.asarray(state[name]), dtype=np.float64) for name in WEIGHT_NAMES)


@njit(cache=True)
def _sigmoid(z):
    return 1.0 / (1.0 + math.exp(-z))


@njit(cache=True)
def _lstm_cell(inp, h, c, w_ih, w_hh, b_ih, b_hh):
    """nn.LSTMCell (eq 11-17): the new (h, c) from input ``inp`` and state (h, c)."""
    H = h.shape[0]
    gates = b_ih + b_hh
    for r in range(4 * H):
        s = gates[r]
        for j in range(inp.shape[0]):
            s += w_ih[r, j] * inp[j]
        for j in range(H):
            s += w_hh[r, j] * h[j]
        gates[r] = s
    h_new, c_new = np.empty(H), np.empty(H)
    for u in range(H):
        i, f = _sigmoid(gates[u]), _sigmoid(gates[H + u])
        g, o = math.tanh(gates[2 * H + u]), _sigmoid(gates[3 * H + u])
        c_new[u] = f * c[u] + i * g
        h_new[u] = o * math.tanh(c_new[u])
    return h_new, c_new


@njit(cache=True)
def _attention(W, v, h, c, keys, out):
    """softmax_j(v^T tanh(W [h, c] + keys_j)) into ``out`` (T,) (eq 23-24, 26-27)."""
    H = h.shape[0]
    q = np.empty(W.shape[0])
    for r in range(W.shape[0]):
        s = 0.0
        for j in range(H):
            s += W[r, j] * h[j] + W[r, H + j] * c[j]
        q[r] = s
    top = -np.inf
    for j in range(keys.shape[0]):
        s = 0.0
        for r in range(q.shape[0]):
            s += v[r] * math.tanh(q[r] + keys[j, r])
        out[j] = s
        top = max(top, s)
    total = 0.0
    for j in range(out.shape[0]):
        out[j] = math.exp(out[j] - top)
        total += out[j]
    for j in range(out.shape[0]):
        out[j] /= total


@njit(cache=True)
def _affine(W, b, inp):
    out = b.copy()
    for r in range(W.shape[0]):
        s = out[r]
        for j in range(inp.shape[0]):
            s += W[r, j] * inp[j]
        out[r] = s
    return out


@njit(cache=True)
def forward(x, y, attention, e_ih, e_hh, e_bih, e_bhh, W_e, U_e, b_e, V_e, W_d, U_d, b_d, V_d,
            W_n, b_n, d_ih, d_hh, d_bih, d_bhh, W_y, b_w, V_y, b_y):
    """Eq 23-31 for one window: x (T, F) normalised features, y (T, 2) headings as (sin, cos).

    Returns (unit (T, 2), alpha (T, T), beta (T, T)), as `TALSTM.forward` for a batch of one;
    ``attention`` False gives uniform weights (the `lstm-no-attention` ablation).
    """
    T, F = x.shape
    H = e_hh.shape[1]
    xy = np.empty(F + 2)
    keys_e = np.empty((T, H))
    for j in range(T):
        xy[:F], xy[F:] = x[j], y[j]
        keys_e[j] = _affine(U_e, b_e, xy)                     # U_e [x_j, y_j] + b_e, eq 23
    alpha, beta = np.full((T, T), 1.0 / T), np.full((T, T), 1.0 / T)
    x_bar, he = np.empty((T, F)), np.empty((T, H))
    h, c = np.zeros(H), np.zeros(H)
    for k in range(T):
        if attention:
            _attention(W_e, V_e[0], h, c, keys_e, alpha[k])    # eq 23-24
        x_bar[k] = T * alpha[k, k] * x[k]                      # eq 25
        h, c = _lstm_cell(x_bar[k], h, c, e_ih, e_hh, e_bih, e_bhh)
        he[k] = h
    keys_d = np.empty((T, H))
    for j in range(T):
        keys_d[j] = _affine(U_d, b_d, he[j])                   # U_d h^e_τ + b_d, eq 26
    hd, cd = np.zeros(H), np.zeros(H)
    n_in = np.empty(F + H + 2)
    for t in range(T):
        if attention:
            _attention(W_d, V_d[0], hd, cd, keys_d, beta[t])   # eq 26-27
        n_in[:F], n_in[F + H:] = x_bar[t], y[t]
        for u in range(H):
            s = 0.0
            for j in range(T):
                s += beta[t, j] * he[j, u]
            n_in[F + u] = s                                    # eq 28
        hd, cd = _lstm_cell(_affine(W_n, b_n, n_in), hd, cd, d_ih, d_hh, d_bih, d_bhh)  # eq 29-30
    state = np.empty(2 * H)
    state[:H], state[H:] = hd, cd
    out = _affine(V_y, b_y, _affine(W_y, b_w, state))          # eq 31
    return out.reshape(T, 2), alpha, beta
