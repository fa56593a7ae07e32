"""Deep-RL navigators: tiny training, pickle-free policy files, the navigators on paper-clean."""

import json
import pickle
import warnings

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

from geomagnav.core.errors import ConfigError, ModelFileError  # noqa: E402
from geomagnav.core.registry import get_navigator  # noqa: E402
from geomagnav.learning import rl  # noqa: E402
from geomagnav.learning.io import content_sha256  # noqa: E402
from geomagnav.sim import mission_generators, run_mission  # noqa: E402
from geomagnav.sim.scenario import load_scenario  # noqa: E402

TINY = {
    "td3-gradient": {"algo": "td3-gradient", "timesteps": 160, "n_envs": 1, "checkpoint_every": 80,
                     "td3": {"learning_starts": 80, "buffer_size": 1000, "batch_size": 8, "net_arch": [8, 8]}},
    "ppo-lstm": {"algo": "ppo-lstm", "timesteps": 64, "n_envs": 1,
                 "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1, "lstm_hidden": 4, "net_arch": [4]}},
}


DISTIL = {"algo": "distilled", "n_envs": 1, "missions": {"leg_km": [20.0, 40.0]},
          "td3": {"learning_starts": 50, "buffer_size": 1000, "batch_size": 32, "net_arch": [8]},
          "distill": {"teacher_timesteps": 120, "rounds": 2, "episodes": 2, "epochs": 20,
                      "teachers": [[{"lat_min": 20.0, "lat_max": 30.0, "lon_min": 130.0, "lon_max": 140.0}],
                                   [{"lat_min": 30.0, "lat_max": 40.0, "lon_min": -55.0, "lon_max": -40.0}]]}}


@pytest.fixture(scope="module")
def distilled(tmp_path_factory):
    d = tmp_path_factory.mktemp("distilled")
    return d, rl.train_rl(rl.RLTrainingConfig.model_validate(DISTIL), d, progress=False)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = {}
    for algo, raw in TINY.items():
        d = tmp_path_factory.mktemp(algo)
        out[algo] = (d, rl.train_rl(rl.RLTrainingConfig.model_validate(raw), d, progress=False))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(TINY))
def test_tiny_training_is_bitwise_reproducible(trained, tmp_path, algo, monkeypatch):
    import tempfile

    d, first = trained[algo]
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "temp"))
    (tmp_path / "temp").mkdir()
    second = rl.train_rl(rl.RLTrainingConfig.model_validate(TINY[algo]), tmp_path / "out", progress=False)
    assert first.sha256 == second.sha256
    assert list((tmp_path / "temp").iterdir()) == []  # no SB3-* log folder left in the temp dir
    assert first.timesteps == TINY[algo]["timesteps"]


def test_tiny_training_writes_the_policy_files(trained):
    for algo, (d, result) in trained.items():
        assert result.timesteps == TINY[algo]["timesteps"]
        assert sorted(result.sha256) == sorted(p.name for p in rl.policy_files(d, algo))
        assert rl.load_policy(d, algo).sidecar.algo == algo


@pytest.mark.parametrize("algo", sorted(TINY))
def test_policy_round_trip_matches_sb3_without_pickle(trained, monkeypatch, algo):
    d, _ = trained[algo]
    cfg = rl.RLTrainingConfig.model_validate(TINY[algo])
    # the SB3 model of the last checkpoint is the trained one only for TD3's final save; rebuild it
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([rl._env_factory(cfg.scenario, cfg.env_config(), cfg.missions)])
    model = rl._new_model(cfg, venv, cfg.env_config())
    tensors, arch = rl.export_state(model, algo)
    rl.save_policy(d / "fresh", algo, tensors, arch, algo, cfg.env_config(), {})

    def no_pickle(*a, **k):
        raise AssertionError("pickle used")

    monkeypatch.setattr(pickle, "loads", no_pickle)
    monkeypatch.setattr(pickle, "load", no_pickle)
    monkeypatch.setattr(torch, "load", no_pickle)
    policy = rl.load_policy(d / "fresh", algo)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-2, 2, size=(6, arch.n_obs)).astype(np.float32)
    state, start = None, np.ones(1, bool)
    for x in obs:
        ours = policy(x)
        theirs, state = model.predict(x[None], state=state, episode_start=start, deterministic=True)
        start = np.zeros(1, bool)
        assert abs(ours - float(theirs[0, 0])) < 1e-5
    venv.close()


def test_corrupt_policy_files_are_refused(trained, tmp_path):
    d, _ = trained["td3-gradient"]
    for p in d.glob("td3-gradient.*"):
        (tmp_path / p.name).write_bytes(p.read_bytes())
    w = tmp_path / "td3-gradient.safetensors"
    w.write_bytes(w.read_bytes()[:-4] + b"abcd")
    with pytest.raises(ModelFileError, match="SHA-256"):
        rl.load_policy(tmp_path, "td3-gradient")
    (tmp_path / "td3-gradient.json").write_text('{"format": "geomagnav-rl-policy/1", "extra": 1}')
    with pytest.raises(ModelFileError):
        rl.load_policy(tmp_path, "td3-gradient")


@pytest.mark.slow
def test_resume_continues_from_the_checkpoint(trained, tmp_path):
    raw = dict(TINY["td3-gradient"], timesteps=100)
    rl.train_rl(rl.RLTrainingConfig.model_validate(raw), tmp_path, progress=False)
    assert (tmp_path / "checkpoints" / "model.zip").exists()
    more = rl.train_rl(rl.RLTrainingConfig.model_validate(dict(raw, timesteps=160)), tmp_path, progress=False,
                       resume=True)
    assert more.timesteps == 160


def test_distilled_student_learns_its_teachers_actions(distilled):
    d, result = distilled
    policy = rl.load_policy(d, "distilled")
    side = policy.sidecar
    assert side.algo == "distilled" and side.architecture.kind == "mlp-tanh" and side.architecture.hidden == [8]
    assert sorted(side.metrics["teachers"]) == ["teacher-0", "teacher-1"]
    for i, box in enumerate(DISTIL["distill"]["teachers"]):  # each teacher flew only its own box
        teacher = rl.load_policy(d / "teachers" / f"teacher-{i}", "td3-gradient").sidecar
        assert teacher.config["missions"]["boxes"] == box and teacher.config["seed"] == i
        assert side.metrics["teachers"][f"teacher-{i}"] == teacher.sha256
    rounds = side.metrics["rounds"]
    assert [r["flown_by"] for r in rounds] == ["teachers", "student", "student"]
    assert all(a["samples"] < b["samples"] for a, b in zip(rounds, rounds[1:]))  # DAgger keeps every rollout
    # the regression fits: its error is well under the spread of the teachers' actions
    import torch

    from geomagnav.env.mapfree import MapFreeEnv

    cfg = rl.RLTrainingConfig.model_validate(DISTIL)
    env = MapFreeEnv(cfg.scenario, cfg.env_config(), rl._teacher_config(cfg, 0).missions)
    teacher = rl.load_policy(d / "teachers" / "teacher-0", "td3-gradient")
    xs, ys, _ = rl._rollouts(env, teacher, teacher, [7, 8])
    with torch.no_grad():
        pred = policy.net(torch.as_tensor(np.asarray(xs, np.float32)))[0].numpy().ravel()
    assert np.mean((pred - np.asarray(ys)) ** 2) < 0.5 * np.var(ys)


@pytest.mark.slow
def test_distillation_is_bitwise_reproducible_and_resumes_without_retraining_teachers(distilled, tmp_path,
                                                                                     monkeypatch):
    _, first = distilled
    assert rl.train_rl(rl.RLTrainingConfig.model_validate(DISTIL), tmp_path, progress=False).sha256 == first.sha256
    calls = []
    monkeypatch.setattr(rl, "train_rl", lambda *a, **k: calls.append(a))
    again = rl.train_distilled(rl.RLTrainingConfig.model_validate(DISTIL), tmp_path, progress=False, resume=True)
    assert calls == [] and again.sha256 == first.sha256


def test_config_is_strict(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('algo = "td3-gradient"\n[td3]\nlearnig_rate = 1e-3\n')
    with pytest.raises(ConfigError, match="learnig_rate"):
        rl.load_rl_config(p)


def test_cli_train_rl(tmp_path):
    from typer.testing import CliRunner

    from geomagnav.cli import app

    cfg = tmp_path / "tiny.toml"
    cfg.write_text('algo = "ppo-lstm"\ntimesteps = 64\nn_envs = 1\n[ppo]\nn_steps = 32\nbatch_size = 16\n'
                   'n_epochs = 1\nlstm_hidden = 4\nnet_arch = [4]\n')
    res = CliRunner().invoke(app, ["train-rl", "--config", str(cfg), "--out", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "o" / "ppo-lstm.safetensors").exists()
    res = CliRunner().invoke(app, ["train-rl", "--algo", "td3-gradient", "--config", str(cfg), "--out", str(tmp_path)])
    assert res.exit_code == 2


@pytest.mark.parametrize("method", ["td3-gradient", "ppo-lstm", "distilled", "inclination-only"])
def test_new_navigators_fly_paper_clean(method):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = load_scenario("paper-clean")
    g = mission_generators(0)
    nav = get_navigator(method, {}, g["navigator"])
    r = run_mission(sc.spec, nav, generators=g)
    assert r.steps > 0 and r.end_reason in ("reached", "max_iterations")
    again = run_mission(sc.spec, get_navigator(method, {}, mission_generators(0)["navigator"]), seed=0)
    assert again.summary() == r.summary()


def test_shipped_policies_match_their_sidecars():
    for stem in ("td3-gradient", "ppo-lstm", "distilled"):
        w, s = rl.policy_files(rl.default_policy_dir(), stem)
        side = rl.PolicySidecar.model_validate_json(s.read_text(), strict=True)
        assert content_sha256(json.loads(s.read_text()), w.read_bytes()) == side.sha256
        assert side.algo == stem
