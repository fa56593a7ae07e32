"""``geomagnav run``: the JSON record and the ``--out`` files, bad input is exit 2, and a scenario
name with path traversal writes only inside ``--out``.
"""

import json
import math
from importlib import resources
from pathlib import Path

from typer.testing import CliRunner

from geomagnav.cli import app


def test_a_scenario_name_with_path_traversal_writes_only_inside_out(tmp_path):
    text = (resources.files("geomagnav") / "scenarios" / "paper-clean.toml").read_text()
    text = text.replace('name = "paper-clean"', 'name = "../../../escaped"')
    text = text.replace("max_iterations = 300", "max_iterations = 5")
    scenario = tmp_path / "evil.toml"
    scenario.write_text(text)
    out = tmp_path / "deep" / "out"
    result = CliRunner().invoke(app, ["run", str(scenario), "--out", str(out), "--json"])
    written = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    assert result.exit_code in (0, 2), result.output
    assert all(p == Path("evil.toml") or out in (tmp_path / p).parents for p in written), written


def test_cli_run_json_and_out(tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["run", "paper-clean", "--method", "gradient-2d", "--json", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    rec = json.loads(res.stdout)
    for key in ("scenario", "method", "seed", "config_hash", "version", "reached", "steps", "distance_km",
                "deviation", "heading_variance", "arrival", "end_reason", "legs"):
        assert key in rec
    assert rec["reached"] and math.isfinite(rec["arrival"]["lat"]) and len(rec["legs"]) == 1
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["result.json", "trajectory.csv", "trajectory.png"]
    assert (tmp_path / "o" / "trajectory.png").read_bytes()[:4] == b"\x89PNG"
    header = (tmp_path / "o" / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert {"truth_north", "dr_east", "F_Bx", "objective", "heading_exec"} <= set(header)
    again = runner.invoke(app, ["run", "paper-clean", "--method", "gradient-2d", "--json"])
    assert json.loads(again.stdout) == rec


def test_cli_run_bad_input_exits_2(tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["run", "paper-clean", "--method", "nope"])
    assert res.exit_code == 2 and "error: unknown navigator 'nope'" in res.output
    res = runner.invoke(app, ["run", str(tmp_path / "x.toml")])
    assert res.exit_code == 2 and "error:" in res.output
    res = runner.invoke(app, ["run", "paper-clean", "--seed=-1"])
    assert res.exit_code == 2 and "--seed" in res.output


def test_cli_run_says_where_the_network_headed_against_its_destination_estimate(tmp_path, run):
    from geomagnav.core.config import toml_text
    from geomagnav.experiments.robustness import world_mission

    path = tmp_path / "world-0086.toml"  # clean, south Atlantic: docs/results.md, "The network against its own estimate"
    path.write_text(toml_text(world_mission(86, 0)))
    text = run("run", str(path), "--method", "attention-dr")
    assert text.exit_code == 0, text.output
    assert "steps steered the calculated heading θ' where the network headed against its own destination estimate" in text.stdout
    record = json.loads(run("run", str(path), "--method", "attention-dr", "--json").stdout)
    assert record["contradicted_steps"] > 0 and record["reached"] and record["fallback_steps"] == 0
