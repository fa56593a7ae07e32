"""How well the relaxed Broyden estimator resolves a weak gradient along the leg, by its damping.

A vehicle in a linear field (three vector components, noise σ per component and reading) makes the
two probe moves 30° either side of the leg and then ``--steps`` straight moves
of ``--move-km`` along the leg, whose field changes ``--weak`` nT/km (``--strong`` nT/km across
it). After the last move eq 7's Δ (`newton_direction`, the components equally weighted) is
compared with the true displacement to a destination ``--ahead-km`` farther along the leg; the
row gives the median and quartiles of Δ along the leg over the true distance, and the median of
the estimated |J·u| along the leg. The defaults are world-0096-control's (seed 2000): 0.54 and
8.2 nT/km, a 5 km move, σ = 4.1 nT (5.8 nT for the difference of two readings).

With ``--quiet-dampings`` a row per η_q of `JacobianEstimator`'s quiet update (η only where two
innovations in a row leave the noise's scale on one side).

Run: .venv/bin/python benchmarks/bench_weak_gradient.py [--dampings 0.25,0.1,0.05]
     [--quiet-dampings none,0.05] [--trials 200]
"""

from __future__ import annotations

import argparse

import numpy as np

from geomagnav.navigators.gradient import JacobianEstimator, newton_direction


def simulate(damping: float, weak: float, strong: float, sigma: float, move_km: float, steps: int,
             ahead_km: float, trials: int, rng: np.random.Generator, quiet_damping: float | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """(Δ along the leg / true distance, estimated |J·u| nT/km) of ``trials`` straight legs east."""
    basis, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    J_true = basis[:, :2] @ np.diag([strong, weak]) / 1000.0  # nT/m; columns (north, east); the leg runs east
    ratios, along = np.empty(trials), np.empty(trials)
    for t in range(trials):
        est = JacobianEstimator(("Bx", "By", "Bz"), 2, 20.0, "broyden", damping, quiet_damping)
        p = np.zeros(2)
        headings = [60.0, 120.0] + [90.0] * steps
        for h in headings:
            est.add(J_true @ p + rng.normal(0.0, sigma, 3), *p)
            p = p + 1000.0 * move_km * np.array([np.cos(np.radians(h)), np.sin(np.radians(h))])
        est.add(J_true @ p + rng.normal(0.0, sigma, 3), *p)
        error = -J_true @ np.array([0.0, 1000.0 * ahead_km])  # S(p) - S(destination)
        _, de = newton_direction(est.J, error, np.ones(3))
        ratios[t] = de / (1000.0 * ahead_km)
        along[t] = 1000.0 * float(np.linalg.norm(est.J[:, 1]))
    return ratios, along


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dampings", default="0.25,0.1,0.05")
    ap.add_argument("--quiet-dampings", default="none,0.05",
                    help="η_q of the noise-like innovations (none: always η), comma-separated")
    ap.add_argument("--weak", type=float, default=0.54)
    ap.add_argument("--strong", type=float, default=8.2)
    ap.add_argument("--sigma", type=float, default=4.1)
    ap.add_argument("--move-km", type=float, default=5.0)
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--ahead-km", type=float, default=200.0)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    print(f"weak {a.weak} nT/km along the leg, strong {a.strong} across, σ {a.sigma} nT, {a.move_km} km moves, "
          f"{a.steps} straight moves, destination {a.ahead_km} km ahead, {a.trials} trials")
    print("| damping η | quiet η_q | median Δ along / truth | quartiles | median \\|J·u\\| (nT/km) |\n"
          "|---|---|---|---|---|")
    for quiet in (None if v == "none" else float(v) for v in a.quiet_dampings.split(",")):
        for damping in (float(v) for v in a.dampings.split(",")):
            if quiet is not None and quiet >= damping:
                continue
            ratios, along = simulate(damping, a.weak, a.strong, a.sigma, a.move_km, a.steps, a.ahead_km, a.trials,
                                     np.random.default_rng(a.seed), quiet)
            q1, q3 = np.percentile(ratios, [25, 75])
            print(f"| {damping:g} | {'-' if quiet is None else f'{quiet:g}'} | {np.median(ratios):.2f} "
                  f"| {q1:.2f}-{q3:.2f} | {np.median(along):.2f} |")


if __name__ == "__main__":
    main()
