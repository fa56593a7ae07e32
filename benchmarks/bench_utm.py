"""UTM projection cost: `UTMProjection` (validation included) beside the bare pyproj call.

Run: .venv/bin/python benchmarks/bench_utm.py [--single N] [--batch N]

A mission inverts one point per reading (the truth position to lat, lon), so the single-point
inverse is on every step's path; the batch rows show the per-point cost of arrays.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def per_call_us(fn, n: int, repeats: int = 5) -> float:
    """Best over ``repeats`` of the mean µs per call of ``fn()`` over ``n`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--single", type=int, default=20_000, help="single-point calls timed")
    ap.add_argument("--batch", type=int, default=100_000, help="points of the batch")
    args = ap.parse_args()

    from geomagnav.geo.utm import UTMProjection

    p = UTMProjection(53)
    e, n = p.forward(22.6, 132.9)
    rng = np.random.default_rng(0)
    lat, lon = rng.uniform(15, 30, args.batch), rng.uniform(130, 136, args.batch)
    eb, nb = p.forward(lat, lon)
    rows = [
        ("inverse, one point", per_call_us(lambda: p.inverse(e, n), args.single),
         per_call_us(lambda: p._proj(e, n, inverse=True), args.single)),
        ("forward, one point", per_call_us(lambda: p.forward(22.6, 132.9), args.single),
         per_call_us(lambda: p._proj(132.9, 22.6), args.single)),
        ("inverse, per point of the batch", per_call_us(lambda: p.inverse(eb, nb), 3) / args.batch,
         per_call_us(lambda: p._proj(eb, nb, inverse=True), 3) / args.batch),
        ("forward, per point of the batch", per_call_us(lambda: p.forward(lat, lon), 3) / args.batch,
         per_call_us(lambda: p._proj(lon, lat), 3) / args.batch),
    ]
    print(f"{'':34s} {'geomagnav':>12s} {'pyproj':>12s}")
    for name, ours, ref in rows:
        print(f"{name:34s} {ours:10.3f} µs {ref:10.3f} µs")


if __name__ == "__main__":
    main()
