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

Training takes eq 32's gradient from `TALSTM.backprop`, the reverse pass of the loops above
written out by hand (tested equal to autograd); `forward` is the autograd reference.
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
        """Predict the next window's headings.

        Parameters
        ----------
        x : (B, T, F) normalised features X_n (eq 18-20).
        y : (B, T, 2) the window's headings Y_n (eq 21-22) as (sin, cos).
        """
        return self._run(x, y)

    def _run(self, x: torch.Tensor, y: torch.Tensor, tape: dict | None = None) -> TALSTMOutput:
        """Eq 23-31; with a ``tape`` dict (under no_grad), also keeps what `backprop` needs."""
        B, T, F = x.shape
        if T != self.window or F != self.n_features or y.shape != (B, T, 2):
            raise ValueError(f"expected x (B, {self.window}, {self.n_features}) and y (B, {self.window}, 2), "
                             f"got {tuple(x.shape)} and {tuple(y.shape)}")
        H = self.hidden
        enc, dec = self.encoder, self.decoder
        keep = tape is not None
        h = x.new_zeros(B, H)
        c = x.new_zeros(B, H)
        uniform = x.new_full((B, T), 1.0 / T)
        xy = torch.cat((x, y), dim=-1)
        ux = self.U_e(xy)                                   # (B, T, H): U_e·[x_j, y_j] + b_e, eq 23
        wx = nn.functional.linear(x, enc.weight_ih)         # W·x_k; W·x̄_k = (T a_k) W·x_k
        wxk = wx.unbind(1)
        b_enc = enc.bias_ih + enc.bias_hh
        w_hh, w_e = enc.weight_hh.t(), self.W_e.weight.t()
        alphas, scales, h_enc, hc_prev, cells, qs, dq = [], [], [], [], [], [], []
        for k in range(T):
            hc = torch.cat((h, c), -1)
            if self.attention:
                q = torch.tanh(torch.mm(hc, w_e).unsqueeze(1) + ux)
                a = torch.softmax(self.V_e(q).squeeze(-1), dim=1)  # eq 23-24
                if keep:
                    qs.append(q)
                    dq.append(torch.addcmul(self.V_e.weight, q * q, self.V_e.weight, value=-1.0))  # ∂(V_e·q)/∂pre
            else:
                a = uniform
            s = T * a[:, k : k + 1]                         # x̄_k = s·x_k (X̄_n, eq 25)
            gates = torch.addmm(b_enc, h, w_hh) + s * wxk[k]
            if keep:
                hc_prev.append(hc)
            h, c = _lstm_pointwise(gates, c, H, cells if keep else None)  # eq 11-16, 25
            alphas.append(a)
            scales.append(s)
            h_enc.append(h)
        he = torch.stack(h_enc, dim=1)                      # (B, T, H)
        x_bar = x * torch.stack(scales, dim=1)              # X̄_n
        ud = self.U_d(he)                                   # U_d·h^e_τ + b_d, eq 26
        W_nx, W_ng, W_ny = self.W_n.weight.split((self.n_features, H, 2), dim=1)
        fc_xy = (nn.functional.linear(x_bar, W_nx, self.W_n.bias) + nn.functional.linear(y, W_ny)).unbind(1)
        b_dec = dec.bias_ih + dec.bias_hh
        w_ng, w_dhh, w_dih, w_d = W_ng.t(), dec.weight_hh.t(), dec.weight_ih.t(), self.W_d.weight.t()
        hd = x.new_zeros(B, H)
        cd = x.new_zeros(B, H)
        betas, hcd_prev, cells_d, qds, dqd, ctx, yfcs = [], [], [], [], [], [], []
        for t in range(T):
            hcd = torch.cat((hd, cd), -1)
            if self.attention:
                qd = torch.tanh(torch.mm(hcd, w_d).unsqueeze(1) + ud)
                beta = torch.softmax(self.V_d(qd).squeeze(-1), dim=1)  # eq 26-27
                if keep:
                    qds.append(qd)
                    dqd.append(torch.addcmul(self.V_d.weight, qd * qd, self.V_d.weight, value=-1.0))
            else:
                beta = uniform
            g = torch.bmm(beta.unsqueeze(1), he).squeeze(1)  # eq 28
            y_fc = fc_xy[t] + g @ w_ng                      # eq 29: W_n·[x̄_t, g_t, y_t] + b'
            gates = torch.addmm(b_dec, hd, w_dhh) + y_fc @ w_dih
            if keep:
                hcd_prev.append(hcd)
                ctx.append(g)
                yfcs.append(y_fc)
            hd, cd = _lstm_pointwise(gates, cd, H, cells_d if keep else None)  # eq 30
            betas.append(beta)
        hcd = torch.cat((hd, cd), -1)
        o1 = self.W_y(hcd)
        out = self.V_y(o1)                                  # eq 31
        alpha, beta = torch.stack(alphas, 1), torch.stack(betas, 1)
        if keep:
            tape.update(xy=xy, wxk=wxk, scales=torch.cat(scales, 1), x_bar=x_bar, he=he, alpha=alpha, beta=beta,
                        enc=(hc_prev, cells, qs, dq), dec=(hcd_prev, cells_d, qds, dqd, ctx, yfcs), hcd=hcd, o1=o1)
        return TALSTMOutput(out.view(B, T, 2), alpha, beta)

    def backprop(self, x: torch.Tensor, y: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """The eq 32 loss `masked_mse` of ``forward(x, y)`` against ``target``, with the gradient
        of every parameter written to its ``.grad`` by hand-written backpropagation through time.

        The same math as ``masked_mse(self(x, y).unit, target, mask).backward()`` (tested equal),
        in fewer, larger tensor operations: the weight gradients are summed over the T steps in
        one product each, where autograd records and replays several small ones per step. Each
        ``.grad`` is replaced, not accumulated (call ``zero_grad`` before mixing in autograd).
        Returns the (detached) loss.
        """
        with torch.inference_mode():
            tape: dict = {}
            out = self._run(x, y, tape).unit
            B, T, F = x.shape
            diff, denom = _masked_residual(out, target, mask)
            loss = torch.sum(diff * diff) / denom
            grads = self._backprop(tape, x, y, (2.0 / denom) * diff.reshape(B, 2 * T), B, T, self.hidden)
        for name, p in self.named_parameters():
            p.grad = grads[name]
        return loss

    def _backprop(self, tape: dict, x, y, d_out, B: int, T: int, H: int) -> dict[str, torch.Tensor | None]:
        """Reverse pass of `_run` from the output gradient ``d_out`` (B, 2T): name → gradient
        (None for the attention weights of a model without attention, as autograd leaves them)."""
        enc, dec = self.encoder, self.decoder
        g: dict[str, torch.Tensor | None] = {}
        rev = lambda seq: torch.stack(seq[::-1], 0)  # noqa: E731  (T, B, ...) in time order
        # eq 31
        g["V_y.weight"], g["V_y.bias"] = d_out.t() @ tape["o1"], d_out.sum(0)
        d_o1 = d_out @ self.V_y.weight
        g["W_y.weight"], g["W_y.bias"] = d_o1.t() @ tape["hcd"], d_o1.sum(0)
        d_hc = d_o1 @ self.W_y.weight
        # decoder, eq 26-30, t = T..1
        he, beta = tape["he"], tape["beta"]
        hcd_prev, cells, qds, dqd, ctx, yfcs = tape["dec"]
        W_nx, W_ng, _ = self.W_n.weight.split((self.n_features, H, 2), dim=1)
        d_gates, d_yfc, d_ctx, d_l, d_z = [], [], [], [], []
        d_ud = torch.zeros_like(he)
        for t in reversed(range(T)):
            dG, dc = _lstm_pointwise_backward(d_hc[:, :H], d_hc[:, H:], cells[t])
            dyfc = dG @ dec.weight_ih
            dgc = dyfc @ W_ng                                 # ∂/∂g_t
            d_hc = torch.cat((dG @ dec.weight_hh, dc), 1)
            d_gates.append(dG)
            d_yfc.append(dyfc)
            d_ctx.append(dgc)
            if self.attention:
                b_t = beta[:, t]
                dbeta = torch.bmm(he, dgc.unsqueeze(-1)).squeeze(-1)
                dl = b_t * (dbeta - (b_t * dbeta).sum(1, keepdim=True))  # softmax, eq 27
                dz, d_hc = _score_backward(dl, dqd[t], d_ud, d_hc, self.W_d.weight)  # eq 26
                d_l.append(dl)
                d_z.append(dz)
        dG_all, dyfc_all = rev(d_gates), rev(d_yfc)
        hprev = torch.stack(hcd_prev, 0)
        g["decoder.weight_hh"] = _outer_sum(dG_all, hprev[..., :H])
        g["decoder.weight_ih"] = _outer_sum(dG_all, torch.stack(yfcs, 0))
        g["decoder.bias_ih"] = g["decoder.bias_hh"] = dG_all.sum((0, 1))
        d_he = torch.einsum("btj,tbh->bjh", beta, rev(d_ctx))               # eq 28
        d_fc = dyfc_all.transpose(0, 1)                                     # (B, T, H), eq 29
        g["W_n.weight"] = torch.cat((_outer_sum(d_fc, tape["x_bar"]), _outer_sum(dyfc_all, torch.stack(ctx, 0)),
                                     _outer_sum(d_fc, y)), 1)
        g["W_n.bias"] = d_fc.sum((0, 1))
        d_scales = ((d_fc @ W_nx) * x).sum(-1)                             # x̄ = s·x
        if self.attention:
            g["V_d.weight"] = torch.einsum("tbj,tbjh->h", rev(d_l), torch.stack(qds, 0)).unsqueeze(0)
            g["W_d.weight"] = _outer_sum(rev(d_z), hprev)
            g["U_d.weight"], g["U_d.bias"] = _outer_sum(d_ud, he), d_ud.sum((0, 1))
            d_he = d_he + d_ud @ self.U_d.weight
        # encoder, eq 23-25, k = T..1
        hc_prev, cells, qs, dq = tape["enc"]
        alpha, scales, wxk = tape["alpha"], tape["scales"], tape["wxk"]
        d_hc = torch.zeros_like(tape["hcd"])
        eye = torch.eye(T, dtype=x.dtype)
        d_gates, d_wx, d_e, d_z = [], [], [], []
        d_ux = torch.zeros_like(he)
        for k in reversed(range(T)):
            dG, dc = _lstm_pointwise_backward(d_hc[:, :H] + d_he[:, k], d_hc[:, H:], cells[k])
            d_hc = torch.cat((dG @ enc.weight_hh, dc), 1)
            d_gates.append(dG)
            d_wx.append(dG * scales[:, k : k + 1])
            if self.attention:
                a = alpha[:, k]
                ds = d_scales[:, k] + (dG * wxk[k]).sum(1)
                de = (T * ds * a[:, k]).unsqueeze(1) * (eye[k] - a)  # ∂s_k/∂e_j = T a_k (δ_jk - a_j), eq 24-25
                dz, d_hc = _score_backward(de, dq[k], d_ux, d_hc, self.W_e.weight)  # eq 23
                d_e.append(de)
                d_z.append(dz)
        dG_all = rev(d_gates)
        hprev = torch.stack(hc_prev, 0)
        g["encoder.weight_hh"] = _outer_sum(dG_all, hprev[..., :H])
        g["encoder.bias_ih"] = g["encoder.bias_hh"] = dG_all.sum((0, 1))
        g["encoder.weight_ih"] = _outer_sum(rev(d_wx).transpose(0, 1), x)
        if self.attention:
            g["W_e.weight"] = _outer_sum(rev(d_z), hprev)
            g["U_e.weight"], g["U_e.bias"] = _outer_sum(d_ux, tape["xy"]), d_ux.sum((0, 1))
            g["V_e.weight"] = torch.einsum("kbj,kbjh->h", rev(d_e), torch.stack(qs, 0)).unsqueeze(0)
        else:
            g.update(dict.fromkeys(("V_e.weight", "W_e.weight", "U_e.weight", "U_e.bias",
                                    "V_d.weight", "W_d.weight", "U_d.weight", "U_d.bias")))
        return g

    def n_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())


def _lstm_pointwise(gates: torch.Tensor, c: torch.Tensor, H: int, keep: list | None = None
                    ) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq 11-16 given the gate pre-activations (PyTorch order i, f, g, o): returns (h_k, c_k).
    ``keep`` collects, for `backprop`, (f, o·(1 - tanh²c_k), the factors d gates / d(c_k, c_k,
    c_k, h_k) of `_lstm_pointwise_backward`)."""
    sig = torch.sigmoid(gates)
    i, f, o = sig[:, :H], sig[:, H : 2 * H], sig[:, 3 * H :]
    g = torch.tanh(gates[:, 2 * H : 3 * H])
    c_new = torch.addcmul(f * c, i, g)                                   # eq 15
    tc = torch.tanh(c_new)
    if keep is not None:
        deriv = torch.addcmul(sig, sig, sig, value=-1.0)                 # σ' = σ(1 - σ)
        deriv[:, 2 * H : 3 * H] = torch.addcmul(torch.ones_like(g), g, g, value=-1.0)
        keep.append((f, torch.addcmul(o, o * tc, tc, value=-1.0), torch.cat((g, c, i, tc), 1).mul_(deriv)))
    return o * tc, c_new                                                 # eq 16


def _lstm_pointwise_backward(dh, dc, saved) -> tuple[torch.Tensor, torch.Tensor]:
    """Reverse of `_lstm_pointwise`: (∂/∂gates, ∂/∂c_{k-1}) from ∂/∂h_k, ∂/∂c_k."""
    f, o_dtanh, factors = saved
    dc = torch.addcmul(dc, dh, o_dtanh)
    return torch.cat((dc, dc, dc, dh), 1).mul_(factors), dc * f


def _score_backward(d_score, factor, d_keys, d_hc, W) -> tuple[torch.Tensor, torch.Tensor]:
    """Reverse of the attention scores s_j = V·tanh(W·[h, c] + key_j) (eq 23, 26) given ∂/∂s
    (B, T) and ``factor`` = V ⊙ (1 - tanh²) (B, T, H): adds ∂/∂key_j to ``d_keys`` in place and
    returns (∂/∂(W·[h, c]), ``d_hc`` + its share through W)."""
    d_pre = d_score.unsqueeze(-1) * factor
    d_keys += d_pre
    dz = d_pre.sum(1)
    return dz, torch.addmm(d_hc, dz, W)


def _outer_sum(d: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Σ over all leading axes of the outer products d ⊗ v: the gradient of a weight W applied as
    v @ W.T, with ``d`` the output gradients."""
    return d.reshape(-1, d.shape[-1]).t() @ v.reshape(-1, v.shape[-1])


def mse_loss(pred_unit: torch.Tensor, target_deg: torch.Tensor) -> torch.Tensor:
    """Eq 32 on the unit-vector embedding: mean over windows, elements and (sin, cos) of the
    squared difference. ``pred_unit`` (B, T, 2), ``target_deg`` (B, T) ground-truth headings;
    NaN targets (past a leg's end) are left out."""
    return masked_mse(pred_unit, headings_to_unit(target_deg), torch.isfinite(target_deg))


def masked_mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Eq 32 over the (B, T, 2) vectors whose (B, T) ``mask`` is True."""
    diff, denom = _masked_residual(pred, target, mask)
    return torch.sum(diff * diff) / denom


def _masked_residual(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(mask · (pred - target), the number of masked-in values): eq 32 is Σ residual² / count."""
    m = mask.unsqueeze(-1).to(pred.dtype)
    return m * (pred - torch.nan_to_num(target)), torch.clamp(2.0 * m.sum(), min=1.0)


def wrapped_error_deg(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Signed heading difference a - b wrapped to [-180, 180) degrees."""
    return torch.remainder(a - b + 180.0, 360.0) - 180.0

