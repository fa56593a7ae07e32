"""``geomagnav reproduce``: every table and figure of the paper's §4, ours beside the paper's.

Steps: (1) load the TA-LSTM (``--model``, else the model shipped with the package, else one
trained with the paper's config and cached in ``OUT/model``); (2) run, on the process pool of
`geomagnav.experiments.executor.run_tasks` (results saved as they finish, so a rerun resumes):
every navigator on ``paper-clean`` and ``paper-anomaly`` at the scenario seed, with trajectories;
the multi-destination loop ``paper-multi`` for the figure; ``--seeds`` seeded repeats of the
Table 1-2 runs; and ``--runs`` seeded runs of attention-dr and gradient-2d on ``paper-multi`` for
the §4.3 statistics; (3) write the acceptance targets (measured, PASS/FAIL), Tables 1, 2 and their
seed repeats, the §4.3 statistics (Markdown + CSV), the figures (PNG) and ``report.html``; beyond
the paper, a small world robustness section (``--world-missions``,
`geomagnav.experiments.robustness.world_report`) and the real crust (``--crust-seeds``,
`geomagnav.experiments.crust.crust_report`: the paper's scenarios beside their WMMHR2025-crust
versions, the gradients along the routes).
"""

from __future__ import annotations

import hashlib
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geomagnav.core.errors import ConfigError, ModelFileError
from geomagnav.core import fileio
from geomagnav.core.registry import available_navigators
from geomagnav.experiments.crust import crust_report
from geomagnav.experiments.report import Figure, write_report
from geomagnav.experiments.robustness import REPORT_WORLD_MISSIONS, world_report
from geomagnav.experiments.stats import as_float, summarize
from geomagnav.experiments.executor import Task, check_backend, run_tasks
from geomagnav.experiments.paper import TARGETS
from geomagnav.experiments.tables import (MULTI_METRICS, NONNEGATIVE, TABLE_TITLES, Table,
                                          method_label, multi_comparison, multi_table, paper_table,
                                          seed_table)

PAPER_METHODS = ("attention-dr-paper", "attention-dr", "evolutionary", "gradient-2d")
EXTRA_METHODS = ("broyden", "mpc", "signature", "oracle", "ta-lstm-only", "lstm-no-attention",
                 "mle-gate", "inclination-only", "td3-gradient", "ppo-lstm", "distilled")
STATS_METHODS = ("attention-dr-paper", "attention-dr", "gradient-2d")
MULTI_FIGURE_METHODS = ("attention-dr", "gradient-2d", "broyden")
LEARNED = ("attention-dr", "attention-dr-paper", "ta-lstm-only", "lstm-no-attention", "mle-gate")
TRAJECTORY_RUNNER = "geomagnav.experiments.reproduce:run_with_trajectory"
TRAJECTORY_COLUMNS = ("lat", "lon", "leg", "k", "heading_exec", "bearing_true", "objective",
                      "diag_eta", "diag_theta_calc", "diag_theta_pred")
TRAJECTORY_PREFIXES = ("F_", "diag_alpha_", "diag_beta_")
REPORT_CRUST_SEEDS = 10  # seeds 0-9 of the real-crust section


def run_with_trajectory(task: dict[str, Any]) -> dict[str, Any]:
    """Runner: the record of `geomagnav.experiments.run.run_one` plus the plotted columns."""
    from geomagnav.experiments.run import result_record, run_scenario

    sc, result, seed = run_scenario(task["scenario"], task["method"], task.get("seed"),
                                    task.get("overrides") or {}, warn_domain=False)
    record = result_record(sc, task["method"], seed, result)
    record["trajectory"] = {c: v for c, v in result.trajectory.items()
                            if c in TRAJECTORY_COLUMNS or c.startswith(TRAJECTORY_PREFIXES)}
    return record


# --------------------------------------------------------------------------- model


def ensure_model(out: Path, model: Path | None, retrain: bool, workers: int, progress: bool = False
                 ) -> tuple[str | None, str]:
    """The model directory to use (None: the shipped default) and how it was obtained;
    ``progress``: show the training's bars (survey missions, epochs) when it trains."""
    from geomagnav.sim.scenario import load_scenario
    from geomagnav.learning.config import load_training_config
    from geomagnav.learning.io import load_model
    from geomagnav.learning.navigators import NO_ATTENTION_STEM, PAPER_STEM
    from geomagnav.learning.training import train_and_save

    stems = ("model", NO_ATTENTION_STEM, PAPER_STEM)

    def loads(directory: Path | None) -> bool:
        try:
            for stem in stems:
                load_model(directory, stem=stem)
        except ModelFileError:
            return False
        return True

    if model is not None:
        if not loads(model):
            for stem in stems:
                load_model(model, stem=stem)  # raises the precise ModelFileError
        return str(Path(model).resolve()), f"given: {model}"
    cache = fileio.safe_path(out, "model")
    if not retrain and loads(None):
        return None, "the model shipped with the package"
    if not retrain and loads(cache):
        return str(cache), f"cached: {cache}"
    t0 = time.perf_counter()
    print(f"training the TA-LSTM networks (the geomagnav and paper presets) into {cache} ...", file=sys.stderr)
    for preset, stem, ablation in (("geomagnav", "model", True), ("paper", PAPER_STEM, False)):
        cfg = load_training_config(preset=preset)  # as `geomagnav train --preset` trains them
        train_and_save(cfg, load_scenario(cfg.data.base_scenario).spec, cache, ablation=ablation, progress=progress,
                       workers=workers, stem=stem)
    return str(cache), f"trained with the geomagnav and paper presets in {time.perf_counter() - t0:.1f} s -> {cache}"


# --------------------------------------------------------------------------- tasks


def model_context(model_dir: str | None) -> str | None:
    """Hash of a model directory's files (None for the shipped model: the code hash covers it)."""
    if model_dir is None:
        return None
    files = sorted(p for p in Path(model_dir).iterdir() if p.suffix in (".json", ".safetensors"))
    return fileio.config_hash({p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in files})


def model_overrides(method: str, model_dir: str | None) -> tuple[tuple[str, Any], ...]:
    """The scenario override that points a learned navigator at ``model_dir`` (none otherwise)."""
    return ((f"methods.{method}.model", model_dir),) if method in LEARNED and model_dir else ()


def plan(runs: int, model_dir: str | None, methods: Sequence[str], seeds: int = 0
         ) -> dict[str, list[Task]]:
    """The reproduction's tasks by purpose: tables (+ figures), the multi figure, statistics,
    and ``seeds`` seeded repeats of every Table 1-2 run."""
    from geomagnav.sim.scenario import load_scenario

    default_seed = {name: load_scenario(name).config.seed
                    for name in ("paper-clean", "paper-anomaly", "paper-multi")}
    ctx = model_context(model_dir)

    def task(scenario: str, method: str, seed: int, runner: str | None = None) -> Task:
        learned = method in LEARNED
        return Task(scenario, method, seed, model_overrides(method, model_dir), runner=runner,
                    context=ctx if learned else None)

    tables = [task(sc, m, default_seed[sc], TRAJECTORY_RUNNER)
              for sc in ("paper-clean", "paper-anomaly") for m in methods]
    multi_fig = [task("paper-multi", m, default_seed["paper-multi"], TRAJECTORY_RUNNER)
                 for m in MULTI_FIGURE_METHODS if m in methods]
    stats = [task("paper-multi", m, s) for m in STATS_METHODS if m in methods for s in range(runs)]
    repeats = [task(sc, m, s) for sc in ("paper-clean", "paper-anomaly") for m in methods
               for s in range(seeds)]
    return {"tables": tables, "multi_figure": multi_fig, "stats": stats, "seeds": repeats}


def noise_model(scenario: str = "paper-multi") -> str:
    """The sensor and environment noise a scenario's runs draw from, in words (from its file)."""
    from geomagnav.sim.scenario import load_scenario

    c = load_scenario(scenario).config
    s, cur = c.sensors, c.current
    parts = [f"magnetometer white noise σ = {', '.join(f'{x:g}' for x in s.magnetometer_noise_nt)} nT "
             f"(Bx, By, Bz)",
             f"bias {', '.join(f'{x:g}' for x in s.magnetometer_bias_nt)} nT",
             f"heading execution noise σ = {s.heading_noise_deg:g}°",
             f"speed error σ = {100 * s.speed_sigma:g}% (bias {100 * s.speed_bias:g}%)"]
    if s.dropout_probability or s.outlier_probability:
        parts.append(f"dropouts p = {s.dropout_probability:g}, outliers p = "
                     f"{s.outlier_probability:g} of {s.outlier_nt:g} nT")
    parts.append("no ocean current" if cur.kind == "none" else f"{cur.kind} current")
    return (f"{'; '.join(parts)} (the [sensors] and [current] tables of {scenario}); run i uses "
            f"seed i, which seeds independent generators per noise source (numpy SeedSequence).")


def straight_line_km(scenario: str) -> float:
    """Sum of the legs' straight lines in the scenario's UTM projection, km."""
    from geomagnav.sim.routes import leg_lengths_km
    from geomagnav.sim.scenario import load_scenario

    sc = load_scenario(scenario)
    return math.fsum(leg_lengths_km(sc.projection, [sc.spec.start, *sc.spec.waypoints]))


# --------------------------------------------------------------------------- outputs

def _measured(r: dict[str, Any]) -> str:
    arrived = ""
    if "arrived" in r:
        miss = r.get("miss_km")
        arrived = (f"{'arrived' if r['arrived'] else 'not arrived'}"
                   + (f" (miss {miss:.2f} km)" if isinstance(miss, (int, float)) else "") + ", ")
    return (f"{'reached' if r['reached'] else 'not reached'}, {arrived}{r['steps']} steps, "
            f"{r['distance_km']:.1f} km, deviation {r['deviation']:.4f}")


def targets_table(by: dict[tuple[str, str], dict[str, Any]], over_target: float | None) -> Table:
    """Each acceptance target with what this reproduction measured and PASS/FAIL."""
    rows = []
    for scenario, method, text, check in TARGETS:
        r = by.get((scenario, method))
        if r is None:
            continue
        rows.append((scenario, method_label(method), text, _measured(r), "PASS" if check(r, by) else "FAIL"))
    if over_target is not None:
        rows.append(("paper-multi", method_label("attention-dr"),
                     "<= 3% over the target distance (mean of the runs)",
                     f"{100 * over_target:+.1f}%", "PASS" if over_target <= 0.03 else "FAIL"))
    return Table("targets", "Acceptance targets: measured here", ("Scenario", "Method", "Target",
                 "Measured", "Result"), tuple(rows),
                 ("Single runs at the scenario seed; never tuned to these thresholds. The targets "
                  "test the map-free stop (reached, F <= ε); arrived: the true position within the "
                  "arrival radius (2 cruise moves) of the destination.",))


@dataclass
class ReproduceOutcome:
    out: Path
    tables: list[Table]
    figures: list[Figure]
    seconds: dict[str, float]
    results: dict[str, dict[str, Any]]


def _field_grid(scenario: str, lat_range, lon_range, n: int = 140):
    from geomagnav.experiments.figures import field_grid
    from geomagnav.sim.scenario import load_scenario

    sc = load_scenario(scenario)
    return field_grid(sc.field, lat_range, lon_range, sc.spec.epoch, -sc.spec.depth_m, n,
                      sc.field.anomalies)


def _box(trajs: Sequence[dict], pts: Sequence[Sequence[float]], pad: float = 0.4):
    lat = np.concatenate([np.asarray(t["lat"]) for t in trajs] + [np.array([p[0] for p in pts])])
    lon = np.concatenate([np.asarray(t["lon"]) for t in trajs] + [np.array([p[1] for p in pts])])
    return ((float(np.nanmin(lat)) - pad, float(np.nanmax(lat)) + pad),
            (float(np.nanmin(lon)) - pad, float(np.nanmax(lon)) + pad))


def write_outputs(root: Path, tasks: dict[str, list[Task]], results: dict[str, dict[str, Any]],
                  runs: int) -> tuple[list[Table], list[Figure]]:
    """Tables (Markdown, CSV) and figures (PNG) from the finished runs."""
    from geomagnav.experiments import figures as F
    from geomagnav.sim.scenario import load_scenario

    by = {(t.scenario, t.method): results[t.key] for t in tasks["tables"] + tasks["multi_figure"]}
    tables, figs = [], []
    L = method_label
    notes = {"paper-clean": f"Extra rows beyond the paper: {L('broyden')}, {L('mpc')}, {L('signature')}, "
                            f"{L('oracle')} (not map-free: the straight-line lower bound) and the "
                            "Attention-DR ablations.",
             "paper-anomaly": f"Ablations: {L('ta-lstm-only')} (η = 0), {L('lstm-no-attention')} "
                              f"(uniform attention), {L('mle-gate')} (hold-course predictor instead "
                              "of the network)."}
    for name, scenario, fig_no in (("table1", "paper-clean", 6), ("table2", "paper-anomaly", 10)):
        rows = {t.method: by[(scenario, t.method)] for t in tasks["tables"] if t.scenario == scenario}
        straight = straight_line_km(scenario)
        tables.append(paper_table(name, rows, (notes[scenario], f"Straight-line limit: "
                                               f"{straight:.2f} km (UTM).")))
        trajs = {m: r["trajectory"] for m, r in rows.items() if m in PAPER_METHODS}
        sc = load_scenario(scenario)
        plan_pts = [sc.spec.start, *sc.spec.waypoints]
        grid = _field_grid(scenario, *_box(list(trajs.values()), plan_pts))
        if scenario == "paper-anomaly":  # the figures in the report's order (Fig 9 first)
            figs.append(Figure("fig9", F.plot_anomaly(
                root / "figures" / "fig9_anomaly.png", _field_grid(scenario, (19.5, 23.5),
                                                                    (132.5, 136.5)),
                "The §4.2 anomaly (eq 41: 600·, 400·, 200·peaks nT)"),
                "Fig 9: the anomaly added to Bx, By, Bz (nT)."))
        figs.append(Figure(f"fig{fig_no}", F.plot_trajectories(
            root / "figures" / f"fig{fig_no}_trajectories_{scenario}.png", trajs, plan_pts, grid,
            f"Trajectories, {scenario} (Fig {fig_no})"),
            f"Fig {fig_no}: trajectories on {scenario} over D (dashed) and I (solid) isolines"
            + ("; the anomaly |ΔB| shaded." if scenario == "paper-anomaly" else ".")))
        conv_no = 7 if scenario == "paper-clean" else 11
        eps = sc.spec.epsilon[0]
        figs.append(Figure(f"fig{conv_no}", F.plot_convergence(
            root / "figures" / f"fig{conv_no}_convergence_{scenario}.png", trajs,
            f"Convergence F_i(M_k), {scenario} (Fig {conv_no})", epsilon=eps),
            f"Fig {conv_no}: convergence F_i(M_k) of eq 8 per component on {scenario}, the "
            f"objective F(M_k) (black) and the stop threshold ε = {eps:g} (dashed)."))
        if "attention-dr" in rows:
            figs.append(Figure(f"attention-{scenario}", F.plot_attention(
                root / "figures" / f"attention_{scenario}.png", rows["attention-dr"]["trajectory"],
                f"Attention-DR on {scenario}: η and attention weights"),
                f"Attention-DR on {scenario}: anomaly weight η (eq 34) and attention weights "
                f"along the route."))

    multi = {t.method: by[("paper-multi", t.method)]["trajectory"] for t in tasks["multi_figure"]}
    sc = load_scenario("paper-multi")
    plan_pts = [sc.spec.start, *sc.spec.waypoints]
    figs.append(Figure("fig12", F.plot_trajectories(
        root / "figures" / "fig12_trajectories_paper-multi.png", multi, plan_pts,
        _field_grid("paper-multi", *_box(list(multi.values()), plan_pts)),
        "Multi-destination navigation, paper-multi (Fig 12)"),
        "Fig 12: multi-destination trajectories (seed of the scenario file)."))

    for name, scenario in (("table1-seeds", "paper-clean"), ("table2-seeds", "paper-anomaly")):
        repeats = [t for t in tasks["seeds"] if t.scenario == scenario]
        if repeats:
            per: dict[str, list] = {}
            for t in repeats:
                per.setdefault(t.method, []).append(results[t.key])
            n = len(next(iter(per.values())))
            tables.append(seed_table(name, f"{TABLE_TITLES[name[:6]].split(':')[0]} over {n} seeds "
                                     f"({scenario})", per))

    target = straight_line_km("paper-multi")
    summaries, samples = {}, {}
    for m in STATS_METHODS:
        done = [results[t.key] for t in tasks["stats"] if t.method == m]
        if done:
            samples[m] = {k: [as_float(r[k]) for r in done] for k, _ in MULTI_METRICS}
            summaries[m] = {k: summarize(v, lower=0.0 if k in NONNEGATIVE else None)
                            for k, v in samples[m].items()}
    tables.append(multi_table(summaries, target, noise_model=noise_model()))
    over = (summaries["attention-dr"]["distance_km"].mean / target - 1.0
            if "attention-dr" in summaries else None)
    tables.insert(0, targets_table(by, over))
    figs.append(Figure("fig13", F.plot_statistics(
        root / "figures" / "fig13_statistics_paper-multi.png", summaries, target, MULTI_METRICS,
        samples, comparison=multi_comparison(summaries, target),
        comparison_title=f"{method_label('attention-dr')} relative to {method_label('gradient-2d')}: "
                         f"ours beside the paper's"),
        f"Fig 13: §4.3 statistics over {runs} seeded runs: the relative change of Attention-DR "
        f"over the 2-D approach, ours beside the paper's (diverging bars, values labelled), and "
        f"each metric's mean with its 95% CI (clipped at 0) and the runs; dashed: the target "
        f"distance."))
    for t in tables:
        fileio.atomic_write_text(root / "tables" / f"{t.name}.md", t.markdown())
        fileio.atomic_write_text(root / "tables" / f"{t.name}.csv", t.csv())
    return tables, figs


def reproduce(out: str | Path = "results", runs: int = 50, *, seeds: int = 10,
              backend: str = "processes", workers: int | None = None,
              scheduler: str | None = None, model: Path | None = None, retrain: bool = False,
              extras: bool = True, progress: bool = True,
              world_missions: int = REPORT_WORLD_MISSIONS, crust_seeds: int = REPORT_CRUST_SEEDS
              ) -> ReproduceOutcome:
    """Run the reproduction into ``out`` (see the module docstring); returns what it wrote."""
    if runs < 2:
        raise ConfigError(f"--runs must be >= 2 for a confidence interval, got {runs}")
    if seeds < 0:
        raise ConfigError(f"--seeds must be >= 0, got {seeds}")
    if world_missions < 0:
        raise ConfigError(f"--world-missions must be >= 0, got {world_missions}")
    if crust_seeds < 0:
        raise ConfigError(f"--crust-seeds must be >= 0, got {crust_seeds}")
    cores = check_backend(backend, scheduler, workers)
    t0 = time.perf_counter()
    root = fileio.output_dir(out)
    model_dir, model_how = ensure_model(root, model, retrain, cores, progress)
    t_model = time.perf_counter()
    registered = set(available_navigators())
    methods = [m for m in (*PAPER_METHODS, *(EXTRA_METHODS if extras else ())) if m in registered]
    tasks = plan(runs, model_dir, methods, seeds)
    everything = tasks["stats"] + tasks["seeds"] + tasks["tables"] + tasks["multi_figure"]
    results, resumed = run_tasks(everything, root, backend=backend, workers=workers,
                                 scheduler=scheduler, progress=progress, desc="reproduce")
    t_runs = time.perf_counter()
    tables, figs = write_outputs(root, tasks, results, runs)
    t_outputs = time.perf_counter()
    if world_missions:
        world_tables, world_figs = world_report(root, world_missions, 0, methods, model_dir,
                                                backend=backend, workers=workers,
                                                scheduler=scheduler, progress=progress)
        tables, figs = tables + world_tables, figs + world_figs
    t_world = time.perf_counter()
    if crust_seeds:
        crust_tables, crust_figs = crust_report(root, crust_seeds, methods, model_dir,
                                                backend=backend, workers=workers,
                                                scheduler=scheduler, progress=progress)
        tables, figs = tables + crust_tables, figs + crust_figs
    seconds = {"model": t_model - t0, "runs": t_runs - t_model, "outputs": t_outputs - t_runs,
               "world": t_world - t_outputs, "crust": time.perf_counter() - t_world}
    seconds["total"] = time.perf_counter() - t0
    details = [("package version", fileio.package_version()), ("model", model_how),
               ("runs", f"{len(everything)} ({resumed} resumed from {root / 'runs'})"),
               ("backend", f"{backend}, {workers or 'all'} workers"),
               ("wall time", ", ".join(f"{k} {v:.1f} s" for k, v in seconds.items()))]
    intro = ["Yang et al., “A Bionic Data-driven Approach for Long-distance Underwater Navigation "
             "with Anomaly Resistance”, §4, reproduced by geomagnav: our numbers beside the "
             "paper's published values.",
             "Scenarios: paper-clean (§4.1), paper-anomaly (§4.2, eq 41 peaks anomaly) and "
             "paper-multi (§4.3). Every run is seeded; per-run results with seed, config hash and "
             "package version are in runs/*.json.",
             f"§4.3 noise model: {noise_model()}"]
    write_report(root / "report.html", "geomagnav: reproduction of the paper's §4", intro,
                 tables, figs, details)
    fileio.atomic_write_json(root / "summary.json", {
        "seconds": seconds, "model": model_how, "runs": runs, "methods": methods,
        "tables": {t.name: [list(r) for r in t.rows] for t in tables},
        "figures": [str(f.path.relative_to(root)) for f in figs],
        **fileio.provenance(None, {"runs": runs, "methods": methods, "model": model_dir})})
    return ReproduceOutcome(root, tables, figs, seconds, results)
