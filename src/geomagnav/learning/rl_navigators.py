"""The deep-RL navigators: `td3-gradient`, `ppo-lstm` and `distilled` (beyond the paper).

Each flies a policy trained by `geomagnav.learning.rl` (``geomagnav train-rl``) in
`geomagnav.env.MapFreeEnv`: per observation it builds the environment's map-free features
(`geomagnav.env.features.FeatureEncoder`, from the `Destination` and the `Observation` alone), asks
the policy network for its deterministic action and turns it into a heading with the policy's
`ActionMap`, as the environment does. The policy file is read without pickle (safetensors and a
strict JSON sidecar); ``policy`` None flies the one shipped with the package
(``learning/default_policies/<name>.*``). Neither SB3 nor Gymnasium is needed to fly one.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from geomagnav.learning.rl import cached_policy
from geomagnav.navigators.base import Navigator, NavigatorParams
from geomagnav.sim.observation import Command, Destination, Observation

__all__ = ["RLParams", "RLNavigator", "TD3Gradient", "PPOLSTM", "Distilled"]


class RLParams(NavigatorParams):
    """``[methods.td3-gradient]`` / ``[methods.ppo-lstm]`` / ``[methods.distilled]``: ``policy``, a directory holding
    ``<name>.safetensors`` and ``<name>.json`` (None: the shipped policy)."""

    policy: str | None = Field(None, description="Directory of the policy files <name>.safetensors and "
                               "<name>.json (from `geomagnav train-rl`; a path, relative to the scenario "
                               "file, or to the working directory for a shipped scenario given by name); "
                               "unset = the shipped policy.", json_schema_extra={"path": True})


class RLNavigator(Navigator):
    """Fly a trained policy file named after the navigator."""

    Params = RLParams
    stem: ClassVar[str] = ""

    def __init__(self, params=None, rng=None):
        super().__init__(params, rng)
        self.policy = cached_policy(self.params.policy, self.stem)
        self.encoder = self.policy.env.encoder()
        self.actions = self.policy.env.action_map()

    def reset(self, destination: Destination, first_observation: Observation) -> None:
        self.encoder.reset(destination)
        self.policy.reset()

    def step(self, observation: Observation) -> Command:
        x = self.encoder.encode(observation)
        a = self.policy(x)
        heading = self.actions.heading(a, observation, self.encoder)
        return Command(heading, diagnostics={"action": a, "theta_calc": self.encoder.guide_heading})


class TD3Gradient(RLNavigator):
    """TD3 guided by the gradient heading (Bai et al. 2024; `geomagnav.learning.rl`)."""

    name = "td3-gradient"
    stem = "td3-gradient"


class PPOLSTM(RLNavigator):
    """Recurrent PPO over the observed field (Sensors 25(12) 3699, 2025; `geomagnav.learning.rl`)."""

    name = "ppo-lstm"
    stem = "ppo-lstm"


class Distilled(RLNavigator):
    """One student distilled from regional td3-gradient teachers (Bai et al. 2025; `geomagnav.learning.rl`)."""

    name = "distilled"
    stem = "distilled"
