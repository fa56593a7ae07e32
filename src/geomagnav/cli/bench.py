"""``geomagnav bench``: benchmarks beyond the paper (robustness on random missions)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from geomagnav.core.errors import InputError


def bench_command(
    name: Annotated[str, typer.Argument(help="benchmark to run: robustness")],
    missions: Annotated[int, typer.Option(min=1, help="random missions")] = 100,
    seed: Annotated[int, typer.Option(min=0, help="seed of mission 0 (mission i uses seed + i)")] = 0,
    regions: Annotated[str, typer.Option(
        help="paper (20-30°N 130-140°E) or world (every ocean basin, round-robin)")] = "paper",
    methods: Annotated[Optional[str], typer.Option(
        help="comma-separated navigators (default, those registered of: paper: attention-dr, "
             "gradient-2d, evolutionary, broyden, signature, mpc; world: the same and oracle)")] = None,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("results/robustness"),
    backend: Annotated[str, typer.Option(help="serial, processes or dask")] = "processes",
    workers: Annotated[Optional[int], typer.Option(min=1, help="worker processes")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        help="Dask scheduler host:port (with --backend dask) [default: a LocalCluster on 127.0.0.1]; GEOMAGNAV_DASK_TIMEOUT: seconds to wait for it (10)")] = None,
    control: Annotated[bool, typer.Option(
        help="also fly each mission without its made-up anomalies (the crust stays)")] = True,
    crust: Annotated[bool, typer.Option(
        help="add the real crust (WMMHR2025 degrees 16-133) to every mission")] = False,
    repeats: Annotated[int, typer.Option(
        min=1, help="runs per mission, repeat r with run seed seed + i + r·10⁶ (its own sensor "
                    "noise, currents and navigator draws); the tables then count runs")] = 1,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
) -> None:
    """Benchmarks beyond the paper; robustness: success rate and distance on random missions."""
    from geomagnav.experiments.robustness import DEFAULT_METHODS, WORLD_METHODS, run_robustness

    if name != "robustness":
        raise InputError(f"unknown benchmark {name!r}; available: robustness")
    if methods is not None:
        chosen = tuple(m.strip() for m in methods.split(",") if m.strip())
        if not chosen:
            raise InputError("--methods names no navigator")
    else:
        from geomagnav.core.registry import available_navigators

        registered = available_navigators()
        chosen = tuple(m for m in (DEFAULT_METHODS if regions == "paper" else WORLD_METHODS)
                       if m in registered)
    t0 = time.perf_counter()
    tables, fig = run_robustness(out, missions, seed, chosen, backend, workers, progress, scheduler,
                                 control, regions, crust, repeats)
    for table in tables:
        typer.echo(table.markdown())
    typer.echo(f"wrote {fig} and {', '.join(f'{t.name}.md' for t in tables)} in "
               f"{time.perf_counter() - t0:.1f} s")
