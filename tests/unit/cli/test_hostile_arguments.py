"""Random and malformed arguments at every CLI command.

Hypothesis builds argument lists for ``field``, ``utm``, ``run``, ``sweep``, ``train`` and
``bench`` from their options, hostile values and bad files (missing, a directory, binary,
invalid TOML, a valid file with one key broken). ``run``, ``sweep``, ``train`` and ``bench`` are
only given inputs they must reject before any work starts, so each example costs about as much
as ``--help``. Every outcome is exit 0/1 with output or exit 2 with one ``error:`` line; never a
traceback (exit 3); and no example takes more than 5 s (the hypothesis deadline), so nothing
hangs.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from typer.testing import CliRunner

from geomagnav.cli import app
from geomagnav.core.config import toml_text

from helpers.config_edits import SHIPPED


RUNNER = CliRunner()
CLI_FUZZ = settings(max_examples=40, deadline=5000, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

VALUES = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e400", "-1", "0", "91", "361", "2019", "2031", "",
                     "x", "../../etc", "0.0.0.0:8786", "tcp://", "wmm1990", "--json", "-6378137"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**9, 10**9).map(str),
    st.text(max_size=8),
)


def _options(names: list[str]) -> st.SearchStrategy[list[str]]:
    pair = st.tuples(st.sampled_from(names), VALUES).map(list)
    return st.lists(pair, max_size=5).map(lambda pairs: [tok for p in pairs for tok in p])


def _assert_clean(result, args) -> None:
    assert result.exit_code in (0, 1, 2), (args, result.exit_code, result.output)
    assert "Traceback" not in result.output and "internal error" not in result.output, (args, result.output)
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (args, result.stderr)


@pytest.fixture(scope="module", autouse=True)
def _in_a_scratch_directory(tmp_path_factory):
    """Fuzzed ``--out`` values are relative paths: create them in a scratch directory, not the checkout."""
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp_path_factory.mktemp("cwd"))
        yield


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory) -> dict[str, list[str]]:
    """Files every loader must reject, by command."""
    root = tmp_path_factory.mktemp("bad")
    (root / "binary.toml").write_bytes(b"\x00\xff\xfe" * 50)
    (root / "invalid.toml").write_text("this is = = not toml [")
    (root / "dir.toml").mkdir()
    scenario = tomllib.loads((SHIPPED / "paper-clean.toml").read_text())
    scenario["mission"]["waypoints"] = []
    (root / "empty-mission.toml").write_text(toml_text(scenario))
    scenario["mission"]["waypoints"] = [{"lat": 95.0, "lon": 136.0}]
    (root / "lat-95.toml").write_text(toml_text(scenario))
    (root / "sweep-no-methods.toml").write_text(toml_text({"missions": ["paper-clean"], "methods": []}))
    (root / "sweep-unknown-key.toml").write_text(
        toml_text({"missions": ["paper-clean"], "methods": ["gradient-2d"], "seeds": [0], "sed": 1}))
    (root / "train-lr-negative.toml").write_text(toml_text({"learning_rate": -0.005}))
    (root / "train-unknown-key.toml").write_text(toml_text({"epochz": 50}))
    common = [str(root / n) for n in ("binary.toml", "invalid.toml", "dir.toml", "missing.toml")]
    common += ["x" * 300 + ".toml", "../../../../etc/passwd"]
    return {
        "run": common + [str(root / "empty-mission.toml"), str(root / "lat-95.toml"),
                         "no-such-scenario", ""],
        "sweep": common + [str(root / "sweep-no-methods.toml"), str(root / "sweep-unknown-key.toml")],
        "train": common + [str(root / "train-lr-negative.toml"), str(root / "train-unknown-key.toml")],
    }


@CLI_FUZZ
@given(options=_options(["--lat", "--lon", "--epoch", "--alt", "--model", "--anomalies", "--bogus"]),
       flags=st.lists(st.sampled_from(["--json", "--allow-outside-validity"]), max_size=2))
def test_field_random_arguments(options, flags):
    args = ["field", *options, *flags]
    _assert_clean(RUNNER.invoke(app, args), args)


@CLI_FUZZ
@given(options=_options(["--lat", "--lon", "--zone", "--ellipsoid", "--bogus"]),
       flags=st.lists(st.sampled_from(["--json", "--south"]), max_size=2))
def test_utm_random_arguments(options, flags):
    args = ["utm", *options, *flags]
    _assert_clean(RUNNER.invoke(app, args), args)


@CLI_FUZZ
@given(data=st.data(), options=_options(["--method", "--seed", "--out"]))
def test_run_rejects_bad_scenarios_and_options(bad_files, data, options):
    scenario = data.draw(st.sampled_from(bad_files["run"]))
    args = ["run", scenario, *options]
    result = RUNNER.invoke(app, args)
    _assert_clean(result, args)
    assert result.exit_code == 2


@CLI_FUZZ
@given(data=st.data(), options=_options(["--backend", "--workers", "--scheduler", "--runner", "--out"]))
def test_sweep_rejects_bad_files_and_options(bad_files, data, options, tmp_path):
    file = data.draw(st.sampled_from(bad_files["sweep"]))
    args = ["sweep", file, *options, "--no-progress"]
    result = RUNNER.invoke(app, args)
    _assert_clean(result, args)
    assert result.exit_code == 2


@CLI_FUZZ
@given(data=st.data(), out=VALUES)
def test_train_rejects_bad_configs(bad_files, data, out, tmp_path):
    config = data.draw(st.sampled_from(bad_files["train"]))
    args = ["train", "--config", config, "--out", str(tmp_path / "model") if out == "" else out]
    result = RUNNER.invoke(app, args)
    _assert_clean(result, args)
    assert result.exit_code == 2
    assert not (Path(out) / "model.safetensors").exists() if out else True


@CLI_FUZZ
@given(name=st.one_of(st.sampled_from(["", "robust", "../robustness", "ROBUSTNESS"]), st.text(max_size=8)),
       options=_options(["--missions", "--seed", "--methods", "--backend", "--workers", "--scheduler", "--out"]))
def test_bench_rejects_unknown_benchmarks_and_bad_options(name, options):
    if name == "robustness":
        name = "robustness-x"
    args = ["bench", name, *options]
    result = RUNNER.invoke(app, args)
    _assert_clean(result, args)
    assert result.exit_code == 2
