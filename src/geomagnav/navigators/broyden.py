"""Quasi-Newton navigation: a Broyden-updated Jacobian with a course gate (beyond the paper).

J (signature vs dead-reckoned position) starts from the two probe moves and is then corrected by
the relaxed Broyden rank-one update after every move, J += η·(ΔS - J·Δp)·Δpᵀ/|Δp|², η = 0.25
(a memory of ~4 moves, which averages the local structure of an anomaly; η = 1 is the plain
secant update). The Newton step of eq 7,
Δ = -J⁺(S_k - S_d) (weighted by 1/|S_0 - S_d| when S has more than two elements), gives θ'. The
commanded course is a circular exponential smoothing of θ'; a θ' more than ``gate_deg`` away from
the smoothed course is not followed (the vehicle holds course) unless such jumps persist for
``max_hold`` consecutive steps, when the course is reset to θ'. This is what carries the vehicle
straight through a local anomaly, where the measured gradients are meaningless.

Safeguard (the usual quasi-Newton restart): when the measured objective F (eq 8-9) has risen for
``restart_after`` consecutive moves, J is not a descent model any more (e.g. a probe swamped by
noise left it wrong across the course, which rank-one updates along the course never correct), so
the navigator re-probes (θ1 = 0, θ2 = 90) and restarts the course.
"""

from __future__ import annotations

import math

from pydantic import Field, field_validator

from geomagnav.navigators.base import Navigator, NavigatorParams
from geomagnav.navigators.gradient import GradientHeadingEstimator
from geomagnav.core.angles import wrap180
from geomagnav.sim.objective import ELEMENT_NAMES, Objective, element_vector
from geomagnav.sim.observation import Command, Destination, Observation

__all__ = ["BroydenParams", "Broyden", "CourseGate"]


class BroydenParams(NavigatorParams):
    """``[methods.broyden]``."""

    components: tuple[str, ...] = Field(
        ("D", "I"), description="Elements of the signature S in the Newton step of eq 7; more "
                                "than two are solved by weighted least squares.")
    smoothing: float = Field(0.5, gt=0.0, le=1.0,
                             description="Weight of the new θ' in the smoothed course (1: no "
                                         "smoothing).")
    gate_deg: float = Field(30.0, gt=0.0, le=180.0,
                            description="A θ' more than this far from the course, deg, is not "
                                        "followed: the vehicle holds course.")
    max_hold: int = Field(20, ge=1, description="Consecutive gated steps after which the course "
                                                "is reset to θ'.")
    min_angle_deg: float = Field(20.0, gt=0.0, lt=90.0,
                                 description="Spread of two moves' directions, deg, needed for the "
                                             "first J (eq 6), as in gradient-2d.")
    keep_jacobian: bool = Field(False, description="Carry J into the next leg instead of "
                                                   "re-probing (θ1 = 0, θ2 = 90).")
    damping: float = Field(0.25, gt=0.0, le=1.0,
                           description="η of the relaxed Broyden update, a memory of about 1/η "
                                       "moves (1: the plain secant update).")
    quiet_damping: float | None = Field(
        None, gt=0.0, le=1.0, description="η of the update where the innovation is noise-like "
                                          "(not beyond 3 robust scales on one side two moves in a "
                                          "row); unset: always damping.")
    restart_after: int = Field(5, ge=1, description="Consecutive rises of the measured F after "
                                                    "which J is re-probed and the course restarts.")

    @field_validator("components")
    @classmethod
    def _elements(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        unknown = [c for c in v if c not in ELEMENT_NAMES]
        if unknown:
            raise ValueError(f"unknown element(s) {unknown}; known: {list(ELEMENT_NAMES)}")
        if len(set(v)) < 2 or len(set(v)) != len(v):
            raise ValueError(f"eq 7 needs two or more different elements, got {list(v)}")
        return v


class CourseGate:
    """Circular smoothing of a heading sequence with a jump gate (reusable)."""

    def __init__(self, smoothing: float, gate_deg: float, max_hold: int):
        self.smoothing, self.gate_deg, self.max_hold = smoothing, gate_deg, max_hold
        self.reset()

    def reset(self) -> None:
        self.course = math.nan
        self.held = 0

    def __call__(self, theta: float) -> float:
        """The course to steer given the new heading estimate ``theta`` (degrees)."""
        if not math.isfinite(self.course):
            self.course, self.held = theta, 0
            return self.course
        jump = wrap180(theta - self.course)
        if abs(jump) > self.gate_deg:
            self.held += 1
            if self.held < self.max_hold:
                return self.course
            self.course, self.held = theta, 0
            return self.course
        self.held = 0
        self.course = (self.course + self.smoothing * jump) % 360.0
        return self.course


class Broyden(Navigator):
    """Broyden quasi-Newton heading with course smoothing and gate."""

    name = "broyden"
    Params = BroydenParams

    def __init__(self, params=None, rng=None):
        super().__init__(params, rng)
        p = self.params
        self.estimator = GradientHeadingEstimator(
            p.components, 2, p.min_angle_deg, "broyden", keep_jacobian=p.keep_jacobian, damping=p.damping,
            quiet_damping=p.quiet_damping)
        self.gate = CourseGate(p.smoothing, p.gate_deg, p.max_hold)

    def reset(self, destination: Destination, first_observation: Observation) -> None:
        self.destination = destination
        self.objective = Objective.from_destination(destination)
        self.estimator.reset(destination)
        self.gate.reset()
        self.last_f = math.nan
        self.rises = 0

    def _restart_due(self, observation: Observation) -> bool:
        f = self.objective(element_vector(observation.measured, self.objective.components))
        if math.isfinite(f) and math.isfinite(self.last_f):
            self.rises = self.rises + 1 if f > self.last_f else 0
        if math.isfinite(f):
            self.last_f = f
        return self.rises >= self.params.restart_after and not self.estimator.probing

    def step(self, observation: Observation) -> Command:
        restart = self._restart_due(observation)
        if restart:
            self.estimator.reset(self.destination)
            self.gate.reset()
            self.rises = 0
        theta = self.estimator.update(observation)
        diag = {"theta_calc": theta, "held": 0.0, "restart": float(restart)}
        if self.estimator.probing:
            return Command(theta, diagnostics=diag)
        course = self.gate(theta)
        diag["held"] = float(self.gate.held)
        return Command(course, diagnostics=diag)
