"""From Attention-DR as printed to geomagnav's attention-dr, one change at a time.

Each rung adds one departure from the printed method to the rung before it; the rungs that
change the network's training are trained here (cached in ``--out``), the others change only
the navigator's settings; the rung that changes θ' to the Broyden update also refits the printed
network's eq 33-34 on legs flown with it (`geomagnav.learning.training.recalibrate`, cached), so
that every gate is fitted on the heading it fuses. Every rung flies the paper's scenarios (seeds 0..``--seeds``-1) and the
first ``--missions`` missions of ``geomagnav bench robustness --regions world`` (seed 0). Prints
one Markdown table: success, steps and km at seed 0, and the world success and median km over
the straight line.

Run:  .venv/bin/python benchmarks/bench_ladder.py [--seeds 5] [--missions 42] [--out /tmp/ladder]
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from geomagnav.core import fileio
from geomagnav.core.config import toml_text
from geomagnav.experiments.robustness import world_mission
from geomagnav.experiments.run import run_scenario
from geomagnav.sim.scenario import load_scenario
from geomagnav.learning.config import load_training_config
from geomagnav.learning.io import default_model_dir
from geomagnav.learning.navigators import PAPER_STEM
from geomagnav.learning.training import recalibrate, train_and_save

PAPER = ("paper-clean", "paper-anomaly", "paper-multi")
BROYDEN = {"gradient_components": ["Bx", "By", "Bz", "D", "I"], "gradient_update": "broyden",
           "gradient_damping": 0.25}


def _data(cfg, **changes):
    return cfg.model_copy(update={"data": cfg.data.model_copy(update=changes)})


def train_cached(cfg, directory: Path, **kwargs) -> bool:
    """Train ``cfg`` (no ablation) into ``directory`` unless the sidecar there already has this
    config; True if it trained. ``kwargs`` go to `train_and_save`."""
    sidecar = directory / "model.json"
    if sidecar.exists() and json.loads(sidecar.read_text())["config"] == cfg.model_dump(mode="json"):
        return False
    train_and_save(cfg, load_scenario(cfg.data.base_scenario).spec, directory, ablation=False, progress=False, **kwargs)
    return True


def trained(out: Path) -> dict[str, str]:
    """Model directories of the retrained rungs (trained once per config, then cached)."""
    paper = load_training_config(preset="paper")
    ours = _data(load_training_config(preset="geomagnav"), probes="north-east")  # the probes are the last rung
    inputs = ours.model_copy(update={"heading_inputs": True})
    inputs = _data(inputs, legs="pairs", region=paper.data.region, exclude=paper.data.exclude, anomaly_fraction=0.0)
    configs = {"inputs": inputs, "no-headings": inputs.model_copy(update={"heading_inputs": False}),
               "world": _data(ours, anomaly_fraction=0.0), "anomaly": ours}
    dirs = {}
    for name, cfg in configs.items():
        d = out / name
        t0 = time.perf_counter()
        if train_cached(cfg, d):
            print(f"trained rung {name} in {time.perf_counter() - t0:.0f} s")
        dirs[name] = str(d)
    # the printed network with its eq 33-34 refitted on legs flown by the Broyden θ' it steers with
    if not (out / "broyden" / "model-paper.json").exists():
        recalibrate(default_model_dir(), PAPER_STEM, out / "broyden", "attention-dr")
    dirs["broyden"] = str(out / "broyden")
    return dirs


def rungs(dirs: dict[str, str]) -> list[tuple[str, str, dict]]:
    """(label, navigator, its parameters) from printed to geomagnav's default."""
    printed = {"model": str(default_model_dir())}
    step = {**printed, "prediction": "step"}
    one_sided = {**step, "one_sided": True}
    broyden = {**one_sided, **BROYDEN, "model": dirs["broyden"]}
    off = {"restore_across": "off", "hold_until_regular": False, "track_innovation_gate": False,  # in flight, in
           "track_weighting": "constant", "track_rewind": 0, "reprobe_unexplained": 1.0,  # the order the last
           "gradient_components": BROYDEN["gradient_components"], "gradient_weighting": "objective",  # rungs add
           "mirror_average": False, "track_source": "features", "refute_estimate": False,  # them
           "rewarm_after_hold": False, "contradiction_deg": 180.0, "fallback_track": False}
    learned = {k: v for k, v in broyden.items() if k != "model"} | {"trust_gate": False, "warmup_steps": 0} | off
    return [
        ("as printed (eq 18-22 inputs, heading target, (D, I) secant θ', window prediction, eq 34 two-sided)",
         "attention-dr-paper", printed),
        ("+ a prediction every step (sliding window)", "attention-dr-paper", step),
        ("+ one-sided η (e ≤ μ is no anomaly)", "attention-dr-paper", one_sided),
        ("+ θ' by the relaxed Broyden update on the objective's five elements", "attention-dr-paper", broyden),
        ("+ region-free inputs (Δ, destination track, gradient) in the anchor frame, displacement target",
         "attention-dr", {**learned, "model": dirs["inputs"]}),
        ("+ no heading inputs Y_n", "attention-dr", {**learned, "model": dirs["no-headings"]}),
        ("+ survey legs anywhere within 60° of the equator", "attention-dr", {**learned, "model": dirs["world"]}),
        ("+ half the survey legs across a random anomaly", "attention-dr", {**learned, "model": dirs["anomaly"]}),
        ("+ the trust gate (η = 0 where Δ is not trusted)", "attention-dr",
         {"model": dirs["anomaly"], "warmup_steps": 0, **off}),
        ("+ the probes 30° either side of the magnetic meridian, in the survey and in flight", "attention-dr",
         {"warmup_steps": 0, **off}),
        ("+ θ' steers while the window holds fewer than 5 records", "attention-dr", off),
    ] + [(label, "attention-dr", dict(list(off.items())[i + 1:])) for i, label in enumerate((
        "+ a stale anomaly gradient across the track taken back, or probed again where the leg started in an "
        "anomaly (in flight)",
        "+ the course held while the leg has had no regular step (in flight)",
        "+ no Δ into the destination track where the innovation is loud (in flight)",
        "+ the destination track weighs each implied destination by its distance and by the share of the "
        "signature error eq 7 explains (in flight)",
        "+ the track's moves at the last 3 regular steps undone where the field turns irregular (in flight)",
        "+ one probe across mid-leg where eq 7 leaves the signature error unexplained (in flight)",
        "+ θ' on the measured vector (Bx, By, Bz) instead of the objective's five elements",
        "+ eq 7's least squares weighted by the magnetometer's noise, not by eq 8's 1/|S_0 − S_d|",
        "+ the network's prediction averaged with its mirror image's across the anchor's line",
        "+ the destination track fed by θ''s Δ instead of the features'",
        "+ θ' steers from a P̂ reached without the destination's signature until the track accepts Δ again "
        "(in flight)",
        "+ θ' steers the first 5 records after a hold, as at a leg's start (in flight)",
        "+ θ' steers where the network heads more than 90° from the track's P̂, more than 25 km out "
        "(in flight)",
        "+ P̂ steers where the inputs leave the training range and the track refused Δ, not θ' (in flight) "
        "= attention-dr"))]


def _fly(job):
    scenario, method, params, seed = job
    overrides = {f"methods.{method}.{k}": v for k, v in params.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, r, _ = run_scenario(scenario, method, seed, overrides)
    return bool(r.reached), r.steps, r.distance_km, r.straight_km


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--missions", type=int, default=42)
    ap.add_argument("--out", type=Path, default=Path("/tmp/geomagnav-ladder"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    t0 = time.perf_counter()
    dirs = trained(a.out)
    files = [str(fileio.atomic_write_text(a.out / "missions" / f"world-{i:04d}.toml", toml_text(world_mission(i, 0))))
             for i in range(a.missions)]
    rows = []
    with ProcessPoolExecutor(a.workers) as pool:
        for label, method, params in rungs(dirs):
            paper = {sc: list(pool.map(_fly, [(sc, method, params, s) for s in range(a.seeds)])) for sc in PAPER}
            world = list(pool.map(_fly, [(f, method, params, i) for i, f in enumerate(files)]))
            cells = []
            for sc in PAPER:
                ok, steps, km, _ = paper[sc][0]
                cells.append(f"{sum(r[0] for r in paper[sc])}/{a.seeds}; {steps if ok else '—'}, "
                             f"{km:.0f} km" if ok else f"{sum(r[0] for r in paper[sc])}/{a.seeds}; seed 0 not reached")
            ratio = [km / s for ok, _, km, s in world if ok and math.isfinite(s) and s > 0]
            rows.append((label, *cells, f"{sum(r[0] for r in world)}/{len(world)}",
                         f"{np.median(ratio):.3f}" if ratio else "—"))
            print(" | ".join(rows[-1]), flush=True)
    print("\n| rung | paper-clean: reached; seed 0 steps, km | paper-anomaly | paper-multi | world reached | "
          "world median km/straight |\n|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\n{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
