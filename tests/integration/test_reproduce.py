"""``geomagnav reproduce`` end to end with a small model: every table and figure, the report in
Chromium, and a resumed second run that gives the same tables.
"""

import json

import pytest

from geomagnav.experiments.reproduce import reproduce
from geomagnav.sim.scenario import load_scenario


PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def small_model(tmp_path_factory):
    """A deliberately small TA-LSTM (not the paper's config): the pipeline, not its quality."""
    from geomagnav.learning.config import DataConfig, TrainingConfig
    from geomagnav.learning.training import train_and_save

    from geomagnav.learning.config import load_training_config

    out = tmp_path_factory.mktemp("model")
    cfg = TrainingConfig(epochs=2, calibration_legs=3, data=DataConfig(n_missions=20))
    train_and_save(cfg, load_scenario("paper-clean").spec, out, progress=False)
    paper = load_training_config(preset="paper")
    paper = paper.model_copy(update={"epochs": 2, "calibration_legs": 3, "compile": False,
                                     "data": paper.data.model_copy(update={"n_missions": 20})})
    train_and_save(paper, load_scenario("paper-clean").spec, out, ablation=False, progress=False, stem="model-paper")
    return out


@pytest.mark.slow  # a small reproduction, then its resume: 39 s, and 10 s to train the small model
def test_reproduce_writes_every_table_and_figure_and_resumes(tmp_path, small_model, check_report_in_chromium):
    out = tmp_path / "results"
    first = reproduce(out, runs=3, seeds=2, model=small_model, extras=False, workers=2,
                      progress=False, world_missions=2, crust_seeds=1)
    tables = ["targets", "table1", "table2", "table1-seeds", "table2-seeds", "multi",
              "world-robustness", "world-robustness-fields", "world-robustness-placement", "world-robustness-why", "crust", "crust-gradients"]
    names = {p.name for p in (out / "tables").iterdir()}
    assert names == {f"{t}.{e}" for t in tables for e in ("md", "csv")}
    fig_ids = [f.id for f in first.figures]
    assert set(fig_ids) >= {"fig6", "fig7", "fig9", "fig10", "fig11", "fig12", "fig13",
                            "attention-paper-clean", "attention-paper-anomaly", "world-robustness",
                            "crust-gradients"}
    assert all(f.path.read_bytes().startswith(PNG) for f in first.figures)
    t1 = (out / "tables" / "table1.md").read_text()
    assert "| Attention-DR | paper | (20.812°N, 135.954°E) | 380.721 | 85 |" in t1
    assert "| 2-D approach | ours |" in t1 and "| Evolutionary | ours |" in t1
    multi = (out / "tables" / "multi.md").read_text()
    assert "| Attention-DR (geomagnav) | 3 |" in multi and "-17.4%" in multi and "Noise model" in multi
    summary = json.loads((out / "summary.json").read_text())
    assert summary["version"] and len(summary["config_hash"]) == 64
    run_files = list((out / "runs").glob("*.json"))
    # tables, multi figure, stats, seeds, world missions × methods, then the crust section's
    # seed 0 of the three crust scenarios and of paper-multi for evolutionary (the plain
    # scenarios' others are the seed repeats' and the statistics' runs)
    assert len(run_files) == 4 * 2 + 2 + 3 * 3 + 4 * 2 * 2 + 2 * 3 + 3 * 4 + 1
    world = (out / "tables" / "world-robustness.md").read_text()
    assert "beyond the paper, 2 missions" in world and "| paper | Attention-DR (geomagnav) | 1 |" in world
    assert "| north-atlantic | Evolutionary | 1 |" in world and "| all | 2-D approach | 2 |" in world
    why = (out / "tables" / "world-robustness-why.md").read_text()
    assert "| with anomalies | Attention-DR (geomagnav) | " in why and "No limit of the field" in why
    rec = json.loads(run_files[0].read_text())
    assert {"seed", "config_hash", "version", "code"} <= set(rec["provenance"])
    targets = (out / "tables" / "targets.md").read_text()
    assert "| paper-clean | 2-D approach | reaches with deviation <= 0.03 |" in targets
    assert "| paper-multi | Attention-DR (geomagnav) |" in targets and ("PASS" in targets or "FAIL" in targets)
    seeds_md = (out / "tables" / "table2-seeds.md").read_text()
    assert "| Attention-DR (geomagnav) | 2 |" in seeds_md and "| Evolutionary | 2 |" in seeds_md
    crust = (out / "tables" / "crust.md").read_text()
    assert "beyond the paper, seeds 0..0" in crust
    for route in ("§4.1", "§4.2", "§4.3"):
        for label in ("Attention-DR (geomagnav)", "Attention-DR (as printed)", "2-D approach", "Evolutionary"):
            assert f"| {route} | {label} | 1 |" in crust
    assert "| §4.1/§4.2 route" in (out / "tables" / "crust-gradients.md").read_text()
    dom = {"world-robustness": "figure-world-robustness", "crust-gradients": "figure-crust-gradients"}
    check_report_in_chromium(out / "report.html", [dom.get(f, f) for f in fig_ids], tables)
    table2 = (out / "tables" / "table2.csv").read_text()

    again = reproduce(out, runs=3, seeds=2, model=small_model, extras=False, workers=2,
                      progress=False, world_missions=2, crust_seeds=1)
    assert again.seconds["runs"] < first.seconds["runs"]
    assert "35 resumed" in (out / "report.html").read_text()  # tables, multi figure, stats, seeds
    assert (out / "tables" / "table2.csv").read_text() == table2
