"""``bench robustness`` beyond the in-process runs: a crust mission file replayed by ``geomagnav
run`` gives the benchmark's result, and the command in a fresh process accepts a learned
navigator.
"""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

from geomagnav.experiments.robustness import (
    CRUST_NOTE,
    crust_anomaly,
    random_mission,
    run_robustness,
)
from geomagnav.sim.scenario import load_scenario


def test_robustness_benchmark_over_the_crust_keeps_it_in_the_control(tmp_path):
    (table, why), fig = run_robustness(tmp_path, missions=2, methods=("oracle",), backend="serial",
                                        progress=False, crust=True)
    assert table.name == "robustness-crust" and fig.name == "robustness-crust.png"
    assert why.name == "robustness-crust-why" and "over the real crust" in why.title
    assert CRUST_NOTE in table.notes and table.header[-1].startswith("Success without the anomalies (crust kept)")
    assert (tmp_path / "robustness-crust.md").read_text() == table.markdown()
    crust = {"type": "crust", "source": "wmmhr2025", "degrees": [16, 133]}
    assert crust_anomaly() == crust
    plain = json.loads(json.dumps(random_mission(0, 0)))
    full = tomllib.loads((tmp_path / "missions" / "robust-0000-crust.toml").read_text())
    control = tomllib.loads((tmp_path / "missions" / "robust-0000-crust-control.toml").read_text())
    assert full["anomaly"] == [crust, *plain["anomaly"]] and control["anomaly"] == [crust]
    for doc in (full, control):
        assert {k: doc[k] for k in ("seed", "mission", "field", "projection", "sensors")} == \
            {k: plain[k] for k in ("seed", "mission", "field", "projection", "sensors")}
    sc = load_scenario(tmp_path / "missions" / "robust-0000-crust-control.toml")
    assert [a.config.type for a in sc.field.anomalies] == ["crust"]
    runs = {json.loads(f.read_text())["result"]["scenario"]: json.loads(f.read_text())["result"]
            for f in (tmp_path / "runs").glob("*.json")}
    path = tmp_path / "missions" / "robust-0001-crust.toml"
    done = subprocess.run([str(Path(sys.executable).parent / "geomagnav"), "run", str(path), "-m",
                           "oracle", "--json"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    replay = json.loads(done.stdout)
    assert (replay["steps"], replay["distance_km"]) == (runs[replay["scenario"]]["steps"],
                                                        runs[replay["scenario"]]["distance_km"])


def test_bench_robustness_command_with_a_learned_navigator(tmp_path):
    """A fresh process: the learned navigators must be registered before methods are checked."""
    done = subprocess.run([str(Path(sys.executable).parent / "geomagnav"), "bench", "robustness",
                           "--missions", "1", "--methods", "attention-dr,broyden", "--backend",
                           "serial", "--no-progress", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "| Attention-DR (geomagnav) | 1 |" in done.stdout and "| Broyden | 1 |" in done.stdout
