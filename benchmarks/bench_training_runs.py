"""How much attention-dr depends on its training run, and on how eq 34 is calibrated.

Trains the geomagnav preset with each training seed (``--seeds``; the seed draws the survey legs,
the network's initial weights and the calibration legs) and each eq 34 estimator
(``--estimators``: the normal MLE as printed, or the robust median/MAD fit), then flies each
network with attention-dr on random missions of `geomagnav bench robustness` (``--world-seed``,
each with its anomalies and without them) and on paper-clean and paper-anomaly (seeds
0..``--paper-seeds``-1). The shipped networks are flown beside them. A network already trained
into ``--out`` with the same config is reused. Prints one Markdown table: the calibration (μ, σ²
of the far band, the handover distance), success and the median km over the straight line of
the reached missions, and on the paper scenarios success, steps at seed 0 and the mean steps of
the reached seeds.

Run:  .venv/bin/python benchmarks/bench_training_runs.py [--seeds 0,1,2] [--estimators mle,robust]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from bench_ladder import _fly, train_cached  # _fly: one run (scenario, navigator, parameters, seed) → reached, steps, km, straight km
from bench_probes import _paper_cell, _random_cell
from geomagnav.experiments.robustness import write_missions
from geomagnav.learning.config import load_training_config
from geomagnav.learning.io import default_model_dir, load_model


def trained(out: Path, seed: int, estimator: str, workers: int) -> Path:
    """The directory of the geomagnav preset trained with ``seed`` and ``estimator`` (trained now
    unless its sidecar there has this config)."""
    cfg = load_training_config(preset="geomagnav").model_copy(update={"seed": seed, "calibration_estimator": estimator})
    directory = out / f"seed-{seed}-{estimator}"
    train_cached(cfg, directory, workers=workers)
    return directory


def calibration_cell(directory: Path | None) -> str:
    """μ and σ² (deg, deg²) of the model's farthest distance band, and its handover distance."""
    em = load_model(directory, stem="model")[1].error_model
    _, mu, sigma2, _ = em.bands[-1] if em.bands else (None, em.mu, em.sigma2, em.n)
    return f"{mu:.1f}, {sigma2:.0f}; {em.handover_km:.0f} km"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2", help="training seeds, comma-separated")
    ap.add_argument("--estimators", default="mle,robust", help="eq 34 estimators, comma-separated")
    ap.add_argument("--missions", type=int, default=100)
    ap.add_argument("--world-seed", type=int, default=1000)
    ap.add_argument("--paper-seeds", type=int, default=10)
    ap.add_argument("--out", type=Path, default=Path("/tmp/geomagnav-training-runs"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    t0 = time.perf_counter()
    files = write_missions(a.out / "world", a.missions, a.world_seed, regions="world")
    networks = [("shipped", "mle", None)]
    networks += [(str(s), e, trained(a.out, int(s), e, a.workers)) for s in a.seeds.split(",") for e in a.estimators.split(",")]
    print(f"trained in {time.perf_counter() - t0:.0f} s", flush=True)
    header = ["training seed", "eq 34", "far band μ, σ²; handover", f"world seed {a.world_seed}, anomalies",
              "without", "paper-clean", "paper-anomaly"]
    rows = []
    with ProcessPoolExecutor(a.workers) as pool:
        for seed, estimator, directory in networks:
            params = {} if directory is None else {"model": str(directory)}
            cells = [seed, estimator, calibration_cell(directory or default_model_dir())]
            for suffix in ("", "-control"):
                jobs = [(path, "attention-dr", params, a.world_seed + i) for i, (path, _) in enumerate(files[suffix])]
                cells.append(_random_cell(list(pool.map(_fly, jobs))))
            for scenario in ("paper-clean", "paper-anomaly"):
                jobs = [(scenario, "attention-dr", params, s) for s in range(a.paper_seeds)]
                cells.append(_paper_cell(list(pool.map(_fly, jobs))))
            rows.append(cells)
            print(" | ".join(cells), flush=True)
    print("\n| " + " | ".join(header) + " |\n|---|" + "---|" * (len(header) - 1))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\n{time.perf_counter() - t0:.0f} s; networks in {a.out}")


if __name__ == "__main__":
    main()
