"""Tables 1 and 2 and the §4.3 statistics, as Markdown and CSV, the paper's values beside ours.

Input rows are the JSON summaries ``run_one`` returns (``reached``, ``arrived``, ``miss_km``,
``steps``, ``distance_km``, ``deviation``, ``heading_variance``, ``arrival``). Heading angle
variance is our reading of eq 39 (mean squared difference between executed heading and true
bearing to the destination, deg²); the paper's unit is not stated, so its column is printed as
published.

Presentation rules, shared by every table of the report:

- one display name per navigator (`DISPLAY_NAMES`, `method_label`), in tables and figure
  legends alike; the paper's own rows keep the paper's name (`PUBLISHED_NAMES`, Source "paper");
- one number format per quantity (`DECIMALS` for a single value, `SUMMARY_DECIMALS` for
  mean ± std [CI]): fixed decimals, never scientific notation, so a column lines up;
- the confidence interval of a quantity that cannot be negative (`NONNEGATIVE`) is clipped at 0
  (`geomagnav.experiments.stats.clip_interval`, which says why), and the note says so.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from geomagnav.experiments.paper import PAPER_MULTI, PAPER_TABLES
from geomagnav.experiments.stats import Summary, clip_interval, relative_change

# The display name of every registered navigator (a plugin's name is shown as registered).
DISPLAY_NAMES = {"attention-dr": "Attention-DR (geomagnav)", "attention-dr-paper": "Attention-DR (as printed)",
                 "evolutionary": "Evolutionary", "gradient-2d": "2-D approach", "broyden": "Broyden",
                 "mpc": "MPC", "signature": "Signature", "oracle": "Oracle (truth)",
                 "ta-lstm-only": "TA-LSTM only", "lstm-no-attention": "LSTM without attention",
                 "mle-gate": "MLE gate", "inclination-only": "Inclination only",
                 "td3-gradient": "TD3 (gradient)", "ppo-lstm": "PPO-LSTM",
                 "distilled": "Distilled (TD3 teachers)"}
PAPER_NAMES = DISPLAY_NAMES  # the former name of the mapping
PUBLISHED_NAMES = {"attention-dr": "Attention-DR"}  # the paper's own rows

# Decimals per quantity: a single value, and the cells mean ± std [CI] over runs.
DECIMALS = {"distance_km": 3, "steps": 0, "heading_variance": 4, "deviation": 4, "miss_km": 2}
SUMMARY_DECIMALS = {"distance_km": 1, "steps": 1, "heading_variance": 2, "deviation": 4, "miss_km": 2}
# Quantities that cannot be negative: their confidence intervals are clipped at 0.
NONNEGATIVE = frozenset({"distance_km", "steps", "heading_variance", "deviation", "miss_km"})
CLIP_NOTE = ("Intervals of quantities that cannot be negative (steps, distances, deviation, "
             "heading variance, miss) are clipped at 0: the t-interval is symmetric and with few "
             "runs reaches below 0; clipping removes only impossible values and keeps its coverage.")

TABLE_TITLES = {"table1": "Table 1: navigation free from geomagnetic anomalies (§4.1, paper-clean)",
                "table2": "Table 2: navigation under the geomagnetic anomaly (§4.2, paper-anomaly)"}

ROWS = (("arrival", "Arrival location"), ("distance_km", "Travelled distance (km)"),
        ("steps", "Navigation steps"), ("heading_variance", "Heading angle variance (deg²)"),
        ("deviation", "Navigation deviation"), ("reached", "Reached"), ("arrived", "Arrived"),
        ("miss_km", "Miss (km)"))
MULTI_METRICS = (("steps", "Iterations"), ("heading_variance", "Heading variance (deg²)"),
                 ("distance_km", "Travelled distance (km)"))


@dataclass(frozen=True)
class Table:
    """A rendered table: title, header, rows (strings), notes; ``markdown()`` and ``csv()``."""

    name: str
    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    notes: tuple[str, ...] = ()

    def markdown(self) -> str:
        lines = [f"### {self.title}", "", "| " + " | ".join(self.header) + " |",
                 "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        if self.notes:
            lines += [""] + [f"*{n}*" for n in self.notes]
        return "\n".join(lines) + "\n"

    def csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.header)
        w.writerows(self.rows)
        return buf.getvalue()


def method_label(method: str) -> str:
    """The display name of navigator ``method`` (`DISPLAY_NAMES`; else the name itself)."""
    return DISPLAY_NAMES.get(method, method)


def number(value: Any, decimals: int) -> str:
    """``value`` with ``decimals`` fixed decimals; "—" for a missing or non-finite value."""
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return "—"
    if not math.isfinite(value):
        return "—"
    return f"{value:.{decimals}f}"


def percent(value: float, decimals: int = 1, sign: bool = True) -> str:
    """A fraction as a percentage (0.061 → "+6.1%"); "—" if not finite."""
    if value is None or not math.isfinite(value):
        return "—"
    return f"{100 * value:{'+' if sign else ''}.{decimals}f}%"


def rate_cell(flags, decimals: int = 0) -> str:
    """Share of ``True`` with its Wilson 95% interval, "62% [31, 86]"; "—" without runs."""
    from geomagnav.experiments.stats import success_rate

    p, lo, hi = success_rate(flags)
    if not math.isfinite(p):
        return "—"
    return f"{100 * p:.{decimals}f}% [{100 * lo:.{decimals}f}, {100 * hi:.{decimals}f}]"


def _cell(metric: str, value: Any) -> str:
    if value is None:
        return "—"
    if metric == "arrival":
        lat, lon = (value["lat"], value["lon"]) if isinstance(value, Mapping) else value
        return f"({lat:.3f}°N, {lon:.3f}°E)"
    if metric in ("reached", "arrived"):
        return "yes" if value else "no"
    return number(value, DECIMALS.get(metric, 3))


def paper_table(name: str, results: Mapping[str, Mapping[str, Any]],
                notes: Sequence[str] = ()) -> Table:
    """Table 1 or 2: a row per method with our values, and below it the paper's when published.

    ``results`` maps method → summary (the JSON record of a run).
    """
    paper = PAPER_TABLES[name]
    header = ("Method", "Source", *(label for _, label in ROWS))
    rows = []
    for m, ours in results.items():
        rows.append((method_label(m), "ours", *(_cell(k, ours.get(k)) for k, _ in ROWS)))
        if m in paper:
            published = {**paper[m], "reached": name == "table1" or m == "attention-dr"}
            rows.append((PUBLISHED_NAMES.get(m, method_label(m)), "paper",
                         *(_cell(k, published.get(k)) for k, _ in ROWS)))
    radius = next((r["arrival_radius_km"] for r in results.values() if "arrival_radius_km" in r), None)
    within = f" ({radius:.1f} km here, 2 cruise moves)" if radius is not None else " (2 cruise moves)"
    base_notes = ("Heading angle variance: our reading of eq 39, the mean over all moves of the "
                  "squared wrapped difference between executed heading and true bearing to the "
                  "destination (deg²); the paper does not state its unit.",
                  "Reached: the map-free stop, F(M_k) <= ε (eq 10); Arrived: the true position ends "
                  f"within the arrival radius of the destination{within}; Miss: the true distance "
                  "from the arrival to the destination (km). The paper reports neither of the last "
                  "two (—).",
                  "Evolutionary and 2-D approach are documented reconstructions of the baselines "
                  "(their code is not public).")
    return Table(name, TABLE_TITLES[name], header, tuple(rows), base_notes + tuple(notes))


def summary_cell(metric: str, s: Summary, decimals: int | None = None) -> str:
    """mean ± std [95% CI] of ``metric`` with its decimals (`SUMMARY_DECIMALS`), the interval
    clipped at 0 for a quantity in `NONNEGATIVE`."""
    d = SUMMARY_DECIMALS.get(metric, 3) if decimals is None else decimals
    if s.n == 0:
        return "—"
    if s.n == 1 or not math.isfinite(s.std):
        return f"{s.mean:.{d}f} (n=1)"
    if metric in NONNEGATIVE:
        s = clip_interval(s, 0.0)
    return f"{s.mean:.{d}f} ± {s.std:.{d}f} [{s.ci_low:.{d}f}, {s.ci_high:.{d}f}]"


def multi_comparison(summaries: Mapping[str, Mapping[str, Summary]], target_km: float,
                     ours: str = "attention-dr", reference: str = "gradient-2d"
                     ) -> list[tuple[str, float, float]]:
    """§4.3 as the paper compares: (quantity, ours, the paper's) for the relative change of
    ``ours``' mean over ``reference``'s for each metric, then ``ours``' travelled distance over
    the target; empty without both methods."""
    if ours not in summaries or reference not in summaries:
        return []
    a, b = summaries[ours], summaries[reference]
    rows = [(label, relative_change(a[k].mean, b[k].mean), PAPER_MULTI[k]) for k, label in MULTI_METRICS]
    rows.append(("Over target distance", relative_change(a["distance_km"].mean, target_km),
                 PAPER_MULTI["over_target"]))
    return rows


def multi_table(summaries: Mapping[str, Mapping[str, Summary]], target_km: float,
                ours: str = "attention-dr", reference: str = "gradient-2d",
                noise_model: str = "") -> Table:
    """§4.3 statistics: per method mean ± std [95% CI] of each metric, then the comparison.

    ``summaries`` maps method → metric → `Summary` over the seeded runs. The comparison is three
    rows: ``ours`` relative to ``reference`` in our runs, the same as the paper prints it, and
    their difference in percentage points (the last column: ``ours``' distance over the target).
    """
    header = ("Method", "Runs", *(label for _, label in MULTI_METRICS), "Over target distance")
    rows = []
    for m, per in summaries.items():
        over = relative_change(per["distance_km"].mean, target_km)
        rows.append((method_label(m), str(per["steps"].n),
                     *(summary_cell(k, per[k]) for k, _ in MULTI_METRICS), percent(over)))
    comparison = multi_comparison(summaries, target_km, ours, reference)
    if comparison:
        a, b = method_label(ours), method_label(reference)
        runs = f"{summaries[ours]['steps'].n} vs {summaries[reference]['steps'].n}"
        rows.append((f"{a} vs {b}: ours", runs, *(percent(o) for _, o, _ in comparison)))
        rows.append((f"Attention-DR vs {b}: paper", "50", *(percent(p) for _, _, p in comparison)))
        rows.append(("Difference, ours − paper (percentage points)", "",
                     *(f"{100 * (o - p):+.1f} pp" if math.isfinite(o) else "—"
                       for _, o, p in comparison)))
    notes = [f"Target distance: {target_km:.1f} km, the sum of the legs' straight lines.",
             "Cells: mean ± std [95% Student-t confidence interval of the mean].", CLIP_NOTE,
             "Comparison rows: the relative change of the first method's mean over the second's, "
             "(A − B) / B, for each metric; in the last column, the first method's travelled "
             "distance over the target, which is what the paper prints (+6.1%). ours − paper: "
             "the difference of the two rows, in percentage points."]
    if noise_model:
        notes.append(f"Noise model of the runs: {noise_model}")
    return Table("multi", "§4.3: multi-destination statistics (paper-multi)", header,
                 tuple(rows), tuple(notes))


SEED_METRICS = (("steps", "Steps"), ("distance_km", "Travelled distance (km)"),
                ("deviation", "Deviation"), ("heading_variance", "Heading variance (deg²)"),
                ("miss_km", "Miss (km)"))


def seed_table(name: str, title: str, runs: Mapping[str, Sequence[Mapping[str, Any]]]) -> Table:
    """Per method over seeded runs: reached and arrived rates, and mean ± std [95% CI] of each
    metric."""
    from geomagnav.experiments.stats import as_float, summarize

    rows = []
    for m, recs in runs.items():
        rows.append((method_label(m), str(len(recs)), rate_cell(bool(r["reached"]) for r in recs),
                     rate_cell(bool(r.get("arrived")) for r in recs),
                     *(summary_cell(k, summarize(as_float(r.get(k)) for r in recs)) for k, _ in SEED_METRICS)))
    header = ("Method", "Runs", "Reached [95% CI]", "Arrived [95% CI]", *(label for _, label in SEED_METRICS))
    return Table(name, title, header, tuple(rows),
                 ("Seeds 0..n-1 of the scenario's noise model; cells: mean ± std [95% CI of the mean]; "
                  "reached (F(M_k) <= ε, map-free) and arrived (the true position within the arrival "
                  "radius): Wilson interval.", CLIP_NOTE))
