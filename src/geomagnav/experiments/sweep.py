"""Parameter sweeps: missions × methods × seeds × parameter grids, on one or many machines.

A sweep file (TOML, validated, unknown keys rejected)::

    name = "noise-study"
    missions = ["paper-clean", "my_mission.toml"]   # shipped scenario names or files
    methods = ["gradient-2d", "broyden"]
    seeds = { start = 0, count = 20 }                 # or an explicit list: [0, 1, 2]
    metrics = ["reached", "steps", "distance_km"]     # optional; result keys to aggregate
    [set]                                             # optional fixed overrides
    "mission.epsilon" = 0.02
    [grid]                                            # optional: every combination is run
    "sensor.noise_nT" = [0.0, 10.0, 50.0]

expands into one `geomagnav.experiments.executor.Task` per combination, run (and resumed) by
`geomagnav.experiments.executor.run_tasks`; the seeds of each combination are then aggregated.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Union

from pydantic import Discriminator, Field, Tag, ValidationError, field_validator

from geomagnav.core import fileio
from geomagnav.core.config import StrictModel, read_toml, validate_file_table, validation_message
from geomagnav.core.errors import ConfigError
from geomagnav.experiments.executor import (DEFAULT_RUNNER, Scalar, Task, check_backend, resolve_mission, run_tasks,
                                           runner_spec)
from geomagnav.experiments.stats import as_float, summarize

DEFAULT_METRICS = ("reached", "arrived", "miss_km", "steps", "distance_km", "deviation", "heading_variance")
# the numeric fields of a run's record (`geomagnav.experiments.run.run_one`), the default runner's metrics
RUN_METRICS = ("reached", "arrived", "miss_km", "straight_km", "steps", "distance_km", "deviation",
               "heading_variance", "fallback_steps", "contradicted_steps", "arrival_radius_km", "arrival.lat",
               "arrival.lon")


# --------------------------------------------------------------------------- schema


class SeedRange(StrictModel):
    """``seeds = { start = 0, count = 20 }``."""

    start: int = Field(0, ge=0)
    count: int = Field(..., ge=1, le=1_000_000)


def _seeds_kind(value: Any) -> str:
    return "range" if isinstance(value, dict | SeedRange) else "list"


# a table is a SeedRange and anything else a list, so an error names the key, not a union arm
Seeds = Annotated[Union[Annotated[list[int], Tag("list")], Annotated[SeedRange, Tag("range")]],
                  Discriminator(_seeds_kind)]


class SweepConfig(StrictModel):
    """A validated sweep file (unknown keys, NaN and ±inf are errors)."""

    # the default --out is sweeps/<name>: no path separators, no "." or ".." names
    name: str = Field("sweep", min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")
    missions: list[str] = Field(..., min_length=1)
    methods: list[str] = Field(..., min_length=1)
    seeds: Seeds = Field(default_factory=lambda: [0])
    metrics: list[str] = Field(default_factory=lambda: list(DEFAULT_METRICS), min_length=1)
    set: dict[str, Scalar] = Field(default_factory=dict)
    grid: dict[str, list[Scalar]] = Field(default_factory=dict)

    @field_validator("missions", "methods", "metrics")
    @classmethod
    def _distinct_nonempty(cls, v: list[str]) -> list[str]:
        if any(not s.strip() for s in v):
            raise ValueError("entries must be non-empty strings")
        if len(set(v)) != len(v):
            raise ValueError("entries must be distinct")
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: Union[list[int], SeedRange]) -> Union[list[int], SeedRange]:
        if isinstance(v, list):
            if not v:
                raise ValueError("at least one seed is needed")
            if any(s < 0 for s in v) or len(set(v)) != len(v):
                raise ValueError("seeds must be distinct non-negative integers")
        return v

    @field_validator("grid")
    @classmethod
    def _grid(cls, v: dict[str, list[Scalar]]) -> dict[str, list[Scalar]]:
        for key, values in v.items():
            if not values:
                raise ValueError(f"grid parameter {key!r} has no values")
        return v

    def seed_list(self) -> list[int]:
        if isinstance(self.seeds, SeedRange):
            return list(range(self.seeds.start, self.seeds.start + self.seeds.count))
        return list(self.seeds)


def parse_sweep(data: dict[str, Any], source: str = "sweep") -> SweepConfig:
    """Validate a sweep mapping; the first problem is reported as one line naming the key."""
    try:
        cfg = validate_file_table(SweepConfig, data)
    except ValidationError as exc:
        raise ConfigError(validation_message(exc, source, skip=("list", "range"))) from None
    clash = set(cfg.set) & set(cfg.grid)
    if clash:
        raise ConfigError(f"{source}: {sorted(clash)[0]!r} is in both [set] and [grid]")
    return cfg


def load_sweep(path: str | os.PathLike) -> tuple[SweepConfig, Path]:
    """Read and validate a sweep TOML file; return it and the directory it lives in."""
    path = Path(path)
    return parse_sweep(read_toml(path, "sweep"), str(path)), path.parent


# --------------------------------------------------------------------------- tasks


def expand(cfg: SweepConfig, base_dir: Path | None = None) -> list[Task]:
    """Every task of the sweep, in a fixed order (missions, methods, grid points, seeds)."""
    missions = [resolve_mission(m, base_dir) for m in cfg.missions]
    keys = sorted(cfg.grid)
    points = [dict(zip(keys, combo)) for combo in itertools.product(*(cfg.grid[k] for k in keys))]
    tasks = []
    for (scenario, sha), method, point in itertools.product(missions, cfg.methods, points):
        overrides = tuple(sorted({**cfg.set, **point}.items()))
        tasks.extend(Task(scenario, method, seed, overrides, sha) for seed in cfg.seed_list())
    return tasks


# --------------------------------------------------------------------------- the sweep


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: every task's result, how many were resumed, the aggregate."""

    out: Path
    tasks: list[Task]
    results: dict[str, dict[str, Any]]
    resumed: int
    ran: int
    aggregate: list[dict[str, Any]]


def run_sweep(cfg: SweepConfig, out: str | os.PathLike, *, backend: str = "processes",
              workers: int | None = None, scheduler: str | None = None,
              runner: str | Callable[[dict], dict] | None = None, base_dir: Path | None = None,
              progress: bool = True) -> SweepOutcome:
    """Run (or resume) the sweep ``cfg`` into directory ``out``; see the module docstring.

    Writes ``runs/<key>.json`` per run as it finishes, then ``sweep.json`` (the config, its
    hash, the package version), ``aggregate.json``, ``aggregate.csv`` and ``aggregate.md``.
    """
    workers = check_backend(backend, scheduler, workers)
    spec = runner_spec(runner)
    unknown = [m for m in cfg.metrics if m not in RUN_METRICS]
    if spec == DEFAULT_RUNNER and unknown:
        raise ConfigError(f"metrics: {unknown[0]!r} is not a field of a run's record; known: {', '.join(RUN_METRICS)}")
    root = fileio.output_dir(out)
    tasks = expand(cfg, base_dir)
    fileio.atomic_write_json(root / "sweep.json", {
        "config": cfg.model_dump(mode="json"), "runner": spec, "tasks": len(tasks),
        **fileio.provenance(None, cfg.model_dump(mode="json"))})
    results, resumed = run_tasks(tasks, root, backend=backend, workers=workers,
                                 scheduler=scheduler, runner=spec, progress=progress,
                                 desc=f"sweep {cfg.name} [{backend}]")
    metrics = cfg.metrics
    if "metrics" not in cfg.model_fields_set:  # the defaults: those a custom runner reports
        metrics = [m for m in metrics if not results or any(_lookup(r, m)[0] for r in results.values())]
    agg = aggregate(tasks, results, metrics)
    write_aggregate(root, agg, metrics)
    return SweepOutcome(root, tasks, results, resumed, len(tasks) - resumed, agg)


# --------------------------------------------------------------------------- aggregation


def _lookup(result: dict[str, Any], name: str) -> tuple[bool, Any]:
    value: Any = result
    for part in name.split("."):
        if not isinstance(value, dict) or part not in value:
            return False, None
        value = value[part]
    return True, value


def _metric(result: dict[str, Any], name: str) -> float:
    found, value = _lookup(result, name)
    return as_float(value) if found else math.nan


def aggregate(tasks: Iterable[Task], results: dict[str, dict[str, Any]],
              metrics: Sequence[str]) -> list[dict[str, Any]]:
    """Per (mission, method, overrides): n and mean, std, 95% CI of each metric over seeds."""
    groups: dict[tuple, list[Task]] = {}
    for task in tasks:
        groups.setdefault(task.group, []).append(task)
    for m in metrics:
        if results and not any(_lookup(r, m)[0] for r in results.values()):
            raise ConfigError(f"metrics: {m!r} is not a field of any run's result (the runs are saved; "
                              f"fix the metric and rerun to aggregate them)")
    rows = []
    for (scenario, method, overrides), members in groups.items():
        done = [results[t.key] for t in members if t.key in results]
        row: dict[str, Any] = {"scenario": scenario, "method": method,
                               "overrides": dict(overrides), "runs": len(done)}
        for m in metrics:
            row[m] = summarize(_metric(r, m) for r in done).as_dict()
        rows.append(row)
    return rows


def _fmt(x: float, digits: int = 4) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def write_aggregate(root: Path, rows: list[dict[str, Any]], metrics: Sequence[str]) -> None:
    """``aggregate.json``, ``aggregate.csv`` and ``aggregate.md`` (atomic writes)."""
    fileio.atomic_write_json(root / "aggregate.json", rows)
    head = ["scenario", "method", "overrides", "runs"]
    cols = [f"{m}_{s}" for m in metrics for s in ("mean", "std", "ci_low", "ci_high")]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(head + cols)
    for r in rows:
        writer.writerow([Path(r["scenario"]).name, r["method"], fileio.canonical_json(r["overrides"]),
                         r["runs"]] + [_fmt(r[m][s], 10) for m in metrics
                                       for s in ("mean", "std", "ci_low", "ci_high")])
    fileio.atomic_write_text(root / "aggregate.csv", buf.getvalue())
    lines = ["| scenario | method | overrides | runs | "
             + " | ".join(f"{m} (mean ± std, 95% CI)" for m in metrics) + " |",
             "|" + "---|" * (4 + len(metrics))]
    for r in rows:
        cells = [f"{_fmt(r[m]['mean'])} ± {_fmt(r[m]['std'], 2)} "
                 f"[{_fmt(r[m]['ci_low'])}, {_fmt(r[m]['ci_high'])}]" for m in metrics]
        ov = ", ".join(f"{k}={v}" for k, v in r["overrides"].items()) or "-"
        lines.append(f"| {Path(r['scenario']).name} | {r['method']} | {ov} | {r['runs']} | "
                     + " | ".join(cells) + " |")
    fileio.atomic_write_text(root / "aggregate.md", "\n".join(lines) + "\n")
