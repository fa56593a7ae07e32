"""The map-free boundary: what a navigator is allowed to see.

A navigator receives, once per leg, a `Destination` (the leg's field signatures and tolerance)
and, at every step, an `Observation` (what the vehicle itself measures). Neither carries the
truth position, the field model or the projection.

Units: nT and degrees for field elements (``geomagnav.field.FieldElements``), metres for the
dead-reckoned UTM position, hours for time, degrees clockwise from grid north for headings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from geomagnav.field.elements import Element, FieldElements

__all__ = ["Observation", "Destination", "Command", "Element"]


@dataclass(frozen=True, slots=True)
class Observation:
    """One step's measurements, the only per-step input of a navigator.

    Attributes
    ----------
    k : int
        Iteration index within the leg (0 = the leg's first reading).
    time_h : float
        Hours since the start of the mission.
    measured : FieldElements
        Magnetometer reading (noise, bias, outliers included); components may be NaN (dropout).
    dr_north_m, dr_east_m : float
        Dead-reckoned UTM position (eq 4 with the commanded heading and speed), metres.
    last_heading_deg : float
        Heading commanded for the move that led here (NaN at the mission start).
    last_distance_m : float
        Distance commanded for that move (0 at the mission start), metres.
    """

    k: int
    time_h: float
    measured: FieldElements
    dr_north_m: float
    dr_east_m: float
    last_heading_deg: float
    last_distance_m: float


@dataclass(frozen=True, slots=True)
class Destination:
    """A leg's goal, given in field terms only.

    Attributes
    ----------
    signature : FieldElements
        M_d, the field signature of the destination (eq 8).
    start_signature : FieldElements
        M_0, the signature of the leg's planned origin, normalising eq 8.
    epsilon : float
        Termination threshold of eq 10.
    components : tuple of str
        The elements of M used by the objective, e.g. ``("Bx", "By", "Bz", "D", "I")``.
    measure : str
        ``"rms"`` or ``"mse"`` (see `geomagnav.sim.objective`).
    """

    signature: FieldElements
    start_signature: FieldElements
    epsilon: float
    components: tuple[str, ...]
    measure: str


@dataclass(frozen=True, slots=True)
class Command:
    """A navigator's decision for the next move.

    Attributes
    ----------
    heading_deg : float
        Commanded heading θ_k, degrees clockwise from north (eq 4).
    stop : bool
        True when the navigator gives up on the leg (the mission records ``navigator_stopped``).
    diagnostics : dict
        Optional scalar values recorded per step in the trajectory (e.g. the calculated θ').
    """

    heading_deg: float
    stop: bool = False
    diagnostics: dict[str, Any] = field(default_factory=dict)
