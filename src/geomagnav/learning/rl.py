"""Deep-RL navigators' policies: training with Stable-Baselines3, and pickle-free policy files.

Algorithms (``algo``) and our reading of their papers (the papers' full text was not available;
what is not printed in their abstracts is our choice, documented here and in docs/paper.md):

- ``td3-gradient`` (Bai et al. 2024, arXiv 2410.15837): TD3 whose state is the measured D, I, H and
  their history (`geomagnav.env.features.FeatureEncoder`, 4 readings) and whose action is guided by
  the geomagnetic gradient-based parallel approach: the action is a heading change of at most
  ``max_turn_deg`` from the gradient heading θ' of eq 5-7 (``action = "guided"``), so the agent
  corrects θ' instead of exploring the whole circle. Hyper-parameters: SB3's TD3 defaults (those of
  Fujimoto et al. 2018: lr 1e-3, τ 0.005, γ 0.99, policy delay 2, target noise 0.2 clipped at 0.5,
  batch 256) with a smaller actor/critic (64, 64) and buffer, and Gaussian exploration σ = 0.2.
- ``ppo-lstm`` (Zhang, Bai et al., Sensors 25(12) 3699, 2025): recurrent PPO (sb3-contrib
  ``RecurrentPPO``) over the observed field: the same per-reading errors of D, I, H, F and the last
  heading, one reading of history (the LSTM holds the rest), without θ'; the action is a heading
  change from the last heading (``action = "turn"``). Hyper-parameters: SB3's PPO defaults (lr 3e-4,
  γ 0.99, GAE λ 0.95, clip 0.2, 10 epochs) with 64 LSTM units and a (64,) head.

- ``distilled`` (Bai et al. 2025, arXiv 2502.05069): multi-teacher policy distillation. One
  td3-gradient teacher is trained per group of regions (``[distill] teachers``, by default three
  groups of the seven training boxes), then one student with the teachers' actor network and
  features learns every teacher's deterministic action a_T(s) by regression,
  min_θ Σ (π_θ(s) − a_T(s))², on the states s of rollouts in the teacher's regions: the teachers'
  own first, then the student's (DAgger, Ross et al. 2011: the region's teacher labels the states
  the student reaches), ``rounds`` times, all rollouts kept.

All train on random one-leg missions (`geomagnav.env.missions.RandomMissions`), on 2 processes
(SB3 ``SubprocVecEnv``), each with one torch thread; a run is seeded (``seed``) and the policy file
is a function of the config alone (bitwise: the tests and docs/results.md check it).

Files: ``<algo>.safetensors`` (the policy network's state dict; for TD3 the actor, for recurrent PPO
the actor LSTM, the policy head and the action layer) and ``<algo>.json``, a strict pydantic
sidecar (`PolicySidecar`: format, algorithm, environment config, architecture, training config,
weights SHA-256). Loading rebuilds the network in plain torch from the sidecar and reads the
tensors with safetensors: nothing is unpickled, and neither SB3 nor Gymnasium is needed to fly a
policy. Training checkpoints (``OUT/checkpoints/``) are SB3's own zip files and replay buffers,
which SB3 unpickles on ``--resume``: they are the training command's own working files, never read
by a navigator.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from geomagnav.core.config import StrictModel, read_toml, validation_message
from geomagnav.core.errors import ConfigError, ModelFileError
from geomagnav.core.fileio import atomic_write_bytes, package_version
from geomagnav.learning.io import content_sha256, read_signed_files
from geomagnav.env.features import EnvConfig
from geomagnav.env.missions import WORLD_BOXES, RandomMissions, RegionBox

__all__ = ["ALGOS", "FORMAT", "TD3Config", "PPOConfig", "RLTrainingConfig", "load_rl_config",
           "DistillConfig", "PolicySidecar", "Policy", "save_policy", "load_policy", "default_policy_dir", "train_rl",
           "train_distilled"]

ALGOS = ("td3-gradient", "ppo-lstm", "distilled")
FORMAT = "geomagnav-rl-policy/1"
MAX_UNITS = 1024


class TD3Config(StrictModel):
    """``[td3]``."""

    learning_rate: float = Field(1e-3, gt=0.0)
    buffer_size: int = Field(200_000, ge=1000)
    learning_starts: int = Field(2000, ge=0)
    batch_size: int = Field(256, ge=1)
    tau: float = Field(0.005, gt=0.0, le=1.0)
    policy_delay: int = Field(2, ge=1)
    target_policy_noise: float = Field(0.2, ge=0.0)
    target_noise_clip: float = Field(0.5, ge=0.0)
    action_noise_sigma: float = Field(0.2, ge=0.0)
    train_freq: int = Field(1, ge=1)
    gradient_steps: int = Field(1, ge=1)
    net_arch: list[int] = Field(default_factory=lambda: [64, 64], min_length=1, max_length=8)


class PPOConfig(StrictModel):
    """``[ppo]``."""

    learning_rate: float = Field(3e-4, gt=0.0)
    n_steps: int = Field(512, ge=8)
    batch_size: int = Field(128, ge=2)
    n_epochs: int = Field(10, ge=1)
    gae_lambda: float = Field(0.95, gt=0.0, le=1.0)
    clip_range: float = Field(0.2, gt=0.0)
    ent_coef: float = Field(0.0, ge=0.0)
    log_std_init: float = Field(-1.0, ge=-5.0, le=2.0)
    lstm_hidden: int = Field(64, ge=1, le=MAX_UNITS)
    net_arch: list[int] = Field(default_factory=lambda: [64], min_length=1, max_length=8)


def _teacher_groups() -> list[list[RegionBox]]:
    """West Pacific (the paper's box, north-west Pacific), Atlantic and Indian, east Pacific."""
    return [[RegionBox(**WORLD_BOXES[i]) for i in group] for group in ((0, 4), (1, 2, 3), (5, 6))]


class DistillConfig(StrictModel):
    """``[distill]`` (algo ``distilled``): the teachers and the student's regression."""

    teachers: list[list[RegionBox]] = Field(default_factory=_teacher_groups, min_length=1, max_length=16,
                                            description="the boxes of each teacher's random missions")
    teacher_timesteps: int = Field(30_000, ge=1, le=100_000_000)
    rounds: int = Field(4, ge=0, le=100, description="DAgger rounds after the teachers' own rollouts")
    episodes: int = Field(12, ge=1, le=10_000, description="rollouts per teacher and round")
    epochs: int = Field(30, ge=1, le=10_000)
    batch_size: int = Field(256, ge=1)
    learning_rate: float = Field(1e-3, gt=0.0)

    @model_validator(mode="after")
    def _groups(self):
        if any(not group for group in self.teachers):
            raise ValueError("every teacher needs at least one box")
        return self


def _default_env(algo: str) -> EnvConfig:
    if algo == "ppo-lstm":
        return EnvConfig(elements=("D", "I", "H"), history=1, guide=False, action="turn", max_turn_deg=45.0)
    return EnvConfig(elements=("D", "I", "H"), history=4, guide=True, action="guided", max_turn_deg=60.0)


class RLTrainingConfig(StrictModel):
    """A ``geomagnav train-rl`` config (TOML; every key but ``algo`` optional)::

        algo = "td3-gradient"
        seed = 0
        timesteps = 60000
        [missions]          # geomagnav.env.missions.RandomMissions
        leg_km = [150.0, 500.0]
        [env]               # geomagnav.env.features.EnvConfig (the algorithm's defaults)
        [td3]               # or [ppo]; distilled: [td3] for its teachers, and [distill]
    """

    algo: Literal["td3-gradient", "ppo-lstm", "distilled"]
    seed: int = Field(0, ge=0, lt=2**31)
    timesteps: int = Field(60_000, ge=1, le=100_000_000)
    n_envs: int = Field(2, ge=1, le=64)
    scenario: str = "paper-clean"  # the base scenario: field, epoch, vehicle and sensor settings
    checkpoint_every: int = Field(20_000, ge=1)
    missions: RandomMissions = RandomMissions()  # the seven WORLD_BOXES
    env: EnvConfig | None = None
    td3: TD3Config = TD3Config()
    ppo: PPOConfig = PPOConfig()
    distill: DistillConfig = DistillConfig()

    def env_config(self) -> EnvConfig:
        return self.env if self.env is not None else _default_env(self.algo)

    def recorded(self) -> dict[str, Any]:
        """The config as a policy sidecar records it (``[distill]`` only for ``distilled``)."""
        return self.model_dump(mode="json", exclude=None if self.algo == "distilled" else {"distill"})


def load_rl_config(path: str | Path) -> RLTrainingConfig:
    """Read and validate a training TOML (`ConfigError` with one line naming the key)."""
    raw = read_toml(path, "RL training config")
    try:
        return RLTrainingConfig.model_validate(raw)
    except ValidationError as err:
        raise ConfigError(validation_message(err, str(path))) from None


# -- policy files ----------------------------------------------------------------------------
class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Architecture(_Table):
    kind: Literal["mlp-tanh", "lstm-mlp"]
    n_obs: int = Field(ge=1, le=4096)
    hidden: list[int]
    lstm_hidden: int = 0
    activation: Literal["relu", "tanh"]


class PolicySidecar(_Table):
    """The JSON sidecar of a policy file."""

    format: Literal["geomagnav-rl-policy/1"]
    algo: Literal["td3-gradient", "ppo-lstm", "distilled"]
    package_version: str
    architecture: Architecture
    env: dict[str, Any]
    config: dict[str, Any]
    sha256: str  # `geomagnav.learning.io.content_sha256` over the weights and the rest of the sidecar
    metrics: dict[str, Any] = {}


def default_policy_dir() -> Path:
    """The trained policies shipped with the package."""
    return Path(__file__).with_name("default_policies")


def _mlp(torch, sizes: list[int], activation: str, final=None):
    act = torch.nn.ReLU if activation == "relu" else torch.nn.Tanh
    layers: list = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [torch.nn.Linear(a, b), act()]
    if final == "drop":
        layers = layers[:-1]
    elif final == "tanh":
        layers = layers[:-1] + [torch.nn.Tanh()]
    return torch.nn.Sequential(*layers)


def build_network(arch: Architecture):
    """The policy network of ``arch`` in plain torch (state-dict keys as SB3 names them)."""
    import torch

    if arch.kind == "mlp-tanh":  # TD3 actor: mu = MLP + tanh
        class Actor(torch.nn.Module):
            def __init__(self):
                super().__init__()
                self.mu = _mlp(torch, [arch.n_obs, *arch.hidden, 1], arch.activation, "tanh")

            def forward(self, x, state=None):
                return self.mu(x), None
        return Actor()

    class Recurrent(torch.nn.Module):  # recurrent PPO actor: LSTM -> policy MLP -> action layer
        def __init__(self):
            super().__init__()
            self.lstm_actor = torch.nn.LSTM(arch.n_obs, arch.lstm_hidden)
            self.policy_net = _mlp(torch, [arch.lstm_hidden, *arch.hidden], arch.activation)
            self.action_net = torch.nn.Linear(arch.hidden[-1], 1)

        def forward(self, x, state=None):
            out, state = self.lstm_actor(x.unsqueeze(0), state)
            return self.action_net(self.policy_net(out[0])), state
    return Recurrent()


class Policy:
    """A loaded policy: ``policy(features) -> action`` in [-1, 1], ``reset()`` between legs."""

    def __init__(self, network, sidecar: PolicySidecar):
        import torch

        self._torch = torch
        self.net = network.eval()
        self.sidecar = sidecar
        self.env = EnvConfig.model_validate(sidecar.env)
        self.state = None

    def reset(self) -> None:
        self.state = None

    def __call__(self, features: np.ndarray) -> float:
        torch = self._torch
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(features, np.float32)).reshape(1, -1)
            a, self.state = self.net(x, self.state)
        return float(np.clip(a.numpy().reshape(-1)[0], -1.0, 1.0))


def policy_files(directory: str | Path, stem: str) -> tuple[Path, Path]:
    d = Path(directory)
    return d / f"{stem}.safetensors", d / f"{stem}.json"


def export_state(model, algo: str) -> tuple[dict, Architecture]:
    """The policy network's tensors and architecture of a trained SB3 model."""
    pol = model.policy
    if algo == "td3-gradient":
        sd = {f"mu.{k}": v for k, v in pol.actor.mu.state_dict().items()}
        n_obs = int(pol.observation_space.shape[0])
        arch = Architecture(kind="mlp-tanh", n_obs=n_obs, hidden=list(pol.net_arch), activation="relu")
    else:
        sd = {**{f"lstm_actor.{k}": v for k, v in pol.lstm_actor.state_dict().items()},
              **{f"policy_net.{k}": v for k, v in pol.mlp_extractor.policy_net.state_dict().items()},
              **{f"action_net.{k}": v for k, v in pol.action_net.state_dict().items()}}
        n_obs = int(pol.observation_space.shape[0])
        hidden = [m.out_features for m in pol.mlp_extractor.policy_net if hasattr(m, "out_features")]
        arch = Architecture(kind="lstm-mlp", n_obs=n_obs, hidden=hidden, lstm_hidden=pol.lstm_actor.hidden_size,
                            activation="tanh")
    return {k: v.detach().cpu().contiguous() for k, v in sd.items()}, arch


def save_policy(directory: str | Path, stem: str, tensors: dict, arch: Architecture, algo: str,
                env: EnvConfig, config: dict[str, Any], metrics: dict[str, Any] | None = None) -> Path:
    """Write ``<stem>.safetensors`` and ``<stem>.json`` atomically; returns the directory."""
    from safetensors.torch import save

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    wp, sp = policy_files(d, stem)
    weights = save(tensors, metadata={"format": FORMAT})
    atomic_write_bytes(wp, weights)
    sidecar = {"format": FORMAT, "algo": algo, "package_version": package_version(),
               "architecture": arch.model_dump(mode="json"), "env": env.model_dump(mode="json"),
               "config": config, "metrics": metrics or {}}
    sidecar["sha256"] = content_sha256(sidecar, weights)
    atomic_write_bytes(sp, (json.dumps(sidecar, indent=2, sort_keys=True) + "\n").encode())
    return d


def load_policy(directory: str | Path | None, stem: str) -> Policy:
    """Rebuild a policy from its sidecar and weights (no pickle); `ModelFileError` if they do not match."""
    from safetensors import SafetensorError
    from safetensors.torch import load

    d = Path(directory) if directory is not None else default_policy_dir()
    wp, sp = policy_files(d, stem)
    sidecar, weights = read_signed_files(wp, sp, PolicySidecar, FORMAT, "policy")
    try:
        tensors = load(weights)
    except (SafetensorError, ValueError, RuntimeError) as err:
        raise ModelFileError(f"{wp}: corrupt safetensors file ({err})") from None
    net = build_network(sidecar.architecture)
    try:
        net.load_state_dict(tensors, strict=True)
    except RuntimeError as err:
        raise ModelFileError(f"{wp}: weights do not fit the sidecar's architecture ({str(err).splitlines()[0]})") from None
    return Policy(net, sidecar)


@lru_cache(maxsize=8)
def cached_policy(directory: str | None, stem: str) -> Policy:
    """`load_policy` once per process (a navigator per mission reuses it; ``reset`` clears state)."""
    return load_policy(directory, stem)


# -- training --------------------------------------------------------------------------------
@dataclass
class RLResult:
    directory: Path
    stem: str
    seconds: float
    timesteps: int
    sha256: dict[str, str]


def _env_factory(scenario: str, env_cfg: EnvConfig, missions: RandomMissions):
    def thunk():
        import warnings

        import torch

        from geomagnav.env.mapfree import MapFreeEnv

        torch.set_num_threads(1)
        warnings.simplefilter("ignore")
        return MapFreeEnv(scenario, env_cfg, missions)
    return thunk


def _progress_callback(total: int, enabled: bool, checkpoint_every: int, ckpt_dir: Path, save_buffer: bool):
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        def _on_training_start(self):
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, initial=self.model.num_timesteps, unit="step", disable=not enabled,
                            desc="train-rl")
            self.last_ckpt = self.model.num_timesteps

        def _on_step(self):
            self.bar.n = self.model.num_timesteps
            self.bar.refresh() if self.n_calls % 200 == 0 else None
            if self.model.num_timesteps - self.last_ckpt >= checkpoint_every:
                self.last_ckpt = self.model.num_timesteps
                _checkpoint(self.model, ckpt_dir, save_buffer)
            return True

        def _on_training_end(self):
            self.bar.n = self.model.num_timesteps
            self.bar.close()

    return Progress()


def _checkpoint(model, ckpt_dir: Path, save_buffer: bool) -> None:
    ckpt_dir.mkdir(parents=True, exist_ok=True)
    model.save(ckpt_dir / "model.zip")
    if save_buffer:
        model.save_replay_buffer(ckpt_dir / "replay_buffer.pkl")
    (ckpt_dir / "state.json").write_text(json.dumps({"num_timesteps": int(model.num_timesteps)}) + "\n")


def train_rl(cfg: RLTrainingConfig, out: str | Path, progress: bool = True, resume: bool = False,
             stem: str | None = None) -> RLResult:
    """Train ``cfg.algo`` and write the policy files into ``out`` (see the module docstring)."""
    if cfg.algo == "distilled":
        return train_distilled(cfg, out, progress, resume, stem)
    import torch
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = stem or cfg.algo
    ckpt_dir = out / "checkpoints"
    env_cfg = cfg.env_config()
    set_random_seed(cfg.seed)
    fns = [_env_factory(cfg.scenario, env_cfg, cfg.missions) for _ in range(cfg.n_envs)]
    venv = SubprocVecEnv(fns, start_method="fork") if cfg.n_envs > 1 else DummyVecEnv(fns)
    venv.seed(cfg.seed)
    t0 = time.perf_counter()
    try:
        model = None
        if resume and (ckpt_dir / "model.zip").exists():
            model = _load_checkpoint(cfg, venv, ckpt_dir)
        if model is None:
            model = _new_model(cfg, venv, env_cfg)
        remaining = cfg.timesteps - model.num_timesteps
        cb = _progress_callback(cfg.timesteps, progress, cfg.checkpoint_every, ckpt_dir, cfg.algo == "td3-gradient")
        model.set_logger(Logger(None, []))  # no output: SB3's default logger makes a folder in the temp dir
        if remaining > 0:
            model.learn(remaining, callback=cb, reset_num_timesteps=not resume or model.num_timesteps == 0)
    finally:
        venv.close()
    seconds = time.perf_counter() - t0
    tensors, arch = export_state(model, cfg.algo)
    save_policy(out, stem, tensors, arch, cfg.algo, env_cfg, cfg.recorded(),
                {"timesteps": int(model.num_timesteps)})
    (out / f"{stem}-training.json").write_text(json.dumps(
        {"seconds": round(seconds, 1), "timesteps": int(model.num_timesteps), "n_envs": cfg.n_envs,
         "resumed": bool(resume)}, indent=2) + "\n")
    sha = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in policy_files(out, stem)}
    return RLResult(out, stem, seconds, int(model.num_timesteps), sha)


def _new_model(cfg: RLTrainingConfig, venv, env_cfg: EnvConfig):
    import torch

    if cfg.algo == "td3-gradient":
        from stable_baselines3 import TD3
        from stable_baselines3.common.noise import NormalActionNoise

        t = cfg.td3
        return TD3("MlpPolicy", venv, learning_rate=t.learning_rate, buffer_size=t.buffer_size,
                   learning_starts=t.learning_starts, batch_size=t.batch_size, tau=t.tau, gamma=env_cfg.gamma,
                   train_freq=t.train_freq, gradient_steps=t.gradient_steps, policy_delay=t.policy_delay,
                   target_policy_noise=t.target_policy_noise, target_noise_clip=t.target_noise_clip,
                   action_noise=NormalActionNoise(np.zeros(1), np.full(1, t.action_noise_sigma)),
                   policy_kwargs={"net_arch": list(t.net_arch)}, seed=cfg.seed, device="cpu", verbose=0)
    from sb3_contrib import RecurrentPPO

    p = cfg.ppo
    return RecurrentPPO("MlpLstmPolicy", venv, learning_rate=p.learning_rate, n_steps=p.n_steps,
                        batch_size=p.batch_size, n_epochs=p.n_epochs, gamma=env_cfg.gamma, gae_lambda=p.gae_lambda,
                        clip_range=p.clip_range, ent_coef=p.ent_coef,
                        policy_kwargs={"lstm_hidden_size": p.lstm_hidden, "net_arch": {"pi": list(p.net_arch),
                                                                                       "vf": list(p.net_arch)},
                                       "log_std_init": p.log_std_init, "activation_fn": torch.nn.Tanh},
                        seed=cfg.seed, device="cpu", verbose=0)


def _load_checkpoint(cfg: RLTrainingConfig, venv, ckpt_dir: Path):
    """SB3's own checkpoint of this training command (SB3 unpickles it; never a navigator's file)."""
    if cfg.algo == "td3-gradient":
        from stable_baselines3 import TD3

        model = TD3.load(ckpt_dir / "model.zip", env=venv, device="cpu")
        if (ckpt_dir / "replay_buffer.pkl").exists():
            model.load_replay_buffer(ckpt_dir / "replay_buffer.pkl")
        return model
    from sb3_contrib import RecurrentPPO

    return RecurrentPPO.load(ckpt_dir / "model.zip", env=venv, device="cpu")


# -- distillation ----------------------------------------------------------------------------
def _teacher_config(cfg: RLTrainingConfig, i: int) -> RLTrainingConfig:
    """The td3-gradient config of teacher ``i``: the distilled config's env and [td3], its own boxes
    and seed."""
    d = cfg.distill
    return cfg.model_copy(update={"algo": "td3-gradient", "seed": cfg.seed + i, "timesteps": d.teacher_timesteps,
                                  "env": cfg.env_config(),
                                  "missions": cfg.missions.model_copy(update={"boxes": d.teachers[i]})})


def _rollouts(env, act, label, seeds) -> tuple[list[np.ndarray], list[float], int]:
    """Fly ``act`` (features → action) for one episode per seed; the visited features, the
    teacher's ``label`` of each, and how many episodes reached."""
    xs, ys, reached = [], [], 0
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        done = False
        while not done:
            xs.append(obs)
            ys.append(label(obs))
            obs, _, terminated, truncated, _ = env.step(np.array([act(obs)], np.float32))
            done = terminated or truncated
        reached += int(env.mission_result().reached)
    return xs, ys, reached


def _fit_student(net, X: np.ndarray, Y: np.ndarray, d: DistillConfig, gen) -> float:
    """Adam on the mean squared action error; returns the last epoch's mean loss."""
    import torch

    opt = torch.optim.Adam(net.parameters(), lr=d.learning_rate)
    x, y = torch.as_tensor(X), torch.as_tensor(Y).reshape(-1, 1)
    loss_sum = 0.0
    for _ in range(d.epochs):
        perm = torch.randperm(len(x), generator=gen)
        loss_sum = 0.0
        for i in range(0, len(x), d.batch_size):
            idx = perm[i : i + d.batch_size]
            opt.zero_grad()
            loss = torch.mean((net(x[idx])[0] - y[idx]) ** 2)
            loss.backward()
            opt.step()
            loss_sum += loss.item() * len(idx)
    return loss_sum / len(x)


def train_distilled(cfg: RLTrainingConfig, out: str | Path, progress: bool = True, resume: bool = False,
                    stem: str | None = None) -> RLResult:
    """Train the teachers (``OUT/teachers/teacher-N``, each a td3-gradient run, resumable), then
    distil them into one student (see the module docstring) and write it as ``<stem>.*``."""
    import torch
    from tqdm.auto import tqdm

    from geomagnav.env.mapfree import MapFreeEnv

    torch.set_num_threads(1)
    out = Path(out)
    stem = stem or cfg.algo
    d, env_cfg = cfg.distill, cfg.env_config()
    t0 = time.perf_counter()
    teacher_cfgs = [_teacher_config(cfg, i) for i in range(len(d.teachers))]
    teachers, teacher_sha = [], {}
    for i, tcfg in enumerate(teacher_cfgs):
        tdir = out / "teachers" / f"teacher-{i}"
        if not (resume and all(p.exists() for p in policy_files(tdir, "td3-gradient"))):
            train_rl(tcfg, tdir, progress, resume)
        teachers.append(load_policy(tdir, "td3-gradient"))
        teacher_sha[f"teacher-{i}"] = teachers[-1].sidecar.sha256
    envs = [MapFreeEnv(cfg.scenario, env_cfg, tcfg.missions) for tcfg in teacher_cfgs]
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    arch = Architecture(kind="mlp-tanh", n_obs=envs[0].encoder.size, hidden=list(cfg.td3.net_arch), activation="relu")
    student = build_network(arch)
    seeds = np.random.default_rng(np.random.SeedSequence([cfg.seed, 0xD157])).integers(
        0, 2**31 - 1, (d.rounds + 1, len(teachers), d.episodes))
    X: list[np.ndarray] = []
    Y: list[float] = []
    history = []

    def student_action(obs):
        with torch.no_grad():
            return float(student(torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1))[0])

    for r in tqdm(range(d.rounds + 1), desc="distil", disable=not progress):
        reached = []
        for i, (teacher, env) in enumerate(zip(teachers, envs)):
            teacher.reset()
            xs, ys, n = _rollouts(env, teacher if r == 0 else student_action, teacher, seeds[r, i])
            X += xs
            Y += ys
            reached.append(n)
        loss = _fit_student(student, np.asarray(X, np.float32), np.asarray(Y, np.float32), d, gen)
        history.append({"round": r, "flown_by": "teachers" if r == 0 else "student", "reached": reached,
                        "samples": len(X), "loss": round(loss, 6)})
    seconds = time.perf_counter() - t0
    tensors = {k: v.detach().contiguous() for k, v in student.state_dict().items()}
    save_policy(out, stem, tensors, arch, cfg.algo, env_cfg, cfg.recorded(),
                {"teachers": teacher_sha, "rounds": history})
    (out / f"{stem}-training.json").write_text(json.dumps(
        {"seconds": round(seconds, 1), "timesteps": len(d.teachers) * d.teacher_timesteps, "samples": len(X),
         "resumed": bool(resume)}, indent=2) + "\n")
    sha = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in policy_files(out, stem)}
    return RLResult(out, stem, seconds, len(d.teachers) * d.teacher_timesteps, sha)
