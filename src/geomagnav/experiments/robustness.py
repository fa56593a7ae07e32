"""``geomagnav bench robustness``: random missions with random anomalies and sensor noise.

Beyond the paper. Mission i (seed ``seed + i``, one `numpy.random.Generator` each) draws:

- start and destination uniform in 20-30°N, 130-140°E, 150-500 km apart (UTM straight line);
- with probability 1/2 a peaks-type anomaly (eq 41) over a box of 1-3° a side, and 0-2 induced
  point dipoles (moment log-uniform 5e11-2e13 A·m², sea floor 1-5 km, burial 0.5-3 km); each
  centred on a uniform point of the route's middle 60% plus N(0, 0.3°) per axis, so that it
  matters; the peaks scale is s·(1, 2/3, 1/3) nT on (Bx, By, Bz) as in §4.2, s uniform in
  100-600 with a random sign;
- magnetometer white noise σ ~ U(0, 5) nT per axis, heading execution noise σ ~ U(0, 2)°, speed
  error σ ~ U(0, 3)%.

Each mission is written as a scenario file ``OUT/missions/robust-XXXX.toml`` (rerun one with
``geomagnav run FILE``), with its control ``robust-XXXX-control.toml`` (the same route, noise and
seed without the anomalies); every method flies every mission on the process pool of
`geomagnav.experiments.sweep.run_tasks` (resumable). Reported per method: success rate (Wilson
95% interval), the travelled distance over the straight line (reached missions only), and the
control's success rate.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Optional

import numpy as np
import typer

from geomagnav.errors import InputError
from geomagnav.experiments import io
from geomagnav.experiments.stats import success_rate, summarize
from geomagnav.experiments.sweep import Task, check_backend, resolve_mission, run_tasks
from geomagnav.experiments.tables import Table, method_label

REGION_LAT = (20.0, 30.0)
REGION_LON = (130.0, 140.0)
LEG_KM = (150.0, 500.0)
DEFAULT_METHODS = ("attention-dr", "gradient-2d", "evolutionary", "broyden", "signature", "mpc")


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


def scenario_toml(doc: dict[str, Any]) -> str:
    """TOML text of a scenario mapping: top-level scalars, tables, and ``anomaly`` arrays."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, (dict, list))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list):
            for item in v:
                lines += ["", f"[[{k}]]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def _utm_zone(lon: float) -> int:
    return int((lon + 180.0) // 6.0) + 1


def _route_point(rng: np.random.Generator, a, b) -> tuple[float, float]:
    t = rng.uniform(0.2, 0.8)
    return (a[0] + t * (b[0] - a[0]) + rng.normal(0, 0.3), a[1] + t * (b[1] - a[1]) + rng.normal(0, 0.3))


def random_mission(index: int, seed: int) -> dict[str, Any]:
    """The scenario mapping of robustness mission ``index`` (see the module docstring)."""
    from geomagnav.geo import UTMProjection

    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    while True:
        a = (rng.uniform(*REGION_LAT), rng.uniform(*REGION_LON))
        b = (rng.uniform(*REGION_LAT), rng.uniform(*REGION_LON))
        zone = _utm_zone(0.5 * (a[1] + b[1]))
        e, n = UTMProjection(zone, True, "intl").forward(np.array([a[0], b[0]]), np.array([a[1], b[1]]))
        if LEG_KM[0] <= math.hypot(e[1] - e[0], n[1] - n[0]) / 1000.0 <= LEG_KM[1]:
            break
    anomalies: list[dict[str, Any]] = []
    if rng.random() < 0.5:
        c, half = _route_point(rng, a, b), rng.uniform(0.5, 1.5, size=2)
        s = rng.uniform(100.0, 600.0) * rng.choice([-1.0, 1.0])
        anomalies.append({"type": "peaks", "lat_range": [c[0] - half[0], c[0] + half[0]],
                          "lon_range": [c[1] - half[1], c[1] + half[1]],
                          "scale": [s, 2 * s / 3, s / 3]})
    for _ in range(int(rng.integers(0, 3))):
        c = _route_point(rng, a, b)
        anomalies.append({"type": "dipole", "lat": c[0], "lon": c[1],
                          "seafloor_depth_m": rng.uniform(1000.0, 5000.0),
                          "burial_depth_m": rng.uniform(500.0, 3000.0),
                          "moment": float(np.exp(rng.uniform(np.log(5e11), np.log(2e13))))})
    sigma = rng.uniform(0.0, 5.0)
    return {
        "name": f"robust-{index:04d}",
        "description": f"robustness benchmark mission {index} (seed {seed}): "
                       f"{len(anomalies)} random anomalies, random sensor noise",
        "seed": seed + index,
        "mission": {"start": {"lat": a[0], "lon": a[1]}, "waypoints": [{"lat": b[0], "lon": b[1]}],
                    "epoch": 2021.0, "epsilon": 0.02, "max_iterations": 300},
        "field": {"model": "wmm2020"},
        "projection": {"zone": zone, "northern": True, "ellipsoid": "intl"},
        "sensors": {"magnetometer_noise_nt": [sigma] * 3, "heading_noise_deg": rng.uniform(0.0, 2.0),
                    "speed_sigma": rng.uniform(0.0, 0.03)},
        "anomaly": anomalies,
    }


def _rate_cell(recs: Sequence[dict[str, Any]]) -> str:
    p, lo, hi = success_rate(r["reached"] for r in recs)
    return f"{100 * p:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"


def robustness_table(results: dict[str, list[dict[str, Any]]], straight: Sequence[float],
                     control: dict[str, list[dict[str, Any]]] | None = None) -> Table:
    """Per method: success rate with its Wilson 95% CI, the distance over the straight line, and
    (with ``control``) the success rate on the same routes and noise without the anomalies."""
    rows = []
    for m, recs in results.items():
        ratio = [r["distance_km"] / s for r, s in zip(recs, straight) if r["reached"]]
        st = summarize(ratio)
        rows.append((method_label(m), str(len(recs)), _rate_cell(recs),
                     f"{st.mean:.3f} ± {st.std:.3f}" if st.n > 1 else "—",
                     f"{np.median(ratio):.3f}" if ratio else "—",
                     *((_rate_cell(control[m]),) if control else ())))
    header = ("Method", "Missions", "Success rate [95% CI]", "Distance / straight line (mean ± std)",
              "Median ratio", *(("Success without the anomalies [95% CI]",) if control else ()))
    return Table("robustness", "Robustness: random missions, random anomalies, sensor noise",
                 header, tuple(rows),
                 ("Distance ratio over reached missions only; success = F(M_k) <= ε within 300 steps.",
                  "Without the anomalies: the same routes, noise and seeds with the anomalies removed "
                  "(what the anomalies cost, apart from the route's geometry)."))


def plot_robustness(path: Path, results: dict[str, list[dict[str, Any]]], straight: Sequence[float],
                    control: dict[str, list[dict[str, Any]]] | None = None) -> Path:
    """Success rate (with Wilson CI; hatched: without the anomalies) and the distribution of the
    distance ratio per method."""
    from geomagnav.experiments import figures as F

    plt = F.plt
    methods = list(results)
    with plt.rc_context(F.STYLE):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
        sets = [(results, 0.0, "with anomalies", None)]
        if control:
            sets = [(results, -0.2, "with anomalies", None), (control, 0.2, "without", "//")]
        for data, dx, label, hatch in sets:
            rates = [success_rate(r["reached"] for r in data[m]) for m in methods]
            a1.bar(np.arange(len(methods)) + dx, [100 * r[0] for r in rates], width=0.4 if control else 0.8,
                   yerr=np.array([[100 * (r[0] - r[1]) for r in rates], [100 * (r[2] - r[0]) for r in rates]]),
                   capsize=3, color=[F.method_color(m, i) for i, m in enumerate(methods)], alpha=0.85,
                   hatch=hatch, edgecolor="k" if hatch else None, label=label)
        if control:
            a1.legend(loc="lower right")
        a1.set_xticks(range(len(methods)), [method_label(m) for m in methods], rotation=20)
        a1.set_ylabel("success rate (%)")
        a1.set_ylim(0, 105)
        ratios = [[r["distance_km"] / s for r, s in zip(results[m], straight) if r["reached"]] or [np.nan]
                  for m in methods]
        a2.boxplot(ratios, showfliers=True)
        a2.set_xticks(range(1, len(methods) + 1), [method_label(m) for m in methods], rotation=20)
        a2.axhline(1.0, color="k", ls="--", lw=1)
        a2.set_ylabel("distance / straight line (reached)")
        fig.suptitle(f"Robustness over {len(straight)} random missions")
        fig.tight_layout()
        return F.save(fig, path)


def write_missions(root: Path, missions: int, seed: int, control: bool = True
                   ) -> dict[str, list[tuple[str, str | None]]]:
    """Write missions 0..``missions``-1 of ``seed`` (and, with ``control``, each without its
    anomalies, suffix ``-control``) to ``root/missions``; suffix → [(path, content hash)]."""
    docs = [random_mission(i, seed) for i in range(missions)]
    variants = {"": docs}
    if control:
        variants["-control"] = [{**d, "name": d["name"] + "-control", "anomaly": []} for d in docs]
    return {suffix: [resolve_mission(str(io.atomic_write_text(io.safe_path(root, f"missions/{d['name']}.toml"),
                                                              scenario_toml(d))), None) for d in group]
            for suffix, group in variants.items()}


def run_robustness(out: str | Path, missions: int = 100, seed: int = 0,
                   methods: Sequence[str] = DEFAULT_METHODS, backend: str = "processes",
                   workers: int | None = None, progress: bool = True,
                   scheduler: str | None = None, control: bool = True) -> tuple[Table, Path]:
    """Write the missions, fly every method on each (and, with ``control``, on the same missions
    without their anomalies), and write the table and the figure."""
    from geomagnav.experiments.reproduce import (LEARNED, ensure_model, model_context, model_overrides,
                                                 registered_navigators, straight_line_km)

    if missions < 1:
        raise InputError(f"--missions must be >= 1, got {missions}")
    unknown = [m for m in methods if m not in registered_navigators()]
    if unknown:
        raise InputError(f"unknown method {unknown[0]!r}; available: {', '.join(registered_navigators())}")
    cores = check_backend(backend, scheduler, workers)
    root = io.output_dir(out)
    model_dir = None
    if any(m in LEARNED for m in methods):
        model_dir, _ = ensure_model(root, None, False, cores)
    ctx = model_context(model_dir)
    tasks: dict[str, dict[str, list[Task]]] = {}
    for suffix, files in write_missions(root, missions, seed, control).items():
        tasks[suffix] = {m: [Task(path, m, seed + i, model_overrides(m, model_dir),
                                  scenario_sha256=sha, context=ctx if m in LEARNED else None)
                             for i, (path, sha) in enumerate(files)] for m in methods}
    straight = [straight_line_km(t.scenario) for t in tasks[""][methods[0]]]
    everything = [t for per in tasks.values() for ts in per.values() for t in ts]
    results, _ = run_tasks(everything, root, backend=backend, workers=workers,
                           scheduler=scheduler, progress=progress, desc="robustness")
    per = {s: {m: [results[t.key] for t in ts] for m, ts in group.items()} for s, group in tasks.items()}
    table = robustness_table(per[""], straight, per.get("-control"))
    io.atomic_write_text(root / "robustness.md", table.markdown())
    io.atomic_write_text(root / "robustness.csv", table.csv())
    fig = plot_robustness(root / "robustness.png", per[""], straight, per.get("-control"))
    return table, fig


def bench_command(
    name: Annotated[str, typer.Argument(help="benchmark to run: robustness")],
    missions: Annotated[int, typer.Option(min=1, help="random missions")] = 100,
    seed: Annotated[int, typer.Option(min=0, help="seed of mission 0 (mission i uses seed + i)")] = 0,
    methods: Annotated[Optional[str], typer.Option(help="comma-separated navigators")] = None,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("results/robustness"),
    backend: Annotated[str, typer.Option(help="serial, processes or dask")] = "processes",
    workers: Annotated[Optional[int], typer.Option(min=1, help="worker processes")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        help="Dask scheduler host:port (with --backend dask) [default: a LocalCluster on 127.0.0.1]")] = None,
    control: Annotated[bool, typer.Option(help="also fly each mission without its anomalies")] = True,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
) -> None:
    """Benchmarks beyond the paper; robustness: success rate and distance on random missions."""
    if name != "robustness":
        raise InputError(f"unknown benchmark {name!r}; available: robustness")
    chosen = tuple(m.strip() for m in methods.split(",") if m.strip()) if methods else DEFAULT_METHODS
    t0 = time.perf_counter()
    table, fig = run_robustness(out, missions, seed, chosen, backend, workers, progress, scheduler,
                                control)
    typer.echo(table.markdown())
    typer.echo(f"wrote {fig} and {fig.with_suffix('.md')} in {time.perf_counter() - t0:.1f} s")
