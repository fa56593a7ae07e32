"""``geomagnav run``: one navigator on one scenario, with its JSON record and trajectory files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer


def run_command(
    scenario: Annotated[str, typer.Argument(help="shipped scenario name or a scenario TOML file")],
    method: Annotated[str, typer.Option("--method", "-m", help="navigator name")] = "gradient-2d",
    seed: Annotated[Optional[int], typer.Option(help="run seed (default: the scenario's)")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    out: Annotated[Optional[Path], typer.Option(help="write result.json, trajectory.csv/.png here")] = None,
    max_seconds: Annotated[Optional[float], typer.Option(
        "--max-seconds",
        help="end the run after this much wall-clock time (end reason time_limit; not reproducible)")] = None,
) -> None:
    """Run one navigator on one scenario and report how it did.

    The registered navigators and the shipped scenarios are listed below.
    """
    from geomagnav.core import fileio
    from geomagnav.experiments.run import result_record, run_scenario, write_outputs

    if seed is not None and seed < 0:
        raise typer.BadParameter("must be >= 0", param_hint="--seed")
    if max_seconds is not None and not (max_seconds > 0 and max_seconds < float("inf")):
        raise typer.BadParameter("must be a number of seconds > 0", param_hint="--max-seconds")
    if out is not None:
        fileio.output_dir(out)  # refused before the run, not after it
    sc, result, used_seed = run_scenario(scenario, method, seed, progress=True, max_seconds=max_seconds)
    record = result_record(sc, method, used_seed, result)
    if out is not None:
        write_outputs(out, sc, result, record)
    for note in record["notes"]:
        typer.echo(f"note: {note}", err=True)
    if json_out:
        typer.echo(fileio.canonical_json(record))
        return
    arrived = "arrived" if record["arrived"] else "NOT arrived"
    typer.echo(f"{record['scenario']} · {method} · seed {used_seed}: "
               f"{'reached' if record['reached'] else 'NOT reached'} ({record['end_reason']}); {arrived}: "
               f"the truth ends {record['miss_km']:.2f} km from the destination (arrived: "
               f"<= {record['arrival_radius_km']:.1f} km)")
    typer.echo(f"  steps {record['steps']}, distance {record['distance_km']:.3f} km, "
               f"deviation {record['deviation']:.4f}, heading variance {record['heading_variance']:.2f} deg²")
    typer.echo(f"  arrival {record['arrival']['lat']:.3f}°N {record['arrival']['lon']:.3f}°E, "
               f"{record['miss_km']:.2f} km from the destination (straight line {record['straight_km']:.1f} km)")
    for why in record["why"]:
        typer.echo(f"  why: {why}")
    if record["fallback_steps"]:
        typer.echo(f"  {record['fallback_steps']} steps steered without the network (its inputs outside the training "
                   "range): the calculated heading θ', or the destination estimate where θ' was an anomaly's")
    if record["contradicted_steps"]:
        typer.echo(f"  {record['contradicted_steps']} steps steered the calculated heading θ' where the network "
                   "headed against its own destination estimate")
    for leg in record["legs"] if len(record["legs"]) > 1 else []:
        typer.echo(f"  leg {leg['leg']}: {leg['end_reason']}, {'arrived' if leg['arrived'] else 'NOT arrived'}, "
                   f"{leg['steps']} steps, "
                   f"{leg['distance_km']:.1f} km, deviation {leg['deviation']:.4f}, miss {leg['miss_km']:.2f} km")


def _run_epilog() -> str:
    """The registered navigators and the shipped scenarios, for ``run --help`` (no torch).

    Each list is a ``\\b`` paragraph (click prints it as is), wrapped here without breaking a
    name at its hyphens."""
    import textwrap

    from geomagnav.core.registry import available_navigators
    from geomagnav.sim.scenario import shipped_scenarios

    def block(title: str, names) -> str:
        lines = textwrap.wrap(", ".join(names), 74, break_on_hyphens=False, break_long_words=False)
        return "\b\n" + title + "\n" + "\n".join("  " + line for line in lines)

    return (block("Navigators (--method):", available_navigators()) + "\n\n"
            + block("Shipped scenarios (SCENARIO; or the path of a scenario TOML file):",
                    shipped_scenarios()))


run_command.help_epilog = _run_epilog
