"""One run of one navigator on one scenario: `run_scenario`, the sweep runner `run_one`, and the
``geomagnav run`` command (JSON summary, trajectory CSV and plot)."""

from __future__ import annotations

import csv
import io
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from geomagnav.core import fileio
from geomagnav.sim.scenario import Scenario, load_scenario, warn_zone
from geomagnav.field import zone_warnings_silenced
from geomagnav.learning.domain import DomainWarning, domain_warnings
from geomagnav.sim import MissionResult, mission_generators, run_mission
from geomagnav.sim.diagnosis import StopResolutionWarning, leg_diagnosis, stop_notes
from geomagnav.sim.mission import HOURS_PER_YEAR

__all__ = ["run_scenario", "run_one", "result_record", "write_outputs"]


def run_scenario(scenario: Scenario | str | Path, method: str, seed: int | None = None,
                 overrides: dict[str, Any] | None = None, warn_domain: bool = True, *,
                 progress: bool = False, max_seconds: float | None = None
                 ) -> tuple[Scenario, MissionResult, int]:
    """Run ``method`` on a scenario (object, shipped name or file); seed defaults to the file's.

    Readings in NOAA's blackout or caution zones give one warning for the run (`warn_zone`),
    not one per reading. With ``warn_domain``, a mission outside the model's training domain and
    a leg whose stop lies below the noise (`geomagnav.sim.diagnosis.stop_notes`) warn before the
    run. ``progress`` shows a bar of moves on a terminal; ``max_seconds`` ends
    the run (``end_reason = "time_limit"``) once that much wall-clock time has passed.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, overrides)
    seed = sc.config.seed if seed is None else seed
    rngs = mission_generators(seed)
    navigator = sc.navigator(method, rngs["navigator"])
    for note in domain_notes(sc, method, navigator) if warn_domain else ():
        warnings.warn(f"{sc.source}: {note}", DomainWarning, stacklevel=2)
    for note in stop_notes(sc.spec) if warn_domain else ():
        warnings.warn(f"{sc.source}: {note}", StopResolutionWarning, stacklevel=2)
    with zone_warnings_silenced():  # `warn_zone` below warns once for the run
        deadline = None if max_seconds is None else time.monotonic() + max_seconds
        with tqdm(total=sc.spec.max_iterations * len(sc.spec.waypoints), desc=f"{sc.name} · {method}",
                  unit="move", disable=None if progress else True, leave=False) as bar:
            result = run_mission(sc.spec, navigator, generators=rngs, deadline=deadline,
                                 on_move=bar.update if progress else None)
    t = result.trajectory
    warn_zone(f"{sc.source}: the run's readings", t["true_H"], t["lat"], t["lon"])
    return sc, result, seed


def domain_notes(sc: Scenario, method: str, navigator=None) -> list[str]:
    """Where the mission lies outside the training domain of ``method``'s model (learned
    navigators, `geomagnav.learning.domain`); empty for the others."""
    predictor = getattr(navigator if navigator is not None else sc.navigator(method), "predictor", None)
    return [] if predictor is None else domain_warnings(predictor.meta, sc.spec, f"{method}'s model")


def result_record(sc: Scenario, method: str, seed: int, result: MissionResult) -> dict[str, Any]:
    """The JSON object of a run: identity, provenance, the mission metrics with legs, the ways
    the mission lies outside the navigator's training domain (``domain_warnings``), and why each
    leg that did not arrive failed, told from the truth (``why``, per leg and for the run;
    `geomagnav.sim.diagnosis`)."""
    config = {"scenario": sc.config.model_dump(mode="json"), "method": method,
              "params": sc.method_params(method)}
    summary = result.summary()
    t = result.trajectory
    why = []
    for leg, entry in zip(result.legs, summary["legs"]):
        rows = t["leg"] == leg.index
        path = (t["lat"][rows], t["lon"][rows], sc.spec.epoch + t["time_h"][rows] / HOURS_PER_YEAR)
        entry["why"] = leg_diagnosis(sc.spec, leg, sc.spec.cruise_move_km, path)
        why += [f"leg {leg.index}: {w}" if len(result.legs) > 1 else w for w in entry["why"]]
    return {"scenario": sc.name, "method": method, **fileio.provenance(seed, config), **summary,
            "domain_warnings": domain_notes(sc, method), "notes": list(sc.notes), "why": why}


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
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    cols = [t[n] for n in names]
    for i in range(len(cols[0])):
        w.writerow(["" if (isinstance(c[i], float) and np.isnan(c[i])) else repr(c[i].item()) for c in cols])
    return buf.getvalue()


def trajectory_png(sc: Scenario, result: MissionResult, title: str) -> bytes:
    """A plot of the truth and dead-reckoned tracks with the waypoints (PNG bytes)."""
    from geomagnav.core.optional import pyplot

    plt = pyplot("the trajectory plot")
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
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_outputs(out: str | Path, sc: Scenario, result: MissionResult, record: dict[str, Any]) -> Path:
    """Write result.json, trajectory.csv and trajectory.png inside ``out``."""
    root = fileio.output_dir(out)
    fileio.atomic_write_json(fileio.safe_path(root, "result.json"), record)
    fileio.atomic_write_text(fileio.safe_path(root, "trajectory.csv"), trajectory_csv(result))
    title = f"{record['scenario']} · {record['method']} · seed {record['seed']}"
    fileio.atomic_write_bytes(fileio.safe_path(root, "trajectory.png"), trajectory_png(sc, result, title))
    return root
