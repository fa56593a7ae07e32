"""One run of one navigator on one scenario: `run_scenario`, the sweep runner `run_one`, and the
``geomagnav run`` command (JSON summary, trajectory CSV and plot)."""

from __future__ import annotations

import csv
import io as _io
import json
import warnings
from pathlib import Path
from typing import Annotated, Any, Optional

import numpy as np
import typer

from geomagnav.experiments import io
from geomagnav.experiments.scenario import Scenario, load_scenario, warn_zone
from geomagnav.field import BlackoutWarning, CautionWarning
from geomagnav.learning.domain import DomainWarning, domain_warnings
from geomagnav.sim import MissionResult, mission_generators, run_mission

__all__ = ["run_scenario", "run_one", "result_record", "write_outputs", "run_command"]


def run_scenario(scenario: Scenario | str | Path, method: str, seed: int | None = None,
                 overrides: dict[str, Any] | None = None, warn_domain: bool = True
                 ) -> tuple[Scenario, MissionResult, int]:
    """Run ``method`` on a scenario (object, shipped name or file); seed defaults to the file's.

    Readings in NOAA's blackout or caution zones give one warning for the run (`warn_zone`),
    not one per reading.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, overrides)
    seed = sc.config.seed if seed is None else seed
    rngs = mission_generators(seed)
    navigator = sc.navigator(method, rngs["navigator"])
    for note in domain_notes(sc, method, navigator) if warn_domain else ():
        warnings.warn(f"{sc.source}: {note}", DomainWarning, stacklevel=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BlackoutWarning)
        warnings.simplefilter("ignore", CautionWarning)
        result = run_mission(sc.spec, navigator, generators=rngs)
    t = result.trajectory
    warn_zone(f"{sc.source}: the run's readings", t["true_H"], t["lat"], t["lon"])
    return sc, result, seed


def domain_notes(sc: Scenario, method: str, navigator=None) -> list[str]:
    """Where the mission lies outside the training domain of ``method``'s model (learned
    navigators, `geomagnav.learning.domain`); empty for the others."""
    predictor = getattr(navigator if navigator is not None else sc.navigator(method), "predictor", None)
    return [] if predictor is None else domain_warnings(predictor.meta, sc.spec, f"{method}'s model")


def result_record(sc: Scenario, method: str, seed: int, result: MissionResult) -> dict[str, Any]:
    """The JSON object of a run: identity, provenance, the mission metrics with legs, and the
    ways the mission lies outside the navigator's training domain (``domain_warnings``)."""
    config = {"scenario": sc.config.model_dump(mode="json"), "method": method,
              "params": sc.method_params(method)}
    return {"scenario": sc.name, "method": method, **io.provenance(seed, config), **result.summary(),
            "domain_warnings": domain_notes(sc, method)}


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Sweep runner: ``{"scenario", "method", "seed", "overrides"}`` → the run's record (domain
    warnings go into the record's ``domain_warnings``, not to the worker's stderr)."""
    sc, result, seed = run_scenario(task["scenario"], task["method"], task.get("seed"),
                                    task.get("overrides") or {}, warn_domain=False)
    return result_record(sc, task["method"], seed, result)


def trajectory_csv(result: MissionResult) -> str:
    """The per-reading trajectory as CSV text (columns of `MissionResult.trajectory`)."""
    t = result.trajectory
    names = list(t)
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    cols = [t[n] for n in names]
    for i in range(len(cols[0])):
        w.writerow(["" if (isinstance(c[i], float) and np.isnan(c[i])) else repr(c[i].item()) for c in cols])
    return buf.getvalue()


def trajectory_png(sc: Scenario, result: MissionResult, title: str) -> bytes:
    """A plot of the truth and dead-reckoned tracks with the waypoints (PNG bytes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.trajectory
    proj = sc.projection
    dr_lat, dr_lon = proj.inverse(t["dr_east"], t["dr_north"])
    fig, ax = plt.subplots(figsize=(6.4, 5.0), dpi=120)
    ax.plot(t["lon"], t["lat"], "-", lw=1.2, label="truth")
    ax.plot(dr_lon, dr_lat, "--", lw=0.9, label="dead reckoning")
    plan = [sc.spec.start, *sc.spec.waypoints]
    ax.plot([p[1] for p in plan], [p[0] for p in plan], "k:", lw=0.8, label="straight legs")
    ax.plot([p[1] for p in plan[1:]], [p[0] for p in plan[1:]], "r*", ms=10, label="destinations")
    ax.plot(plan[0][1], plan[0][0], "ko", label="start")
    ax.set_xlabel("longitude (°E)")
    ax.set_ylabel("latitude (°N)")
    ax.set_title(title)
    ax.set_aspect(1.0 / np.cos(np.radians(np.mean(t["lat"]))))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    buf = _io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_outputs(out: str | Path, sc: Scenario, result: MissionResult, record: dict[str, Any]) -> Path:
    """Write result.json, trajectory.csv and trajectory.png inside ``out``."""
    root = io.output_dir(out)
    io.atomic_write_json(io.safe_path(root, "result.json"), record)
    io.atomic_write_text(io.safe_path(root, "trajectory.csv"), trajectory_csv(result))
    title = f"{record['scenario']} · {record['method']} · seed {record['seed']}"
    io.atomic_write_bytes(io.safe_path(root, "trajectory.png"), trajectory_png(sc, result, title))
    return root


def run_command(
    scenario: Annotated[str, typer.Argument(help="shipped scenario name or a scenario TOML file")],
    method: Annotated[str, typer.Option("--method", "-m", help="navigator name")] = "gradient-2d",
    seed: Annotated[Optional[int], typer.Option(help="run seed (default: the scenario's)")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    out: Annotated[Optional[Path], typer.Option(help="write result.json, trajectory.csv/.png here")] = None,
) -> None:
    """Run one navigator on one scenario and report how it did."""
    if seed is not None and seed < 0:
        raise typer.BadParameter("must be >= 0", param_hint="--seed")
    sc, result, used_seed = run_scenario(scenario, method, seed)
    record = result_record(sc, method, used_seed, result)
    if out is not None:
        write_outputs(out, sc, result, record)
    if json_out:
        typer.echo(io.canonical_json(record))
        return
    typer.echo(f"{record['scenario']} · {method} · seed {used_seed}: "
               f"{'reached' if record['reached'] else 'NOT reached'} ({record['end_reason']})")
    typer.echo(f"  steps {record['steps']}, distance {record['distance_km']:.3f} km, "
               f"deviation {record['deviation']:.4f}, heading variance {record['heading_variance']:.2f} deg²")
    typer.echo(f"  arrival {record['arrival']['lat']:.3f}°N {record['arrival']['lon']:.3f}°E, "
               f"{record['miss_km']:.2f} km from the destination (straight line {record['straight_km']:.1f} km)")
    if record["fallback_steps"]:
        typer.echo(f"  {record['fallback_steps']} steps fell back to the calculated heading θ' "
                   "(network inputs outside the training range)")
    for leg in record["legs"] if len(record["legs"]) > 1 else []:
        typer.echo(f"  leg {leg['leg']}: {leg['end_reason']}, {leg['steps']} steps, "
                   f"{leg['distance_km']:.1f} km, deviation {leg['deviation']:.4f}, miss {leg['miss_km']:.2f} km")
