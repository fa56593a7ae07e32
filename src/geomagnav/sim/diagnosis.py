"""Why a leg did not arrive, told from the truth: for the run's output, never for the navigator.

A navigator sees only its readings (`geomagnav.sim.observation`); these diagnoses read the truth
field of the `MissionSpec` after the run, to tell the user which limit of map-free navigation
the leg met. Field values in nT, distances in km, bearings in degrees clockwise from north.
"""

from __future__ import annotations

import math
import re

import numpy as np

from geomagnav.field import zone_warnings_silenced
from geomagnav.field.anomalies import ExternalDisturbance, sum_delta_xyz
from geomagnav.sim.mission import LegResult, MissionSpec

__all__ = ["REASONS", "StopResolutionWarning", "anomaly_nt", "departure_nt", "destination_drift", "horizontal_gradient",
           "stop_resolution", "stop_notes", "leg_diagnosis", "reason_of"]

GRADIENT_STEP_M = 500.0  # half-width of the central differences
ANOMALY_NT = 100.0  # a departure from the main field that the diagnosis names
STOP_CHANCE = 0.25  # a stop whose component's reading comes within tolerance less often is named
# The kinds of sentence `leg_diagnosis` says, each the text before its first colon
REASONS = ("anomaly at the start", "anomaly at the destination", "anomaly on the way", "storm", "weak gradient",
           "stop below the noise", "ambiguous signature", "no limit of the field")


def horizontal_gradient(spec: MissionSpec, lat: float, lon: float) -> tuple[np.ndarray, float]:
    """Singular values (nT/km, descending) of the truth field's horizontal gradient of (Bx, By,
    Bz) at (lat, lon), on the mission's UTM grid, and the bearing (0-180°) of its weakest
    direction: the horizontal direction in which the vector field changes least."""
    proj, h = spec.projection, GRADIENT_STEP_M
    e0, n0 = proj.forward(lat, lon)
    la, lo = proj.inverse(e0 + np.array([0.0, 0.0, h, -h]), n0 + np.array([h, -h, 0.0, 0.0]))  # N, S, E, W
    with zone_warnings_silenced():  # the run has warned of NOAA's zones once already
        f = spec.field(la, lo, -spec.depth_m, spec.epoch)
    B = np.array([f.Bx, f.By, f.Bz], dtype=float)  # (3, 4)
    J = np.column_stack([B[:, 0] - B[:, 1], B[:, 2] - B[:, 3]]) / (2.0 * h / 1000.0)
    _, s, vt = np.linalg.svd(J)
    weak_north, weak_east = vt[-1]
    return s, math.degrees(math.atan2(weak_east, weak_north)) % 180.0


def anomaly_nt(spec: MissionSpec, lat, lon, year, external: bool | None = None) -> np.ndarray:
    """|B - B_m| (nT): how far the truth field's (Bx, By, Bz) departs from its main-field model
    at the points (lat, lon), at the mission's depth, and decimal years ``year`` (anomalies and
    disturbances of eq 1); zeros for a truth field without any. ``external``: True counts only
    the storms (`ExternalDisturbance`), False only the others, None all."""
    return departure_nt(spec.field, lat, lon, -spec.depth_m, year, external)


def departure_nt(field, lat, lon, alt_m, year, external: bool | None = None) -> np.ndarray:
    """|B - B_m| (nT) of a `GeomagneticField` ``field`` at the points (lat, lon, alt_m in metres,
    decimal year): the norm of its anomalies' summed (dBx, dBy, dBz); zeros without any.
    ``external`` as in `anomaly_nt`."""
    lat, lon, alt_m, year = (np.array(v) for v in np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(v, dtype=float)) for v in (lat, lon, alt_m, year))))
    anomalies = [a for a in getattr(field, "anomalies", ())
                 if external is None or isinstance(a, ExternalDisturbance) == external]
    if not anomalies:
        return np.zeros(lat.shape)
    delta = sum_delta_xyz(anomalies, lat, lon, alt_m, year)
    return np.linalg.norm(np.array(delta, dtype=float).reshape(3, -1), axis=0).reshape(lat.shape)


def destination_drift(spec: MissionSpec, leg: LegResult, year: float) -> float:
    """F (eq 8-9) of the noise-free truth field at the leg's destination at decimal year
    ``year``, against the signature sought there (the field at the mission's epoch): above ε, the
    stop F <= ε (eq 10) cannot fire at the destination itself at that time (a storm)."""
    with zone_warnings_silenced():
        objective = spec.leg_objective(leg.origin, leg.destination)
        now = spec.field(*leg.destination, -spec.depth_m, year)
    return float(objective(now.vector(spec.components)))


def stop_resolution(spec: MissionSpec, origin, destination, epsilon: float) -> list[tuple[str, float, float, float]]:
    """(component, |M_0 - M_d|, tolerance, noise) of each objective component of a leg from
    ``origin`` to ``destination`` ((lat, lon)).

    The tolerance is how close to the destination's a reading of that component must be for
    F <= ε (eq 10) when every other component is exact: √n·ε·|M_0 - M_d| for the rms measure,
    √(n·ε)·|M_0 - M_d| for mse (n components). The noise is a reading's in that component: the
    magnetometer's σ per axis for Bx, By, Bz; its noisiest axis for F and H; that over H (D) and
    over F (I) in degrees. Where the tolerance is below the noise, only a reading whose noise
    happens to be small ends the leg.
    """
    with zone_warnings_silenced():  # the route's zone warning is the scenario's
        m0, md = spec.signature(*origin), spec.signature(*destination)
    n = len(spec.components)
    k = math.sqrt(n) * epsilon if spec.measure == "rms" else math.sqrt(n * epsilon)
    sx, sy, sz = spec.magnetometer.noise
    worst = max(sx, sy, sz)
    noise = {"Bx": sx, "By": sy, "Bz": sz, "F": worst, "H": worst,
             "D": math.degrees(worst / float(md.H)), "I": math.degrees(worst / float(md.F))}
    out = []
    for c in spec.components:
        d = float(getattr(m0, c)) - float(getattr(md, c))
        if c in ("D", "I"):
            d = (d + 180.0) % 360.0 - 180.0
        out.append((c, abs(d), k * abs(d), noise[c]))
    return out


def _hard_stop(spec: MissionSpec, origin, destination, epsilon: float):
    """The component of `stop_resolution` that a reading's noise keeps out of its tolerance most
    often, with the chance erf(tol / (σ√2)) that one reading at the destination comes within it,
    if that chance is below `STOP_CHANCE`; else None."""
    rows = [(c, d, tol, sigma, math.erf(tol / (sigma * math.sqrt(2.0))) if sigma > 0 else 1.0)
            for c, d, tol, sigma in stop_resolution(spec, origin, destination, epsilon)]
    worst = min(rows, key=lambda r: r[4])
    return worst if worst[4] < STOP_CHANCE else None


def _stop_sentence(row) -> str:
    c, d, tol, sigma, chance = row
    unit = "°" if c in ("D", "I") else " nT"
    return (f"{c} changes only {d:.3g}{unit} along the leg, so F <= ε (eq 10) needs it within {tol:.2g}{unit} of "
            f"the destination's, against a reading's {sigma:.2g}{unit} noise: {100 * chance:.0f} % of readings at "
            "the destination come that close")


class StopResolutionWarning(UserWarning):
    """A leg whose stop F <= ε needs, in some objective component, a reading so close to the
    destination's that its noise rarely allows it (`stop_notes`)."""


def stop_notes(spec: MissionSpec) -> list[str]:
    """One sentence per leg where, in some objective component, fewer than `STOP_CHANCE` of the
    readings at the destination come within the stop's tolerance (`stop_resolution`): the worst
    component, and the fix (drop it from ``[objective] components``, or raise ε)."""
    notes, origin = [], spec.start
    for i, (dest, eps) in enumerate(zip(spec.waypoints, spec.epsilon)):
        row = _hard_stop(spec, origin, dest, eps)
        if row is not None:
            notes.append(f"leg {i}: {_stop_sentence(row)}, so the leg may not stop (drop {row[0]} from "
                         "[objective] components, or raise mission.epsilon)")
        origin = dest
    return notes


def leg_diagnosis(spec: MissionSpec, leg: LegResult, move_km: float, path=None) -> list[str]:
    """One sentence per limit the leg met (empty if it stopped within the arrival radius).

    - **weak gradient**: at the leg's start one move of ``move_km`` changes (Bx, By, Bz) by less,
      along the gradient's weakest direction, than the noise of the difference of two readings
      (√2 σ of the magnetometer's noisiest axis), so eq 6 cannot resolve that direction;
    - **anomaly**: the truth field's anomalies other than storms depart from the main field by
      more than `ANOMALY_NT` at the leg's start, at its destination, or at a reading on ``path``
      ((lat, lon, year) arrays of the leg's readings);
    - **storm**: at the last reading on ``path``, the noise-free field at the destination lies
      beyond ε of the signature sought (`destination_drift`): a storm's offset is the same
      everywhere, so it leaves the gradient alone but moves the destination's signature;
    - **stop below the noise**: the leg did not stop, and in some objective component fewer than
      `STOP_CHANCE` of the readings at the destination come within the stop's tolerance
      (`stop_resolution`);
    - **ambiguous signature**: the leg stopped (F <= ε, eq 10), or started inside F <= ε, but not
      within the arrival radius: the signature there lies within ε of the destination's;
    - **no limit of the field**: none of the above applies, so the navigator itself went wrong
      (or, for ``end_reason`` "time_limit", the run's wall-clock limit ended the leg); the
      sentence says how the leg ended.
    """
    if leg.arrived and leg.reached:
        return []
    why = []
    ends = anomaly_nt(spec, [leg.origin[0], leg.destination[0]], [leg.origin[1], leg.destination[1]], spec.epoch,
                      external=False)
    for where, nt in zip(("start", "destination"), ends):
        if nt > ANOMALY_NT:
            why.append(f"anomaly at the {where}: the field there departs {nt:.0f} nT from the main field, so the "
                       f"{'first readings' if where == 'start' else 'signature sought'} are not the main field's")
    if path is not None and len(path[0]):
        along = anomaly_nt(spec, *path, external=False)
        if float(np.max(along)) > ANOMALY_NT:
            why.append(f"anomaly on the way: at {int(np.sum(along > ANOMALY_NT))} of the leg's {along.size} readings "
                       f"the field departs more than {ANOMALY_NT:.0f} nT from the main field (at most "
                       f"{float(np.max(along)):.0f} nT), where the gradient is the anomaly's, not the main field's")
        drift = destination_drift(spec, leg, float(path[2][-1]))
        if drift > spec.epsilon[leg.index]:
            why.append(f"storm: by the leg's last reading the field at the destination itself had moved from the "
                       f"signature sought (its value at the mission's epoch) to F = {drift:.3g} against ε = "
                       f"{spec.epsilon[leg.index]:g} (eq 10): an external field that varies in time, the same "
                       "everywhere, so the stop could fire only where the offset field matches the signature")
    noise = math.sqrt(2.0) * max(spec.magnetometer.noise)
    if noise > 0 and math.isfinite(move_km) and move_km > 0:
        s, weak = horizontal_gradient(spec, *leg.origin)
        if s[-1] * move_km < noise:
            why.append(f"weak gradient: at the leg's start the field changes {s[-1]:.2f} nT/km along "
                       f"{weak:.0f}°/{weak + 180.0:.0f}° (against {s[0]:.1f} nT/km across it); a {move_km:.1f} km "
                       f"move sees {s[-1] * move_km:.1f} nT there, below the {noise:.1f} nT noise of two readings, "
                       "so the gradient estimate (eq 6) cannot resolve that direction")
    if not leg.reached:
        row = _hard_stop(spec, leg.origin, leg.destination, spec.epsilon[leg.index])
        if row is not None:
            why.append(f"stop below the noise: {_stop_sentence(row)}")
    if leg.reached or leg.end_reason == "start_in_stop_set":
        first = "" if leg.reached else "at the leg's first reading, before any move, "
        why.append(f"ambiguous signature: F <= ε (eq 10) held {first}{leg.miss_km:.1f} km from the destination, "
                   "where the field's signature lies within ε of the destination's")
    if not why:
        cause = ("the run's wall-clock limit (--max-seconds) ended it" if leg.end_reason == "time_limit"
                 else "within the arrival radius but without the stop F <= ε" if leg.arrived
                 else "so the navigator's own headings failed")
        why.append(f"no limit of the field: the leg ended ({leg.end_reason}) after {leg.steps} steps, "
                   f"{leg.miss_km:.1f} km from the destination, with the field regular and its gradient "
                   f"resolvable, {cause}")
    return why


def reason_of(sentence: str) -> str:
    """The `REASONS` entry of one of `leg_diagnosis`'s sentences (a multi-leg run's ``leg N: ``
    prefix allowed)."""
    kind = re.sub(r"^leg \d+: ", "", sentence).split(":", 1)[0]
    if kind not in REASONS:
        raise ValueError(f"not a diagnosis: {sentence!r}")
    return kind
