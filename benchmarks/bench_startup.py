"""Start-up cost of one ``geomagnav run`` process: a map-free baseline against a learned navigator.

Run: .venv/bin/python benchmarks/bench_startup.py [--repeats 3] [--scenario paper-clean]
     [--methods gradient-2d,attention-dr] [--src DIR ...] [--json]

Each repeat runs ``geomagnav run SCENARIO --method METHOD --json`` as a fresh subprocess (the
interpreter, the imports, loading the model, the mission, the JSON record) and times its wall
clock; methods are interleaved within a repeat, so a change in the machine's load hits each alike.
Printed per method: the median and every repeat (seconds), and the learned navigator's excess
over the first method. ``--src`` (repeatable) times the same commands with other source trees
(``DIR`` on PYTHONPATH; e.g. a worktree of the code before a change), interleaved with the others,
for a before/after comparison under the same load. The machine may be shared: the load average is printed beside the timings.

The excess of ``attention-dr`` over ``gradient-2d`` should be loading the shipped model (NumPy
and its compiled kernel, cached on disk; PyTorch is not imported in flight) and the network's
steps, nothing else.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def time_run(scenario: str, method: str, src: Path = ROOT / "src") -> float:
    """Wall seconds of one ``geomagnav run`` subprocess with ``src`` first on PYTHONPATH (it must
    succeed)."""
    env = {**os.environ, "PYTHONPATH": str(src) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [sys.executable, "-m", "geomagnav", "run", scenario, "--method", method, "--json"]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")
    json.loads(done.stdout)  # one JSON object
    return seconds


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="paper-clean")
    ap.add_argument("--methods", default="gradient-2d,attention-dr")
    ap.add_argument("--src", action="append", default=[], type=Path,
                    help="another source tree to time (repeatable); its rows are named METHOD@DIR")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    trees = [(None, ROOT / "src"), *((str(d), d.resolve()) for d in args.src)]
    runs = [(m if tag is None else f"{m}@{tag}", m, src) for tag, src in trees
            for m in args.methods.split(",") if m]
    methods = [name for name, _, _ in runs]
    times: dict[str, list[float]] = {name: [] for name in methods}
    load0 = os.getloadavg()[0]
    for _ in range(args.repeats):
        for name, m, src in runs:
            times[name].append(time_run(args.scenario, m, src))
    out = {"scenario": args.scenario, "repeats": args.repeats,
           "load_average": [round(load0, 2), round(os.getloadavg()[0], 2)],
           "seconds": {m: [round(t, 3) for t in ts] for m, ts in times.items()},
           "median_s": {m: round(statistics.median(ts), 3) for m, ts in times.items()}}
    if args.json:
        print(json.dumps(out))
        return out
    print(f"geomagnav run {args.scenario} --json, {args.repeats} repeats, load average "
          f"{out['load_average'][0]} -> {out['load_average'][1]} ({os.cpu_count()} cores)")
    first = methods[0]
    for m in methods:
        excess = "" if m == first else f"  (+{out['median_s'][m] - out['median_s'][first]:.2f} s over {first})"
        print(f"  {m:<36} median {out['median_s'][m]:.2f} s  runs {', '.join(f'{t:.2f}' for t in times[m])}{excess}")
    return out


if __name__ == "__main__":
    main()
