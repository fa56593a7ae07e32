"""The mission loop (Algorithm 1 over one or more legs) and its result.

Per leg: the vehicle measures the field at its truth position, the navigator turns each
`Observation` into a heading, the vehicle moves one iteration (eq 4 with the speed law of eq
36-38), until F(M_k) <= ε (eq 10) on the measured signature or the iteration limit.
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from geomagnav.core.errors import InputError
from geomagnav.field.elements import ELEMENT_NAMES, FieldElements
from geomagnav.geo.utm import UTMProjection
from geomagnav.core.angles import bearing_deg
from geomagnav.sim.metrics import deviation, heading_variance_deg2, path_length_km
from geomagnav.sim.objective import DEFAULT_COMPONENTS, Objective, element_vector
from geomagnav.sim.observation import Destination, Observation
from geomagnav.sim.sensors import ExecutionErrors, Magnetometer, OceanCurrent
from geomagnav.sim.vehicle import SpeedLaw, Vehicle, step_length_m

__all__ = [
    "END_REASONS",
    "MissionSpec",
    "MissionEngine",
    "LegResult",
    "MissionResult",
    "mission_generators",
    "run_mission",
]

HOURS_PER_YEAR = 8766.0  # 365.25 days
END_REASONS = ("reached", "max_iterations", "navigator_stopped", "invalid_command", "out_of_domain",
               "start_in_stop_set", "time_limit")
ARRIVAL_MOVES = 2  # `arrived`: the truth ends within this many cruise moves of the destination


class StopSetWarning(UserWarning):
    """A leg starts where its stopping rule (eq 10) already holds: it ends before any move."""
GENERATOR_NAMES = ("magnetometer", "execution", "current", "navigator")


def mission_generators(seed: int) -> dict[str, np.random.Generator]:
    """One independent Generator per random source, spawned from ``SeedSequence(seed)``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(len(GENERATOR_NAMES))
    return {name: np.random.default_rng(s) for name, s in zip(GENERATOR_NAMES, children)}


@dataclass(frozen=True)
class MissionSpec:
    """Everything a mission needs, in simulation terms (built from a scenario file).

    Attributes
    ----------
    field : callable
        (lat, lon, alt_m, year) -> FieldElements, the truth field (model + anomalies).
    projection : UTMProjection
        The mission's fixed UTM zone.
    start : (lat, lon)
        Start position, degrees.
    waypoints : sequence of (lat, lon)
        The destinations, visited in order.
    epoch : float
        Decimal year at the mission start.
    depth_m : float
        Depth, metres (the field is evaluated at alt = -depth).
    epsilon : sequence of float
        ε of eq 10 per leg.
    max_iterations : int
        Iteration limit per leg.
    components, measure
        The objective (eq 8-9): elements of M and ``"rms"``/``"mse"``.
    step_minutes : float
        Duration of one iteration.
    speed_law, magnetometer, execution, current
        Vehicle and sensor models (copied per run, so a spec can be reused).
    """

    field: Callable[..., FieldElements]
    projection: UTMProjection
    start: tuple[float, float]
    waypoints: tuple[tuple[float, float], ...]
    epoch: float = 2021.0
    depth_m: float = 0.0
    epsilon: tuple[float, ...] = (0.02,)
    max_iterations: int = 300
    components: tuple[str, ...] = DEFAULT_COMPONENTS
    measure: str = "rms"
    step_minutes: float = 6.0
    speed_law: SpeedLaw = field(default_factory=SpeedLaw)
    magnetometer: Magnetometer = field(default_factory=Magnetometer)
    execution: ExecutionErrors = field(default_factory=ExecutionErrors)
    current: OceanCurrent = field(default_factory=OceanCurrent)

    def __post_init__(self):
        if not self.waypoints:
            raise InputError("a mission needs at least one waypoint")
        if len(self.epsilon) != len(self.waypoints):
            raise InputError(f"need one ε per leg: {len(self.epsilon)} for {len(self.waypoints)} legs")
        if any(not (math.isfinite(e) and 0 < e < 1) for e in self.epsilon):
            raise InputError(f"ε must lie in (0, 1) (F is 1 at a leg's start), got {list(self.epsilon)}")
        if int(self.max_iterations) < 1:
            raise InputError(f"max_iterations must be >= 1, got {self.max_iterations!r}")
        if not self.step_minutes > 0:
            raise InputError(f"step_minutes must be > 0, got {self.step_minutes!r}")

    def signature(self, lat: float, lon: float) -> FieldElements:
        """Noise-free field signature of a planned point at the mission's epoch and depth."""
        return self.field(lat, lon, -self.depth_m, self.epoch)

    def leg_objective(self, origin, destination) -> Objective:
        """F of eq 8-9 for a leg from ``origin`` to ``destination`` ((lat, lon)): their signatures,
        the mission's components and measure (`InputError` where a component does not change)."""
        return Objective(self.signature(*destination), self.signature(*origin), self.components, self.measure)

    @property
    def cruise_move_km(self) -> float:
        """One move at cruise speed (the speed law's v0), km."""
        return step_length_m(self.speed_law.v0_kn, self.step_minutes) / 1000.0


def _latlon(point: tuple[float, float]) -> dict[str, float]:
    return {"lat": point[0], "lon": point[1]}


def _metrics(result) -> dict[str, Any]:
    """The metrics a leg and a mission share (eq 39-40, distance, miss, steps, arrival)."""
    return {name: getattr(result, name) for name in
            ("reached", "arrived", "end_reason", "steps", "distance_km", "deviation", "heading_variance",
             "miss_km", "straight_km", "fallback_steps", "contradicted_steps")} | {"arrival": _latlon(result.arrival)}


@dataclass(frozen=True)
class LegResult:
    """Outcome of one leg (metrics of eq 39-40).

    ``reached`` is the map-free verdict (F <= ε of eq 10 held, measured); ``arrived`` the truth's:
    ``miss_km``, the UTM distance from the truth position at the leg's last reading to its
    destination, is at most the mission's ``arrival_radius_km`` (`ARRIVAL_MOVES` cruise moves).
    ``end_reason`` is one of `END_REASONS`; ``straight_km`` the UTM length of the planned
    leg, ``fallback_steps`` the sum of the navigator's per-move ``fallback`` diagnostic (1 on
    each move it steered without its network, whose inputs left the training range; 0 when it
    never reports one), and ``contradicted_steps`` that of its ``contradicts`` diagnostic (1 on
    each move where its network headed against its own destination estimate and its classical
    heading steered).
    """

    index: int
    origin: tuple[float, float]
    destination: tuple[float, float]
    reached: bool
    end_reason: str
    steps: int
    distance_km: float
    deviation: float
    heading_variance: float
    arrival: tuple[float, float]
    final_objective: float
    miss_km: float = math.nan
    straight_km: float = math.nan
    fallback_steps: int = 0
    contradicted_steps: int = 0
    arrived: bool = False

    def summary(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {"leg": self.index, "origin": _latlon(self.origin),
                "destination": _latlon(self.destination), **_metrics(self),
                "final_objective": self.final_objective}


@dataclass(frozen=True)
class MissionResult:
    """A mission's legs and its per-reading trajectory.

    ``trajectory`` maps column names to equal-length arrays, one row per reading (the last
    reading of a leg is repeated as the first of the next, with the next leg's objective).
    Columns: leg, k, time_h, truth_north, truth_east, dr_north, dr_east, lat, lon (truth),
    the measured elements Bx, By, Bz, F, H, I, D, the noise-free field at the truth position
    ``true_<element>``, the objective ``objective`` (F of eq 9/rms) and
    ``F_<component>`` (eq 8), then the move taken from that reading: heading_cmd, heading_exec,
    bearing_true, speed_kn, distance_m (truth), and ``diag_<name>`` navigator diagnostics (NaN
    where absent or on a leg's last reading).

    ``miss_km`` is the UTM distance from the truth position at the last reading to the mission's
    final destination (the last leg's ``miss_km`` unless the mission broke off); the mission
    ``arrived`` when every leg did and ``miss_km`` is within ``arrival_radius_km``; ``straight_km``
    the UTM length of every planned leg's straight line, flown or not; ``end_reason`` the first
    unreached leg's (`END_REASONS`), or ``"reached"``.
    """

    legs: tuple[LegResult, ...]
    trajectory: dict[str, np.ndarray]
    components: tuple[str, ...]
    map_free: bool
    miss_km: float = math.nan
    straight_km: float = math.nan
    arrival_radius_km: float = math.nan

    @property
    def reached(self) -> bool:
        return all(leg.reached for leg in self.legs)

    @property
    def arrived(self) -> bool:
        return all(leg.arrived for leg in self.legs) and self.miss_km <= self.arrival_radius_km

    @property
    def end_reason(self) -> str:
        return next((leg.end_reason for leg in self.legs if not leg.reached), "reached")

    @property
    def steps(self) -> int:
        return sum(leg.steps for leg in self.legs)

    @property
    def distance_km(self) -> float:
        return sum(leg.distance_km for leg in self.legs)

    @property
    def deviation(self) -> float:
        """The worst leg's deviation (eq 40)."""
        return max(leg.deviation for leg in self.legs)

    @property
    def heading_variance(self) -> float:
        """Eq 39 (our reading) over every move of the mission, deg²."""
        t = self.trajectory
        moved = np.isfinite(t["heading_exec"])
        return heading_variance_deg2(t["heading_exec"][moved], t["bearing_true"][moved])

    @property
    def fallback_steps(self) -> int:
        return sum(leg.fallback_steps for leg in self.legs)

    @property
    def contradicted_steps(self) -> int:
        return sum(leg.contradicted_steps for leg in self.legs)

    @property
    def arrival(self) -> tuple[float, float]:
        return self.legs[-1].arrival

    def summary(self) -> dict[str, Any]:
        """JSON-ready mission metrics with a ``legs`` list."""
        return {**_metrics(self), "arrival_radius_km": self.arrival_radius_km, "map_free": self.map_free,
                "legs": [leg.summary() for leg in self.legs]}


class _Recorder:
    """Accumulates per-reading rows as Python lists (cheap appends), arrays at the end."""

    MOVE = ("heading_cmd", "heading_exec", "bearing_true", "speed_kn", "distance_m")

    def __init__(self, components: tuple[str, ...]):
        self.base = (
            "leg", "k", "time_h", "truth_north", "truth_east", "dr_north", "dr_east", "lat", "lon",
            *ELEMENT_NAMES, *(f"true_{c}" for c in ELEMENT_NAMES), "objective",
            *(f"F_{c}" for c in components),
        )
        self.cols: dict[str, list] = {name: [] for name in (*self.base, *self.MOVE)}
        self.diag: dict[str, list] = {}
        self.rows = 0

    def reading(self, values: Sequence[float]) -> None:
        for name, v in zip(self.base, values):
            self.cols[name].append(v)
        for name in self.MOVE:
            self.cols[name].append(math.nan)
        self.rows += 1

    def move(self, values: Sequence[float], diagnostics: dict[str, Any]) -> None:
        i = self.rows - 1
        for name, v in zip(self.MOVE, values):
            self.cols[name][i] = v
        for key, v in diagnostics.items():
            col = self.diag.setdefault(f"diag_{key}", [])
            col.extend([math.nan] * (i - len(col)))
            col.append(float(v))

    def arrays(self) -> dict[str, np.ndarray]:
        out = {name: np.asarray(v, dtype=float) for name, v in self.cols.items()}
        out["leg"] = out["leg"].astype(int)
        out["k"] = out["k"].astype(int)
        for name, col in self.diag.items():
            col.extend([math.nan] * (self.rows - len(col)))
            out[name] = np.asarray(col, dtype=float)
        return out


class MissionEngine:
    """The mission loop of `run_mission` one reading and one move at a time (a stepping engine).

    `run_mission` is this loop closed over a navigator; `geomagnav.env` drives it from a
    Gymnasium ``step``. The order of every random draw is the closed loop's, so a mission stepped
    here with a navigator's headings is bitwise the `run_mission` of that navigator.

    Per leg: ``start_leg()`` gives the leg's `Destination` and first `Observation` (None when every
    leg is flown); ``observe()`` records the current reading and returns the leg's end reason when
    it ends there (``"reached"``, eq 10; ``"start_in_stop_set"`` when that holds before any move;
    or ``"max_iterations"``), else None; ``act(command)``
    executes one `Command` and senses the next reading (returns ``"navigator_stopped"``,
    ``"invalid_command"`` or ``"out_of_domain"`` when the leg ends on the command, else None);
    ``end_leg(reason)`` closes the leg; ``result()`` is the `MissionResult`. The engine holds the
    truth (``vehicle``); what it hands out (``destination``, ``observation``, ``objective_value``)
    is map-free.
    """

    def __init__(self, spec: MissionSpec, seed: int = 0, generators=None, map_free: bool = True):
        rngs = generators if generators is not None else mission_generators(seed)
        self.spec = spec
        self.map_free = map_free
        proj = self.proj = spec.projection
        self.speed_law = copy.copy(spec.speed_law)
        current = copy.copy(spec.current)
        current.reset()
        self.mag, self.dt_h = spec.magnetometer, spec.step_minutes / 60.0
        self.zone_radius = self.speed_law.zone_radius_m()
        self.rng_mag, self.rng_exec, self.rng_cur = rngs["magnetometer"], rngs["execution"], rngs["current"]

        start_e, start_n = proj.forward(*spec.start)
        self.vehicle = Vehicle(start_n, start_e, spec.execution, current)
        self.plan = [spec.start, *spec.waypoints]
        self.plan_ne = [(start_n, start_e)] + [tuple(reversed(proj.forward(*wp))) for wp in spec.waypoints]
        self.signatures = [spec.signature(*p) for p in self.plan]
        self.leg_dest = {"north": 0.0, "east": 0.0}
        self.rec = _Recorder(tuple(spec.components))
        self.radius_km = ARRIVAL_MOVES * spec.cruise_move_km
        self.time_h, self.last_heading, self.last_dist = 0.0, math.nan, 0.0
        self.legs: list[LegResult] = []
        self.finished = False
        self.leg_index = -1
        self.lat, self.lon, self.true, self.measured = self._sense()

    def attach(self, navigator) -> None:
        """Hand a navigator with ``map_free = False`` (the oracle) its truth callback."""
        self.map_free = getattr(navigator, "map_free", True)
        if not self.map_free:
            v, d = self.vehicle, self.leg_dest
            navigator.attach_truth(lambda: (v.truth_north, v.truth_east, d["north"], d["east"]))

    def _sense(self):
        v, spec = self.vehicle, self.spec
        lat, lon = self.proj.inverse(v.truth_east, v.truth_north)
        true = spec.field(lat, lon, -spec.depth_m, spec.epoch + self.time_h / HOURS_PER_YEAR)
        return lat, lon, true, self.mag.measure(true, lat, lon, self.rng_mag)

    def start_leg(self) -> tuple[Destination, Observation] | None:
        """Begin the next leg: its (destination, first observation), or None when all are flown."""
        if self.finished or len(self.legs) >= len(self.spec.waypoints):
            self.finished = True
            return None
        spec, j = self.spec, len(self.legs)
        self.leg_index = j
        self.eps = float(spec.epsilon[j])
        self.dest = spec.waypoints[j]
        self.objective = Objective(self.signatures[j + 1], self.signatures[j], spec.components, spec.measure)
        self.destination = Destination(
            self.signatures[j + 1], self.signatures[j], self.eps, tuple(spec.components), spec.measure
        )
        self.dest_n, self.dest_e = self.plan_ne[j + 1]
        self.leg_dest["north"], self.leg_dest["east"] = self.dest_n, self.dest_e
        self.speed_law.reset()
        self.first_row = self.rec.rows
        self.k = 0
        v = self.vehicle
        self.observation = Observation(0, self.time_h, self.measured, v.dr_north, v.dr_east,
                                       self.last_heading, self.last_dist)
        return self.destination, self.observation

    def observe(self) -> str | None:
        """Record the current reading; its end reason if the leg ends here (eq 10 or the limit)."""
        objective, measured, true, v = self.objective, self.measured, self.true, self.vehicle
        f_i = objective.components_error(element_vector(measured, objective.components))
        f = self.objective_value = objective.aggregate(f_i)
        self.rec.reading(
            (self.leg_index, self.k, self.time_h, v.truth_north, v.truth_east, v.dr_north,
             v.dr_east, self.lat, self.lon, measured.Bx, measured.By, measured.Bz, measured.F,
             measured.H, measured.I, measured.D, true.Bx, true.By, true.Bz, true.F, true.H,
             true.I, true.D, f, *f_i)
        )
        if f <= self.eps:  # eq 10
            return "reached" if self.k > 0 else "start_in_stop_set"
        if self.k >= self.spec.max_iterations:
            return "max_iterations"
        return None

    def act(self, cmd) -> str | None:
        """Execute ``cmd`` (a `Command`) and sense the next reading; the end reason if the leg ends."""
        if cmd.stop:
            return "navigator_stopped"
        heading = float(cmd.heading_deg)
        if not math.isfinite(heading):
            return "invalid_command"
        heading %= 360.0
        v, spec, proj = self.vehicle, self.spec, self.proj
        dest_n, dest_e = self.dest_n, self.dest_e
        near = math.hypot(v.dr_north - dest_n, v.dr_east - dest_e) <= self.zone_radius
        if self.speed_law.needs_position and near:
            dr_lat, dr_lon = proj.inverse(v.dr_east, v.dr_north)
        else:
            dr_lat = dr_lon = math.nan  # far away: surely outside the box of eq 36
        speed = self.speed_law.speed_kn(dr_lat, dr_lon, self.dest[0], self.dest[1], self.objective_value)
        dist = step_length_m(speed, spec.step_minutes)
        bearing = bearing_deg(dest_n - v.truth_north, dest_e - v.truth_east)
        executed, moved = v.move(heading, dist, self.dt_h, self.rng_exec, self.rng_cur)
        self.rec.move((heading, executed, bearing, speed, moved), cmd.diagnostics)
        self.time_h += self.dt_h
        self.last_heading, self.last_dist = heading, dist
        self.k += 1
        try:
            self.lat, self.lon, self.true, self.measured = self._sense()
        except InputError:
            return "out_of_domain"
        self.observation = Observation(self.k, self.time_h, self.measured, v.dr_north, v.dr_east,
                                       heading, dist)
        return None

    def end_leg(self, reason: str) -> LegResult:
        """Close the current leg with ``reason`` (one of `END_REASONS`)."""
        final_f = math.nan if reason == "out_of_domain" else self.objective_value
        if reason == "start_in_stop_set":
            warnings.warn(f"leg {self.leg_index + 1} starts inside its stopping set (F = {final_f:.4g} <= ε = "
                          f"{self.eps:g}): it ends before any move; ε is too large for this leg",
                          StopSetWarning, stacklevel=3)
        leg = _leg_result(self.leg_index, self.plan, self.plan_ne, self.rec, self.first_row, reason,
                          self.k, final_f, self.radius_km)
        self.legs.append(leg)
        if reason in ("out_of_domain", "time_limit") or len(self.legs) >= len(self.spec.waypoints):
            self.finished = True
        return leg

    def result(self) -> MissionResult:
        """The `MissionResult` of the legs flown so far."""
        rec, plan_ne = self.rec, self.plan_ne
        last = rec.rows - 1
        miss_km = math.hypot(rec.cols["truth_north"][last] - plan_ne[-1][0],
                             rec.cols["truth_east"][last] - plan_ne[-1][1]) / 1000.0
        return MissionResult(tuple(self.legs), rec.arrays(), tuple(self.spec.components),
                             self.map_free, miss_km,
                             sum(math.dist(a, b) for a, b in zip(plan_ne, plan_ne[1:])) / 1000.0, self.radius_km)


def run_mission(spec: MissionSpec, navigator, seed: int = 0, generators=None, *,
                on_move: Callable[[], None] | None = None, deadline: float | None = None) -> MissionResult:
    """Run ``navigator`` through every leg of ``spec``; all randomness from ``seed``.

    Parameters
    ----------
    spec : MissionSpec
    navigator : geomagnav.navigators.Navigator
        Receives only `Destination` and `Observation` objects; a navigator with
        ``map_free = False`` (the oracle) is also handed a truth callback via ``attach_truth``.
    seed : int
        Seeds the magnetometer, execution and current generators (`mission_generators`); the
        navigator's own generator is ``mission_generators(seed)["navigator"]``, given to it by the
        caller when it was built.
    generators : dict, optional
        Pre-spawned generators (as returned by `mission_generators`); overrides ``seed``.
    on_move : callable, optional
        Called after every move (a progress bar's update).
    deadline : float, optional
        A `time.monotonic` instant after which the current leg ends with ``"time_limit"`` and
        the mission stops (a wall-clock guard: such a run is not reproducible).
    """
    engine = MissionEngine(spec, seed, generators)
    engine.attach(navigator)
    while (leg := engine.start_leg()) is not None:
        navigator.reset(*leg)
        reason = engine.observe()
        while reason is None:
            if deadline is not None and time.monotonic() > deadline:
                reason = "time_limit"
                break
            reason = engine.act(navigator.step(engine.observation))
            if on_move is not None:
                on_move()
            if reason is None:
                reason = engine.observe()
        engine.end_leg(reason)
    return engine.result()


def _count(flags) -> int:
    """The number of moves whose 0/1 diagnostic ``flags`` reads 1 (NaN: not reported)."""
    return int(round(math.fsum(v for v in flags if math.isfinite(v))))


def _leg_result(j, plan, plan_ne, rec, first_row, reason, steps, final_f, radius_km) -> LegResult:
    c = rec.cols
    sl = slice(first_row, rec.rows)
    north, east = c["truth_north"][sl], c["truth_east"][sl]
    (o_n, o_e), (d_n, d_e) = plan_ne[j], plan_ne[j + 1]
    executed, bearing = c["heading_exec"][sl], c["bearing_true"][sl]
    moved = [i for i, h in enumerate(executed) if math.isfinite(h)]
    return LegResult(
        index=j,
        origin=tuple(plan[j]),
        destination=tuple(plan[j + 1]),
        reached=reason == "reached",
        end_reason=reason,
        steps=steps,
        distance_km=path_length_km(north, east),
        deviation=float(deviation(d_n, d_e, north[-1], east[-1], o_n, o_e)),
        heading_variance=heading_variance_deg2([executed[i] for i in moved], [bearing[i] for i in moved]),
        arrival=(float(c["lat"][rec.rows - 1]), float(c["lon"][rec.rows - 1])),
        final_objective=float(final_f),
        miss_km=(miss := math.hypot(d_n - north[-1], d_e - east[-1]) / 1000.0),
        arrived=bool(miss <= radius_km),
        straight_km=math.hypot(d_n - o_n, d_e - o_e) / 1000.0,
        fallback_steps=_count(rec.diag.get("diag_fallback", [])[sl]),
        contradicted_steps=_count(rec.diag.get("diag_contradicts", [])[sl]),
    )
