"""Publication-quality figures (matplotlib, Agg backend), written atomically as PNG.

A *trajectory* here is a mapping of column name → 1-D array, as in
`geomagnav.sim.MissionResult.trajectory`: ``lat``, ``lon`` (truth, deg), ``F_<component>``
(eq 8), ``leg``, and ``diag_<name>`` navigator diagnostics (``diag_eta`` for η of eq 34,
``diag_attn_<j>`` for attention weights).
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from geomagnav.core import fileio
from geomagnav.core.optional import pyplot
from geomagnav.experiments.stats import clip_interval
from geomagnav.experiments.tables import NONNEGATIVE, method_label

plt = pyplot("the figures")

DPI = 150
STYLE = {"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
         "figure.dpi": DPI, "savefig.dpi": DPI, "axes.grid": True, "grid.alpha": 0.25,
         "savefig.bbox": "tight"}
COLORS = {"attention-dr": "#d62728", "attention-dr-paper": "#f4a582", "evolutionary": "#2ca02c",
          "gradient-2d": "#1f77b4",
          "broyden": "#9467bd", "signature": "#8c564b", "mpc": "#e377c2", "oracle": "#7f7f7f",
          "ta-lstm-only": "#ff7f0e", "lstm-no-attention": "#bcbd22", "mle-gate": "#17becf",
          "inclination-only": "#393b79", "td3-gradient": "#637939", "ppo-lstm": "#843c39",
          "distilled": "#8c6d31"}
COMPONENT_LABELS = {"Bx": "$B_X$", "By": "$B_Y$", "Bz": "$B_Z$", "D": "$D$", "I": "$I$",
                    "F": "$F$", "H": "$H$"}
Trajectory = Mapping[str, Any]


def method_color(method: str, i: int) -> str:
    return COLORS.get(method, f"C{i % 10}")


def save(fig: plt.Figure, path: str | Path) -> Path:
    """Render ``fig`` to PNG in memory and write it atomically; close the figure."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return fileio.atomic_write_bytes(path, buf.getvalue())


def field_grid(field, lat_range: Sequence[float], lon_range: Sequence[float], epoch: float = 2021.0,
               alt_m: float = 0.0, n: int = 160, anomalies: Sequence[Any] = ()) -> dict[str, np.ndarray]:
    """D, I (deg) of ``field`` and |ΔB| (nT) of ``anomalies`` on an n × n lat/lon grid."""
    lat, lon = np.meshgrid(np.linspace(*lat_range, n), np.linspace(*lon_range, n), indexing="ij")
    el = field(lat, lon, alt_m, epoch)
    grid = {"lat": lat, "lon": lon, "D": np.asarray(el.D), "I": np.asarray(el.I)}
    delta = np.zeros((3,) + lat.shape)
    for a in anomalies:
        delta += np.asarray(a.delta_xyz(lat, lon, alt_m, epoch))
    grid["dBx"], grid["dBy"], grid["dBz"] = delta
    grid["dB"] = np.sqrt((delta ** 2).sum(axis=0))
    return grid


def _label_positions(cs, target: tuple[float, float], extent, every: int = 2,
                     min_sep: float = 0.09) -> tuple[list[float], list[tuple[float, float]]]:
    """Where to label every ``every``-th level of contour set ``cs``: on each such level, its
    point nearest ``target`` (axes fractions), skipping one within ``min_sep`` (axes fractions)
    of a label already placed; returns (levels, positions in data coordinates)."""
    (x0, x1), (y0, y1) = extent
    levels, positions = [], []
    for i, (level, segs) in enumerate(zip(cs.levels, cs.allsegs)):
        if i % every or not segs:
            continue
        pts = np.concatenate([np.asarray(seg) for seg in segs if len(seg)], axis=0) if any(
            len(seg) for seg in segs) else np.empty((0, 2))
        if not len(pts):
            continue
        frac = np.column_stack([(pts[:, 0] - x0) / (x1 - x0), (pts[:, 1] - y0) / (y1 - y0)])
        inside = np.all((frac > 0.04) & (frac < 0.96), axis=1)  # not on the frame
        if not inside.any():
            continue
        frac, pts = frac[inside], pts[inside]
        j = int(np.argmin(np.hypot(frac[:, 0] - target[0], frac[:, 1] - target[1])))
        placed = [((px - x0) / (x1 - x0), (py - y0) / (y1 - y0)) for px, py in positions]
        if any(np.hypot(frac[j, 0] - a, frac[j, 1] - b) < min_sep for a, b in placed):
            continue
        levels.append(level)
        positions.append((float(pts[j, 0]), float(pts[j, 1])))
    return levels, positions


def _isolines(ax, grid, name: str, fmt: str, target: tuple[float, float], **style):
    """The isolines of ``grid[name]`` with every other level labelled, the labels on a line of
    their own (`_label_positions`), so that the D and I labels do not overlap."""
    cs = ax.contour(grid["lon"], grid["lat"], grid[name], levels=10, zorder=1, **style)
    extent = ((float(np.min(grid["lon"])), float(np.max(grid["lon"]))),
              (float(np.min(grid["lat"])), float(np.max(grid["lat"]))))
    levels, positions = _label_positions(cs, target, extent)
    if positions:
        ax.clabel(cs, levels=levels, fmt=fmt, fontsize=6, inline=True, inline_spacing=4,
                  manual=positions)
    return cs


def plot_trajectories(path: str | Path, runs: Mapping[str, Trajectory], waypoints: Sequence[Sequence[float]],
                      grid: Mapping[str, np.ndarray], title: str) -> Path:
    """Figs 6, 10, 12: trajectories over D and I isolines, the anomaly |ΔB| shaded.

    Every other isoline is labelled, D's labels on the right and I's on the left of the map;
    destinations are numbered in flight order; the origin is an open square drawn above them
    (on a loop it is also the last destination) and named; the legend sits outside the map."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.6, 5.2))
        if np.nanmax(grid["dB"]) > 0:
            shade = ax.contourf(grid["lon"], grid["lat"], grid["dB"], levels=12, cmap="Oranges",
                                alpha=0.55, zorder=0)
            fig.colorbar(shade, cax=ax.inset_axes([1.02, 0.0, 0.03, 1.0]), label="anomaly |ΔB| (nT)")
        _isolines(ax, grid, "D", "D=%.1f°", (0.8, 0.3), colors="0.35", linewidths=0.6, linestyles="--")
        _isolines(ax, grid, "I", "I=%.1f°", (0.06, 0.6), colors="0.55", linewidths=0.6)
        for i, (method, traj) in enumerate(runs.items()):
            z = 3 + (len(runs) - i) / (len(runs) + 1)  # the first method is drawn on top
            ax.plot(traj["lon"], traj["lat"], "-", lw=1.4, color=method_color(method, i),
                    label=method_label(method), zorder=z)
            ax.plot(traj["lon"][-1], traj["lat"][-1], "o", ms=4, color=method_color(method, i), zorder=z)
        wp = np.asarray(waypoints, dtype=float)
        ax.plot(wp[:, 1], wp[:, 0], ":", color="k", lw=0.8, label="straight line", zorder=2)
        ax.plot(wp[1:, 1], wp[1:, 0], "k*", ms=11, label="destination", zorder=5)
        ax.plot(wp[0, 1], wp[0, 0], "s", ms=13, mfc="none", mec="k", mew=1.8, label="origin", zorder=6)
        back = [j for j in range(1, len(wp)) if np.allclose(wp[j], wp[0], atol=1e-6)]
        if len(wp) > 2:
            for j in range(1, len(wp)):
                if j not in back:
                    ax.annotate(str(j), (wp[j, 1], wp[j, 0]), xytext=(6, 6), textcoords="offset points",
                                fontsize=8, fontweight="bold", zorder=7)
        name = "origin" + (f" = destination {back[0]}" if back else "")
        ax.annotate(name, (wp[0, 1], wp[0, 0]), xytext=(10, -14), textcoords="offset points", fontsize=8,
                    fontweight="bold", zorder=7,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.8))
        ax.set_xlabel("longitude (°E)")
        ax.set_ylabel("latitude (°N)")
        ax.set_title(title)
        ax.set_aspect(1.0 / np.cos(np.deg2rad(np.mean(grid["lat"]))))
        shaded = np.nanmax(grid["dB"]) > 0
        ax.legend(loc="upper left", bbox_to_anchor=(1.16 if shaded else 1.02, 1.0), framealpha=0.9,
                  borderaxespad=0.0)
        return save(fig, path)


def _components(traj: Trajectory) -> list[str]:
    return [c[2:] for c in traj if c.startswith("F_")]


def plot_convergence(path: str | Path, runs: Mapping[str, Trajectory], title: str,
                     epsilon: float | None = None) -> Path:
    """Figs 7, 11: F_i(M_k) of eq 8 per component against the iteration k, one panel a method;
    the objective F(M_k) (eq 9, column ``objective``) in black and, given ``epsilon``, the stop
    threshold ε of eq 10 as a dashed line. One legend for all panels, below them (clear of the
    data)."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(runs), 1, figsize=(6.5, 2.2 * len(runs) + 0.6), squeeze=False,
                                 sharey=False, layout="constrained")
        linthresh = 0.1 if epsilon is None else min(0.1, epsilon / 10)
        for ax, (method, traj) in zip(axes[:, 0], runs.items()):
            for j, comp in enumerate(_components(traj)):
                ax.plot(np.arange(len(traj[f"F_{comp}"])), traj[f"F_{comp}"], lw=1.1,
                        color=f"C{j}", label=COMPONENT_LABELS.get(comp, comp))
            if "objective" in traj:
                ax.plot(np.arange(len(traj["objective"])), traj["objective"], lw=1.6, color="k",
                        label="$F(M_k)$")
            if epsilon is not None:
                ax.axhline(epsilon, color="#b2182b", ls="--", lw=1.1, label=f"ε = {epsilon:g}")
            ax.set_yscale("symlog", linthresh=linthresh)
            ax.set_ylim(bottom=0.0)  # F_i >= 0: no empty negative half of the symlog axis
            ax.set_title(f"{method_label(method)}", loc="left")
            ax.set_ylabel("$F_i(M_k)$")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)
        axes[-1, 0].set_xlabel("iteration k")
        fig.suptitle(title)
        return save(fig, path)


def plot_anomaly(path: str | Path, grid: Mapping[str, np.ndarray], title: str) -> Path:
    """Fig 9: the anomaly's ΔBx, ΔBy, ΔBz (nT) over the region."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.3), sharey=True)
        for ax, comp in zip(axes, ("dBx", "dBy", "dBz")):
            vmax = float(np.nanmax(np.abs(grid[comp]))) or 1.0
            im = ax.pcolormesh(grid["lon"], grid["lat"], grid[comp], cmap="RdBu_r", vmin=-vmax,
                               vmax=vmax, shading="auto")
            fig.colorbar(im, ax=ax, shrink=0.85, label="nT")
            ax.set_title(f"Δ{COMPONENT_LABELS[comp[1:]]}")
            ax.set_xlabel("longitude (°E)")
        axes[0].set_ylabel("latitude (°N)")
        fig.suptitle(title)
        fig.tight_layout()
        return save(fig, path)


def _interval(summary: Any, key: str) -> tuple[float, float, float]:
    """(mean, lower error, upper error) of a `Summary`, the interval clipped at 0 for a
    quantity that cannot be negative (`NONNEGATIVE`)."""
    s = clip_interval(summary, 0.0) if key in NONNEGATIVE else summary
    return s.mean, s.mean - s.ci_low, s.ci_high - s.mean


def plot_comparison(ax, comparison: Sequence[tuple[str, float, float]], title: str) -> None:
    """A diverging bar chart of relative changes: per quantity, ours and the paper's (bars from
    a zero line, each labelled with its value), axis limits that show small values of either
    sign."""
    labels = [c[0] for c in comparison]
    ours = np.array([c[1] for c in comparison], dtype=float) * 100
    paper = np.array([np.nan if c[2] is None else c[2] for c in comparison], dtype=float) * 100
    y = np.arange(len(labels))
    h = 0.38
    for values, dy, color, name in ((ours, -h / 2, COLORS["attention-dr"], "ours"),
                                    (paper, h / 2, "0.55", "paper")):
        ax.barh(y + dy, np.nan_to_num(values), height=h, color=color, label=name, zorder=3)
        for yi, v in zip(y + dy, values):
            if np.isfinite(v):
                ax.annotate(f"{v:+.1f}%", (v, yi), xytext=(4 if v >= 0 else -4, 0),
                            textcoords="offset points", ha="left" if v >= 0 else "right",
                            va="center", fontsize=7, zorder=4)
    ax.axvline(0.0, color="k", lw=1.0, zorder=4)
    finite = np.concatenate([ours[np.isfinite(ours)], paper[np.isfinite(paper)]])
    span = max(float(np.max(np.abs(finite))) if finite.size else 1.0, 1.0)
    lo = min(float(finite.min()) if finite.size else 0.0, 0.0)
    hi = max(float(finite.max()) if finite.size else 0.0, 0.0)
    pad = 0.35 * span  # room for the value labels on either side of the zero line
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    ax.set_xlabel("relative change (%)")
    ax.set_title(title)
    ax.legend(loc="lower right", fontsize=7)


def plot_statistics(path: str | Path, summaries: Mapping[str, Mapping[str, Any]],
                    target_km: float, metrics: Sequence[tuple[str, str]],
                    samples: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
                    comparison: Sequence[tuple[str, float, float]] | None = None,
                    comparison_title: str = "relative change") -> Path:
    """Fig 13: mean and 95% CI of each metric per method (bars, the interval clipped at 0 for a
    quantity that cannot be negative), the runs themselves (dots, when ``samples`` gives them),
    and the target distance as a dashed line; with ``comparison`` ((quantity, ours, paper)
    relative changes, `geomagnav.experiments.tables.multi_comparison`) a diverging bar chart of
    them above (`plot_comparison`)."""
    with plt.rc_context(STYLE):
        n = len(metrics)
        if comparison:
            fig = plt.figure(figsize=(max(3.2 * n, 7.0), 6.6), layout="constrained")
            grid = fig.add_gridspec(2, n, height_ratios=[0.8, 1.0])
            plot_comparison(fig.add_subplot(grid[0, :]), comparison, comparison_title)
            axes = [fig.add_subplot(grid[1, i]) for i in range(n)]
        else:
            fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), layout="constrained")
            axes = list(np.atleast_1d(axes))
        methods = list(summaries)
        for ax, (key, label) in zip(axes, metrics):
            stats = [_interval(summaries[m][key], key) for m in methods]
            means = [st[0] for st in stats]
            err = np.nan_to_num(np.array([[st[1] for st in stats], [st[2] for st in stats]]))
            ax.bar(range(len(methods)), means, yerr=err, capsize=4,
                   color=[method_color(m, i) for i, m in enumerate(methods)], alpha=0.6)
            for i, m in enumerate(methods):
                values = np.asarray((samples or {}).get(m, {}).get(key, []), dtype=float)
                jitter = np.random.default_rng(i).uniform(-0.18, 0.18, values.size)  # layout only
                ax.plot(i + jitter, values, ".", ms=3, color="k", alpha=0.5)
            ax.set_xticks(range(len(methods)), [method_label(m) for m in methods], rotation=20,
                          ha="right")
            ax.set_title(label)
            if key in NONNEGATIVE:
                ax.set_ylim(bottom=0.0)
            if key == "distance_km":
                ax.axhline(target_km, color="k", ls="--", lw=1, label=f"target {target_km:.0f} km")
                ax.legend(loc="upper right")
        fig.suptitle("Multi-destination statistics: relative changes (top), mean and 95% CI (bottom)"
                     if comparison else "Multi-destination statistics: mean and 95% CI")
        return save(fig, path)


def _weights(traj: Trajectory, prefix: str) -> np.ndarray | None:
    cols = sorted(c for c in traj if c.startswith(prefix))
    return np.array([np.asarray(traj[c], dtype=float) for c in cols]) if cols else None


def plot_attention(path: str | Path, traj: Trajectory, title: str) -> Path:
    """η (eq 34) per step and the attention weights along the route.

    ``diag_alpha_<j>``: the encoder's local attention on window element j (eq 23-25, diagonal);
    ``diag_beta_<j>``: the decoder's global temporal attention on encoder state j (eq 26-28).
    """
    eta = np.asarray(traj.get("diag_eta", np.full(len(traj["lat"]), np.nan)), dtype=float)
    panels = [(p, w) for p, w in (("local attention α (eq 24)", _weights(traj, "diag_alpha_")),
                                  ("temporal attention β (eq 27)", _weights(traj, "diag_beta_")))
              if w is not None]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1 + max(1, len(panels)), 1, figsize=(6.5, 2.0 + 1.8 * len(panels)),
                                 sharex=True, squeeze=False)
        axes = axes[:, 0]
        k = np.arange(eta.size)
        axes[0].plot(k, eta, ".-", ms=3, lw=0.9, color=COLORS["attention-dr"])
        axes[0].set_ylabel("anomaly weight η")
        axes[0].set_ylim(-0.05, 1.05)
        axes[0].set_title(title)
        for ax, (label, w) in zip(axes[1:], panels):
            im = ax.imshow(w, aspect="auto", origin="lower", cmap="viridis", interpolation="nearest",
                           extent=(-0.5, eta.size - 0.5, 0.5, w.shape[0] + 0.5))
            fig.colorbar(im, cax=ax.inset_axes([1.01, 0.0, 0.02, 1.0]), label="weight")
            ax.set_ylabel("window element")
            ax.set_title(label, loc="left")
            ax.grid(False)
        if not panels:
            axes[1].text(0.5, 0.5, "no attention weights recorded", ha="center",
                         transform=axes[1].transAxes)
        axes[-1].set_xlabel("iteration k")
        return save(fig, path)
