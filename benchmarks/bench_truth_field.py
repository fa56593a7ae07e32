"""Does the truth field's model or epoch cost a navigator, on the same missions? A paired test.

`geomagnav bench robustness --regions world` gives one world mission in three another main
field (IGRF-14, WMM2025, or WMM2020 at a later epoch) than the learned networks' training field
(WMM2020 at 2021.0), and reports success per group; but the groups are different missions. Here
each world mission of each of ``--seeds`` with another field, and its control, is flown twice per
run seed (`geomagnav.experiments.paired.fly_paired`): on its own field, and on the training field
(``[field] model = "wmm2020"``, ``mission.epoch = 2021.0``). A mission whose storms are dated in
decimal years cannot move to another epoch and is left out of both arms (counted). Each row
gives the runs reached in each arm, those reached in one arm only, and McNemar's exact p-value,
then the path ratios of the runs both arms reached (`geomagnav.experiments.paired.paired_rows`);
with several seeds, a last block pools them.

Run:  .venv/bin/python benchmarks/bench_truth_field.py [--seeds 0,1000,2000,3000] [--missions 100]
      [--repeats 5] [--methods attention-dr,broyden] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import time

from geomagnav.experiments.paired import fly_paired, header, seed_rows
from geomagnav.experiments.robustness import TRAINING_FIELD

SWAP = {"field.model": TRAINING_FIELD[0], "mission.epoch": TRAINING_FIELD[1]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="3000", help="world seeds, comma-separated")
    ap.add_argument("--missions", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default="attention-dr,broyden")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    seeds = [int(v) for v in a.seeds.split(",")]
    t0 = time.perf_counter()
    res = fly_paired(seeds, a.missions, a.repeats, a.methods.split(","), None, SWAP, workers=a.workers,
                     keep=lambda doc: (doc["field"]["model"], doc["mission"]["epoch"]) != TRAINING_FIELD)
    print(f"world seeds {a.seeds}: {sum(res.flown.values())} mission files with another truth field flown, "
          f"{sum(res.left_out.values())} left out (storms dated by the epoch); {a.repeats} run seeds each; "
          f"{time.perf_counter() - t0:.0f} s")
    print(header("seed", "own field", "training field"))
    print("\n".join(seed_rows(res)))


if __name__ == "__main__":
    main()
