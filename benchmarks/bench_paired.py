"""A change of setting, flown on the same world missions: a paired test of success.

Each world mission of each of ``--seeds`` and its control (without its made-up anomalies) is
flown twice per run seed (`geomagnav.experiments.paired.fly_paired`): as the mission file has
it plus the ``--base`` overrides, and with the ``--set`` overrides instead; both are dotted keys
with TOML values, ``--set methods.broyden.damping=0.1`` (repeat the option for more keys).
Each row gives the runs reached in each arm, those reached in one arm only, and McNemar's exact
p-value, then, over the runs both arms reached, the median km over the straight line in each, how
many runs the second arm flew shorter and longer, and Wilcoxon's signed-rank p-value; with
several seeds, a last block pools them. ``--by-region`` adds a block per ocean region, and
``--by-placement`` one per placement of the anomalies (at the start, at the destination, on the
way only, none: `geomagnav.experiments.robustness.anomaly_placement`), every seed pooled.

Run:  .venv/bin/python benchmarks/bench_paired.py --set KEY=VALUE [--base KEY=VALUE]
      [--seeds 0,1000] [--missions 100] [--repeats 5] [--methods broyden] [--workers 2] [--by-region]
      [--by-placement]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import tomllib
from typing import Any

from geomagnav.experiments.paired import fly_paired, header, paired_rows, seed_rows
from geomagnav.experiments.robustness import PLACEMENTS


def overrides(items: list[str]) -> dict[str, Any]:
    """``["a.b=0.1", "c=\\"x\\""]`` → ``{"a.b": 0.1, "c": "x"}``; a value is a TOML value."""
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        try:
            if not sep or not key.strip():
                raise ValueError("expected KEY=VALUE")
            out[key.strip()] = tomllib.loads(f"v = {text.strip()}")["v"]
        except (ValueError, tomllib.TOMLDecodeError) as err:
            raise SystemExit(f"error: override {item!r}: {err}") from None
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="second arm's overrides")
    ap.add_argument("--base", action="append", default=[], metavar="KEY=VALUE", help="first arm's overrides")
    ap.add_argument("--seeds", default="0", help="world seeds, comma-separated")
    ap.add_argument("--missions", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default="broyden")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--by-region", action="store_true", help="also a block per region, the seeds pooled")
    ap.add_argument("--by-placement", action="store_true",
                    help="also a block per placement of the anomalies (start, destination, on the way only), the seeds pooled")
    a = ap.parse_args()
    first, second = overrides(a.base), overrides(a.set)
    if not second:
        sys.exit("error: --set KEY=VALUE is needed: the second arm's change")
    seeds = [int(v) for v in a.seeds.split(",")]
    t0 = time.perf_counter()
    res = fly_paired(seeds, a.missions, a.repeats, a.methods.split(","), first, second, workers=a.workers)
    print(f"world seeds {a.seeds}: {sum(res.flown.values())} mission files flown, {sum(res.left_out.values())} "
          f"left out (an arm cannot load them); {a.repeats} run seeds each; {time.perf_counter() - t0:.0f} s")
    print(f"first arm {first or 'as written'}, second {second}")
    print(header("seed"))
    print("\n".join(seed_rows(res)))
    if a.by_region:
        print(header("region (seeds pooled)"))
        for region, pairs in res.by_region.items():
            print("\n".join(paired_rows(region, pairs)))
    if a.by_placement:
        print(header("anomalies (seeds pooled)"))
        for placement in PLACEMENTS:
            if placement in res.by_placement:
                print("\n".join(paired_rows(placement, res.by_placement[placement])))


if __name__ == "__main__":
    main()
