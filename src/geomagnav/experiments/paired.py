"""Two settings flown on the same world missions: a paired comparison, run by run.

`geomagnav bench robustness` compares methods on the same missions, but a change of setting (a
navigator's parameter, the truth field, the noise) compared across two separate sweeps mixes
the change with the luck of the draw. Here each world mission of each seed, and its control
(without its made-up anomalies), is flown in two arms per run seed: with the ``first`` and the
``second`` overrides (dotted keys, as `geomagnav.sim.scenario.apply_overrides` takes them), the
same route, anomalies, noise and run seed (seed + i + r·10⁶ for repeat r, as ``--repeats``
flies them). A mission either arm cannot load (a `ConfigError`) is left out of both, and
counted. `paired_rows` tabulates each (method, kind) with McNemar's exact test
(`geomagnav.experiments.stats.paired_success`) and, over the runs both arms reached, the path
ratios (km flown over the straight line) with Wilcoxon's signed-rank test (`paired_ratio`).
"""

from __future__ import annotations

import tomllib
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from tempfile import TemporaryDirectory
from typing import Any

from tqdm.auto import tqdm

from geomagnav.core.workers import process_pool
from geomagnav.experiments.robustness import REPEAT_SEED_STRIDE, anomaly_placement, mission_region, write_missions
from geomagnav.experiments.stats import paired_ratio, paired_success

__all__ = ["PairedResults", "fly_paired", "header", "paired_rows", "seed_rows"]

Run = tuple[bool, float]  # (reached, km flown / straight km)
Pairs = dict[tuple[str, str], list[tuple[Run, Run]]]  # (method, kind) → [(first, second)] per run


@dataclass(frozen=True, slots=True)
class PairedResults:
    """Runs of both arms by world seed and, pooled over the seeds, by region (`mission_region`)
    and by where the mission file's anomalies sit (`anomaly_placement`: a control's is "none");
    ``flown`` and ``left_out`` count mission files per seed."""

    by_seed: dict[int, Pairs] = field(default_factory=dict)
    by_region: dict[str, Pairs] = field(default_factory=dict)
    by_placement: dict[str, Pairs] = field(default_factory=dict)
    flown: dict[int, int] = field(default_factory=dict)
    left_out: dict[int, int] = field(default_factory=dict)

    def pooled(self) -> Pairs:
        """The runs of every seed together."""
        out: Pairs = {}
        for pairs in self.by_seed.values():
            for key, runs in pairs.items():
                out.setdefault(key, []).extend(runs)
        return out


def _fly(job: tuple[str, str, int, Mapping[str, Any] | None]) -> Run | None:
    """Whether the run reached its destination, and its km over the straight line; None when the
    overrides cannot load the mission."""
    from geomagnav.core.errors import ConfigError
    from geomagnav.experiments.run import run_scenario

    path, method, seed, overrides = job
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = run_scenario(path, method, seed, dict(overrides) if overrides else None, warn_domain=False)[1]
        except ConfigError:
            return None
    return result.reached, result.distance_km / result.straight_km


def fly_paired(seeds: Sequence[int], missions: int, repeats: int, methods: Sequence[str],
               first: Mapping[str, Any] | None, second: Mapping[str, Any] | None, *,
               keep: Callable[[dict[str, Any]], bool] = lambda doc: True, workers: int = 1,
               progress: bool = True) -> PairedResults:
    """Fly the world missions 0..``missions``-1 of each of ``seeds`` (those whose parsed mission
    file ``keep`` accepts) with each of ``methods``, ``repeats`` run seeds, in both arms."""
    results = PairedResults()
    with TemporaryDirectory() as tmp:
        jobs, keys = [], []
        for seed in seeds:
            files = sorted(p for entries in write_missions(Path(tmp) / str(seed), missions, seed,
                                                           regions="world").values() for p, _ in entries)
            docs = {p: tomllib.loads(Path(p).read_text(encoding="utf-8")) for p in files}
            files = [p for p in files if keep(docs[p])]
            results.flown[seed] = len(files)
            for path in files:
                name, placement = Path(path).name, anomaly_placement(docs[path])
                index = int(Path(path).stem.split("-")[1])
                kind = "without anomalies" if name.endswith("-control.toml") else "with anomalies"
                for method in methods:
                    for r in range(repeats):
                        run_seed = seed + index + r * REPEAT_SEED_STRIDE
                        for arm in (first, second):
                            jobs.append((path, method, run_seed, arm))
                        keys.append((seed, name, method, kind, mission_region(index, "world"), placement))
        with process_pool(workers) as pool:  # one compute thread per worker (`init_worker`)
            reached = list(tqdm(pool.imap(_fly, jobs, chunksize=4), total=len(jobs), desc="paired runs",
                                unit="run", disable=None if progress else True, leave=False))
    unloadable = {(seed, name) for (seed, name, *_), a, b in zip(keys, reached[::2], reached[1::2])
                  if a is None or b is None}
    for (seed, name, method, kind, region, placement), a, b in zip(keys, reached[::2], reached[1::2]):
        if (seed, name) not in unloadable:
            for groups, label in ((results.by_seed, seed), (results.by_region, region),
                                  (results.by_placement, placement)):
                groups.setdefault(label, {}).setdefault((method, kind), []).append((a, b))
    for seed in seeds:
        results.left_out[seed] = sum(s == seed for s, _ in unloadable)
        results.flown[seed] -= results.left_out[seed]
    return results


def header(label: str, first: str = "first", second: str = "second") -> str:
    """The Markdown header of `paired_rows`, its first column ``label``, the arms named."""
    return (f"| {label} | method | missions | {first} | {second} | {first} only | {second} only | McNemar p "
            f"| km / straight, both reached: {first} → {second} | shorter, longer | Wilcoxon p |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|")


def paired_rows(label: str, pairs: Pairs) -> list[str]:
    """Markdown rows (`header`): label, method, kind, reached in each arm, in one arm only,
    McNemar's p; over the runs reached in both, the median path ratios, the runs the second arm
    flew shorter and longer, Wilcoxon's p."""
    out = []
    for (method, kind), runs in sorted(pairs.items()):
        r = paired_success([(a[0], b[0]) for a, b in runs])
        q = paired_ratio([(a[1], b[1]) for a, b in runs if a[0] and b[0]])
        out.append(f"| {label} | {method} | {kind} | {r.first}/{r.n} ({100 * r.first / r.n:.1f}%) "
                   f"| {r.second}/{r.n} ({100 * r.second / r.n:.1f}%) | {r.first_only} | {r.second_only} "
                   f"| {r.p_value:.2f} | {q.first:.3f} → {q.second:.3f} ({q.n}) | {q.shorter}, {q.longer} "
                   f"| {q.p_value:.2g} |")
    return out


def seed_rows(results: PairedResults) -> list[str]:
    """`paired_rows` of each seed in turn, then, with several seeds, of every seed pooled ("all")."""
    out = [row for seed, pairs in results.by_seed.items() for row in paired_rows(str(seed), pairs)]
    return out + (paired_rows("all", results.pooled()) if len(results.by_seed) > 1 else [])
