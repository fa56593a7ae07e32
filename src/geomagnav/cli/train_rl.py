"""`geomagnav train-rl`: train a deep-RL navigator's policy with Stable-Baselines3 (the ``rl`` extra)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

__all__ = ["train_rl_command"]


def train_rl_command(
    out: Annotated[Path, typer.Option("--out", help="directory for the policy files (created)")],
    algo: Annotated[Optional[str], typer.Option("--algo", help="td3-gradient, ppo-lstm or distilled (default: the config's)")] = None,
    config: Annotated[Optional[Path], typer.Option("--config", help="training TOML (geomagnav.learning.rl.RLTrainingConfig)")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="continue from OUT/checkpoints")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="print a JSON summary")] = False,
) -> None:
    """Train a td3-gradient, ppo-lstm or distilled policy (seeded, resumable) and save it as safetensors + JSON."""
    import json

    from geomagnav.core.errors import ConfigError
    from geomagnav.core.optional import import_optional

    for name in ("gymnasium", "stable_baselines3", "sb3_contrib"):
        import_optional(name, "train-rl")
    from geomagnav.learning.rl import ALGOS, RLTrainingConfig, load_rl_config, train_rl

    if config is not None:
        cfg = load_rl_config(config)
        if algo is not None and algo != cfg.algo:
            raise ConfigError(f"--algo {algo} disagrees with {config}: algo = {cfg.algo!r}")
    elif algo is not None:
        if algo not in ALGOS:
            raise ConfigError(f"unknown --algo {algo!r}; choose one of {list(ALGOS)}")
        cfg = RLTrainingConfig(algo=algo)
    else:
        raise ConfigError("give --algo or --config")
    r = train_rl(cfg, out, progress=not json_out, resume=resume)
    summary = {"out": str(out), "algo": cfg.algo, "seconds": round(r.seconds, 1), "timesteps": r.timesteps,
               "sha256": r.sha256}
    if json_out:
        print(json.dumps(summary))
    else:
        print(f"{cfg.algo}: {r.timesteps} steps in {r.seconds:.0f} s -> {out}")
        for name, h in r.sha256.items():
            print(f"  {name}  sha256 {h}")
