"""The temporal-attention LSTM (TA-LSTM) of §3.1-3.2, eq 11-32.

Structure: a dual-stage attention RNN (DA-RNN, Qin et al. 2017) run over the T elements of one
window. Shapes use B (batch), T (window length), F (features per element), H (hidden units).

Encoder (eq 23-25), for k = 1..T with state (h_{k-1}, c_{k-1})::

    e_j = V_e^T tanh(W_e [h_{k-1}, c_{k-1}] + U_e [x_j, y_j] + b_e),   j = 1..T   # eq 23
    a   = softmax_j(e)                                                          # eq 24
    x̄_k = T · a_k · x_k                                                         # X̄_n of eq 25
    (h_k, c_k) = LSTM(x̄_k, h_{k-1}, c_{k-1})                                    # eq 11-17, 25

The factor T makes uniform weights (a_k = 1/T) leave the input unchanged, so the ablation without
attention is exactly a plain encoder LSTM. Decoder (eq 26-30), for t = 1..T::

    l_τ = V_d^T tanh(W_d [h^d_{t-1}, c^d_{t-1}] + U_d h^e_τ + b_d),  τ = 1..T   # eq 26
    β   = softmax_τ(l)                                                           # eq 27
    g_t = Σ_τ β_τ h^e_τ                                                          # eq 28
    y'_t = W_n [x̄_t, g_t, y_t] + b'                                              # eq 29
    (h^d_t, c^d_t) = LSTM(y'_t, h^d_{t-1}, c^d_{t-1})                            # eq 30

Output (eq 31): Ȳ_{n+1} = V_y^T (W_y [h^d_T, c^d_T] + b_w) + b_y, 2T numbers read as
(sin θ, cos θ) of the next window's T headings: the heading is atan2(sin, cos), which removes the
0/360° wrap from the MSE loss of eq 32. The vectors need not be unit: trained on the remaining
displacement (east, north) to the destination (``target = "displacement"``), their direction is the
heading and their length the distance to go, so eq 32 weighs a heading error by the position error
it makes.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

__all__ = ["TALSTM", "TALSTMOutput", "headings_to_unit", "unit_to_headings", "mse_loss", "masked_mse", "wrapped_error_deg"]


def headings_to_unit(theta_deg: torch.Tensor) -> torch.Tensor:
    """Headings (deg clockwise from north) → (..., 2) unit vectors (sin θ, cos θ) = (east, north);
    a missing heading (NaN, a padded record) is the zero vector."""
    rad = torch.deg2rad(theta_deg)
    return torch.nan_to_num(torch.stack((torch.sin(rad), torch.cos(rad)), dim=-1), nan=0.0)


def unit_to_headings(unit: torch.Tensor) -> torch.Tensor:
    """(..., 2) vectors (sin, cos), any length → headings in [0, 360) degrees."""
    return torch.remainder(torch.rad2deg(torch.atan2(unit[..., 0], unit[..., 1])), 360.0)


@dataclass(frozen=True)
class TALSTMOutput:
    """Forward result: ``unit`` (B, T, 2) predicted (sin, cos) of Ȳ_{n+1} (eq 31); ``alpha``
    (B, T, T) local attention, row k the weights a over the window at encoder step k (eq 24);
    ``beta`` (B, T, T) global attention, row t the weights over encoder states at decoder step t
    (eq 27). Every row of alpha and beta sums to 1."""

    unit: torch.Tensor
    alpha: torch.Tensor
    beta: torch.Tensor

    @property
    def headings(self) -> torch.Tensor:
        """(B, T) predicted headings in degrees, [0, 360)."""
        return unit_to_headings(self.unit)


class TALSTM(nn.Module):
    """TA-LSTM heading predictor (eq 11-31).

    Parameters
    ----------
    n_features : int
        F, the length of each input element x_k (eq 18 and its documented extensions).
    window : int
        T, the window length (paper: 20).
    hidden : int
        H, hidden units of both LSTMs and the attention layers (paper: 20).
    attention : bool
        False replaces both attentions by uniform weights (the `lstm-no-attention` ablation).
    """

    def __init__(self, n_features: int, window: int = 20, hidden: int = 20, attention: bool = True):
        super().__init__()
        if n_features < 1 or window < 1 or hidden < 1:
            raise ValueError("n_features, window and hidden must be positive")
        self.n_features, self.window, self.hidden, self.attention = n_features, window, hidden, attention
        F, T, H = n_features, window, hidden
        self.encoder = nn.LSTMCell(F, H)                    # eq 11-17, 25
        self.W_e = nn.Linear(2 * H, H, bias=False)          # eq 23
        self.U_e = nn.Linear(F + 2, H)                      # eq 23 (U_e·[x_j, y_j] + b_e)
        self.V_e = nn.Linear(H, 1, bias=False)              # eq 23
        self.W_d = nn.Linear(2 * H, H, bias=False)          # eq 26
        self.U_d = nn.Linear(H, H)                          # eq 26 (U_d·h^e + b_d)
        self.V_d = nn.Linear(H, 1, bias=False)              # eq 26
        self.W_n = nn.Linear(F + H + 2, H)                  # eq 29
        self.decoder = nn.LSTMCell(H, H)                    # eq 30
        self.W_y = nn.Linear(2 * H, H)                      # eq 31 (W_y, b_w)
        self.V_y = nn.Linear(H, 2 * T)                      # eq 31 (V_y, b_y)

    def forward(self, x: torch.Tensor, y: torch.Tensor) -> TALSTMOutput:
        """Predict the next window's headings (eq 23-31).

        Parameters
        ----------
        x : (B, T, F) normalised features X_n (eq 18-20).
        y : (B, T, 2) the window's headings Y_n (eq 21-22) as (sin, cos).
        """
        B, T, F = x.shape
        if T != self.window or F != self.n_features or y.shape != (B, T, 2):
            raise ValueError(f"expected x (B, {self.window}, {self.n_features}) and y (B, {self.window}, 2), "
                             f"got {tuple(x.shape)} and {tuple(y.shape)}")
        uniform = x.new_full((B, T), 1.0 / T)
        keys_e = self.U_e(torch.cat((x, y), dim=-1))           # U_e [x_j, y_j] + b_e for every j, eq 23
        v_e, v_d = self.V_e.weight[0], self.V_d.weight[0]       # V_e, V_d of eq 23, 26 as (H,) vectors
        x_k, y_t = x.unbind(1), y.unbind(1)
        h = c = x.new_zeros(B, self.hidden)
        alphas, x_bar, h_enc = [], [], []
        for k in range(T):
            a = _attention(self.W_e, v_e, h, c, keys_e) if self.attention else uniform  # eq 23-24
            x_bar.append(T * a[:, k : k + 1] * x_k[k])         # x̄_k, eq 25
            h, c = self.encoder(x_bar[k], (h, c))              # eq 11-17, 25
            alphas.append(a)
            h_enc.append(h)
        he = torch.stack(h_enc, dim=1)                         # (B, T, H) encoder states h^e_τ
        keys_d = self.U_d(he)                                  # U_d h^e_τ + b_d for every τ, eq 26
        hd = cd = x.new_zeros(B, self.hidden)
        betas = []
        for t in range(T):
            beta = _attention(self.W_d, v_d, hd, cd, keys_d) if self.attention else uniform  # eq 26-27
            g = torch.bmm(beta.unsqueeze(1), he).squeeze(1)    # eq 28
            y_in = self.W_n(torch.cat((x_bar[t], g, y_t[t]), dim=-1))  # eq 29
            hd, cd = self.decoder(y_in, (hd, cd))              # eq 30
            betas.append(beta)
        out = self.V_y(self.W_y(torch.cat((hd, cd), dim=-1)))  # eq 31
        return TALSTMOutput(out.view(B, T, 2), torch.stack(alphas, 1), torch.stack(betas, 1))

    def n_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())


def _attention(W: nn.Linear, v: torch.Tensor, h: torch.Tensor, c: torch.Tensor, keys: torch.Tensor) -> torch.Tensor:
    """Attention weights softmax_j(v^T tanh(W [h, c] + keys_j)) (eq 23-24, 26-27), (B, T), from
    the state (h, c) (B, H), the keys (B, T, H) (the U·[…] + b terms) and v (H,)."""
    return torch.softmax(torch.tanh(W(torch.cat((h, c), dim=-1)).unsqueeze(1) + keys) @ v, dim=1)


def mse_loss(pred_unit: torch.Tensor, target_deg: torch.Tensor) -> torch.Tensor:
    """Eq 32 on the unit-vector embedding: mean over windows, elements and (sin, cos) of the
    squared difference. ``pred_unit`` (B, T, 2), ``target_deg`` (B, T) ground-truth headings;
    NaN targets (past a leg's end) are left out."""
    return masked_mse(pred_unit, headings_to_unit(target_deg), torch.isfinite(target_deg))


def masked_mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Eq 32 over the (B, T, 2) vectors whose (B, T) ``mask`` is True: Σ residual² / count."""
    m = mask.unsqueeze(-1).to(pred.dtype)
    diff = m * (pred - torch.nan_to_num(target))
    return torch.sum(diff * diff) / torch.clamp(2.0 * m.sum(), min=1.0)


def wrapped_error_deg(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Signed heading difference a - b wrapped to [-180, 180) degrees."""
    return torch.remainder(a - b + 180.0, 360.0) - 180.0

