"""The 2-D gradient approach (Qi et al. 2023), eq 5-7, and its reusable heading estimator θ'.

Eq 5 models the measured signature S = (D, I) as locally linear in the position:
S_{k+1} = S_k + J·(Δnorth, Δeast), J = [[g_Dx, g_Dy], [g_Ix, g_Iy]] (x north, y east).
Eq 6 (index typos corrected; docs/paper.md, "Eq 6: the gradient estimate") estimates J from the
measured changes over recent moves;
Algorithm 1's θ1 = 0, θ2 = 90 are the two probe moves that give the first estimate. Eq 7 solves
J·Δ = -(S_k - S_d) and steers along Δ: θ' = atan2(Δ_east, Δ_north) (quadrant-correct; the printed
arctan of the ratio loses the quadrant).

Units: positions in metres (dead-reckoned UTM), D and I in degrees, J in degrees per metre.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from pydantic import Field

from geomagnav.navigators.base import Navigator, NavigatorParams
from geomagnav.core.angles import bearing_deg
from geomagnav.sim.objective import Objective, element_vector
from geomagnav.sim.observation import Command, Destination, Element, Observation

__all__ = ["PROBE_HEADINGS", "REGULAR_GRADIENT_NT_KM", "VECTOR", "noise_weights", "meridian_heading", "probes_about", "probe_headings",
           "InnovationGate", "JacobianEstimator", "GradientHeadingEstimator", "gradient_nt_km", "AcrossRestorer", "Gradient2DParams",
           "Gradient2D"]

_ANGULAR = frozenset({"D", "I"})
UPDATES = ("secant", "broyden")
PROBE_HEADINGS = (0.0, 90.0)  # Algorithm 1: θ1 = 0 (north), θ2 = 90 (east)


def meridian_heading(measured, destination) -> float | np.ndarray:
    """Heading (deg) along the magnetic meridian towards the destination's inclination.

    Along a geocentric dipole's meridian tan I = 2 tan λ_m, so I grows towards magnetic north,
    the direction D of the horizontal field: the heading is D where the destination's I
    (``destination``, FieldElements) exceeds the measured one (``measured``), else D + 180;
    in [0, 360). NaN where either reading lacks D or I. Scalars or arrays of one shape.
    """
    d, i0, i1 = (np.asarray(v, dtype=float) for v in (measured.D, measured.I, destination.I))
    with np.errstate(invalid="ignore"):
        heading = np.where(i1 >= i0, d, d + 180.0) % 360.0
    heading = np.where(np.isfinite(d) & np.isfinite(i0) & np.isfinite(i1), heading, np.nan)
    return float(heading) if heading.ndim == 0 else heading


def probes_about(theta0_deg: float, spread_deg: float) -> tuple[float, float]:
    """The two probe headings (deg) ``spread_deg`` either side of ``theta0_deg``, in [0, 360);
    Algorithm 1's θ1 = 0, θ2 = 90 where ``theta0_deg`` is NaN."""
    if not math.isfinite(theta0_deg):
        return PROBE_HEADINGS
    return (theta0_deg - spread_deg) % 360.0, (theta0_deg + spread_deg) % 360.0


def probe_headings(probes: str, spread_deg: float, measured, destination) -> tuple[float, float]:
    """The two probe moves' headings (deg) of a leg whose first reading is ``measured`` and whose
    destination signature is ``destination`` (FieldElements): Algorithm 1's θ1 = 0, θ2 = 90 for
    ``"north-east"``; `meridian_heading` ∓ ``spread_deg`` for ``"meridian"`` (Algorithm 1's where
    the meridian heading is undefined)."""
    if probes == "north-east":
        return PROBE_HEADINGS
    if probes != "meridian":
        raise ValueError(f"unknown probes {probes!r}")
    return probes_about(meridian_heading(measured, destination), spread_deg)


class InnovationGate:
    """Tells an innovation beyond the noise: one component of ν = ΔS − J·Δp more than ``gate``
    robust scales from zero on the same side two moves in a row.

    The scale is 1.4826 × the median |ν| of the last ``scale_window`` innovations within the
    gate; the first 10 innovations all enter it and get no verdict (None). One outlying reading
    enters two differences with opposite signs, so it is never loud; a turn with a wrong J, or a
    field that bends (an anomaly), is.
    """

    def __init__(self, gate: float = 3.0, scale_window: int = 40):
        self.gate = float(gate)
        self.innovations: deque[np.ndarray] = deque(maxlen=int(scale_window))
        self._side: np.ndarray | None = None

    def __call__(self, nu: np.ndarray) -> bool | None:
        """The verdict on the next innovation ``nu`` (None while the scale has fewer than 10)."""
        if len(self.innovations) < 10:
            self.innovations.append(nu)
            return None
        scale = 1.4826 * np.median(np.abs(np.array(self.innovations)), axis=0)
        side = np.sign(nu) * (np.abs(nu) > self.gate * scale)
        loud = self._side is not None and bool(np.any((side != 0) & (side == self._side)))
        self._side = side
        if not side.any():
            self.innovations.append(nu)  # the scale is the noise's: an anomaly stays loud
        return loud


class JacobianEstimator:
    """Local Jacobian J (n components × [north, east]) of the measured elements, eq 5-6.

    ``update="secant"`` (eq 6): when the last ``window`` moves span the plane (their directions
    differ by at least ``min_angle_deg``), J is their least-squares solution ΔS = J·Δp; when they
    are collinear only the directional derivative along the latest move is observable, so J is
    corrected along that direction alone (the rank-one update) and keeps the rest.
    ``update="broyden"``: the rank-one update J += η·(ΔS - J·Δp)·Δpᵀ / |Δp|² after every move
    (the first estimate still comes from two spanning moves); ``damping`` η < 1 is the relaxed
    update, a memory of about 1/η moves (η = 1 is Broyden's secant update). With
    ``quiet_damping`` η_q set, the update uses η only when the innovation ν = ΔS - J·Δp of this
    move and of the last both leave, in some component and on the same side, ``gate`` robust
    scales (1.4826 × the median |ν| of the last ``scale_window`` moves within the gate; the
    first 10 moves update at η and all enter the scale; `InnovationGate`), and η_q otherwise:
    noise-like innovations (and a single outlying reading) are averaged over about 1/η_q moves,
    while a turn or a change of the field (an anomaly) still moves J at η. ``loud`` is the gate's
    verdict on the last reading's innovation (None without a rank-one update), kept where η_q is
    set or ``judge_innovations`` asks for it (None otherwise: the gate then costs nothing).

    Readings with a NaN component are skipped: the next finite reading is differenced against
    the last finite one, over the longer dead-reckoned displacement.
    """

    def __init__(self, components: tuple[str, ...], window: int = 2, min_angle_deg: float = 20.0,
                 update: str = "secant", damping: float = 1.0, quiet_damping: float | None = None,
                 gate: float = 3.0, scale_window: int = 40, judge_innovations: bool = False):
        if update not in UPDATES:
            raise ValueError(f"unknown Jacobian update {update!r}; choose one of {list(UPDATES)}")
        self.components = tuple(components)
        self.window = max(int(window), 2)
        self.update = update
        self.damping = float(damping)
        self.quiet_damping = None if quiet_damping is None else float(quiet_damping)
        self.gate = float(gate)
        self.scale_window = int(scale_window)
        self.judge_innovations = judge_innovations or self.quiet_damping is not None
        self._span_ratio = math.tan(math.radians(min_angle_deg) / 2.0) ** 2
        self._angular = np.array([c in _ANGULAR for c in self.components])
        self.reset()

    def reset(self, keep_jacobian: bool = False) -> None:
        """Forget the move history (and J unless ``keep_jacobian``)."""
        if not keep_jacobian:
            self.J: np.ndarray | None = None
        self.moves: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=self.window)
        self.last_s: np.ndarray | None = None
        self.last_p: np.ndarray | None = None
        self.innovation_gate = InnovationGate(self.gate, self.scale_window) if self.judge_innovations else None
        self.loud: bool | None = None

    def _diff(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        d = a - b
        return np.where(self._angular, (d + 180.0) % 360.0 - 180.0, d)

    def spans_plane(self, moves) -> bool:
        """Whether the directions of ``moves`` are far enough from collinear to solve for J."""
        if len(moves) < 2:
            return False
        # eigenvalues of the 2x2 Gram matrix of the unit move directions, in closed form
        gxx = gxy = gyy = 0.0
        for dp, _ in moves:
            n2 = dp[0] * dp[0] + dp[1] * dp[1]
            gxx += dp[0] * dp[0] / n2
            gxy += dp[0] * dp[1] / n2
            gyy += dp[1] * dp[1] / n2
        mid, half = 0.5 * (gxx + gyy), math.hypot(0.5 * (gxx - gyy), gxy)
        return mid - half >= self._span_ratio * (mid + half)

    def add(self, s: np.ndarray, north: float, east: float) -> bool:
        """Learn from a reading ``s`` at DR position (north, east); True if J changed."""
        self.loud = None
        if not np.all(np.isfinite(s)):
            return False
        p = np.array([north, east], dtype=float)
        if self.last_s is None:
            self.last_s, self.last_p = s, p
            return False
        dp = p - self.last_p
        if dp @ dp < 1e-6:
            self.last_s = s
            return False
        ds = self._diff(s, self.last_s)
        self.last_s, self.last_p = s, p
        self.moves.append((dp, ds))
        if self.J is None or (self.update == "secant" and self.spans_plane(self.moves)):
            if not self.spans_plane(self.moves):
                return False
            dP = np.array([m[0] for m in self.moves])
            dS = np.array([m[1] for m in self.moves])
            self.J = np.linalg.solve(dP.T @ dP, dP.T @ dS).T  # eq 6, least squares over moves
        else:
            nu = ds - self.J @ dp
            if self.innovation_gate is not None:
                self.loud = self.innovation_gate(nu)
            eta = self.quiet_damping if self.quiet_damping is not None and self.loud is False else self.damping
            self.J = self.J + eta * np.outer(nu, dp) / (dp @ dp)  # rank-one
        return True

    def predict(self, north: float, east: float) -> np.ndarray | None:
        """The signature at DR position (north, east) from the last finite reading and J."""
        if self.last_s is None or self.J is None:
            return self.last_s
        return self.last_s + self.J @ (np.array([north, east]) - self.last_p)


def newton_direction(J: np.ndarray, error: np.ndarray, weights: np.ndarray) -> tuple[float, float]:
    """Eq 7 generalised: Δ = argmin |W(J·Δ + e)|; steepest descent when WJ is near-singular.

    For two components and an invertible J this is exactly Δ = -J⁻¹·e of eq 7.
    """
    a = J * weights[:, None]
    b = error * weights
    if a.shape[0] == 2:
        (a00, a01), (a10, a11) = a
        det = a00 * a11 - a01 * a10
        if abs(det) > 1e-9 * (a00 * a00 + a01 * a01 + a10 * a10 + a11 * a11):
            return (-(a11 * b[0] - a01 * b[1]) / det, -(a00 * b[1] - a10 * b[0]) / det)
    else:
        s = np.linalg.svd(a, compute_uv=False)
        if s[-1] > 1e-9 * s[0]:
            delta = -np.linalg.lstsq(a, b, rcond=None)[0]
            return float(delta[0]), float(delta[1])
    delta = -(a.T @ b)
    return float(delta[0]), float(delta[1])


def noise_weights(components, signature) -> np.ndarray:
    """Weights that put each element's error in nT of the measured vector, to first order.

    1 for Bx, By, Bz, F and H; H·π/180 per degree of D and F·π/180 per degree of I (``signature``'s
    H and F): δ rad of D is a move of H·δ nT across the horizontal field, δ rad of I one of F·δ nT.
    With them eq 7's least squares is the maximum-likelihood step under isotropic magnetometer
    noise, where eq 8's weights 1/|S_0 − S_d| instead favour the elements that change least.
    """
    rad = math.pi / 180.0
    return np.array([float(signature.H) * rad if c == "D" else float(signature.F) * rad if c == "I" else 1.0
                     for c in components])


class GradientHeadingEstimator:
    """The calculated heading θ' of eq 5-7 from measured moves (reusable by other navigators).

    Call ``reset(destination)`` at the start of a leg, then ``update(observation)`` once per
    observation; it returns the heading (degrees) for the next move: the probe headings
    (Algorithm 1's θ1 = 0, θ2 = 90) until J is known, then θ' of eq 7. After a dropout the
    current signature is predicted from the last finite reading by J (dead reckoning in field
    space). Attributes after `update`: ``theta`` (last heading), ``probing`` (bool),
    ``jacobian`` (J or None), ``delta`` (eq 7's step Δ = (north, east) in metres to the
    destination's signature under the linear model, or None while probing).

    Parameters
    ----------
    components : elements of S (default D, I as in eq 5).
    window, min_angle_deg, update, damping, quiet_damping, judge_innovations : see `JacobianEstimator`.
    probe_headings : the probe moves, degrees.
    keep_jacobian : keep J from the previous leg (skipping the probes) instead of re-probing.
    restore_across : after each eq 7 solve, pass J through a fresh-per-leg `AcrossRestorer`.
    weighting : eq 7's least-squares weights, ``"objective"`` (eq 8's 1/|S_0 - S_d|) or
        ``"noise"`` (`noise_weights`).
    """

    def __init__(self, components=("D", "I"), window: int = 2, min_angle_deg: float = 20.0,
                 update: str = "secant", probe_headings=PROBE_HEADINGS, keep_jacobian: bool = False,
                 damping: float = 1.0, quiet_damping: float | None = None, restore_across: bool = False,
                 judge_innovations: bool = False, weighting: str = "objective"):
        if weighting not in ("objective", "noise"):
            raise ValueError(f"weighting must be 'objective' or 'noise', got {weighting!r}")
        self.jac = JacobianEstimator(components, window, min_angle_deg, update, damping, quiet_damping,
                                     judge_innovations=judge_innovations)
        self.weighting = weighting
        self.restore_across = restore_across
        self.restorer: AcrossRestorer | None = None
        self.components = self.jac.components
        self.probe_headings = tuple(float(h) for h in probe_headings)
        self.keep_jacobian = keep_jacobian
        self.theta = math.nan
        self.delta: tuple[float, float] | None = None
        self.probing = True
        self._probes = 0

    @property
    def jacobian(self) -> np.ndarray | None:
        return self.jac.J

    def reset(self, destination: Destination) -> None:
        """Start a leg: target S_d and the least-squares weights of the components (``weighting``)."""
        objective = Objective(destination.signature, destination.start_signature, self.components)
        self.target = objective.target
        self.weights = (noise_weights(self.components, destination.signature) if self.weighting == "noise"
                        else 1.0 / np.sqrt(objective.scale))
        self.jac.reset(keep_jacobian=self.keep_jacobian)
        self.restorer = AcrossRestorer() if self.restore_across else None
        self._probes = 0
        self.probing = self.jac.J is None
        self.theta = math.nan
        self.delta = None
        self._error: np.ndarray | None = None  # e = S_k - S_d of the last solve

    def learn(self, obs: Observation) -> float | None:
        """Learn J from ``obs``; the next probe heading while J is unknown, else None."""
        s = element_vector(obs.measured, self.components)
        self._s = s
        self.jac.add(s, obs.dr_north_m, obs.dr_east_m)
        if self.jac.J is not None:
            self.probing = False
            return None
        self.probing = True
        if self._probes < len(self.probe_headings):
            self.theta = self.probe_headings[self._probes]
        elif math.isfinite(obs.last_heading_deg):
            self.theta = (obs.last_heading_deg + 90.0) % 360.0  # keep probing across
        else:
            self.theta = self.probe_headings[-1]
        self._probes += 1
        return self.theta

    def update(self, obs: Observation) -> float:
        """Learn from ``obs`` and return the heading of the next move, degrees."""
        probe = self.learn(obs)
        if probe is not None:
            return probe
        s = self._s
        self._current = s if np.all(np.isfinite(s)) else self.jac.predict(obs.dr_north_m, obs.dr_east_m)
        self._last_heading = obs.last_heading_deg
        self.solve()
        if self.restorer is not None:
            self.restorer(self)  # may change J and solve again
        return self.theta

    def reprobe(self) -> None:
        """Forget J and probe again from here: the next move turns 90° from the last (``theta``),
        and eq 6 over these two moves gives J afresh (``probing`` until then)."""
        self.jac.J = None
        self.probing, self.delta = True, None
        last = self._last_heading
        self.theta = (last + 90.0) % 360.0 if math.isfinite(last) else self.probe_headings[-1]

    @property
    def unexplained(self) -> float:
        """ρ = |W(e + J·Δ)| / |W·e|: the share of the weighted signature error e that eq 7's step
        Δ leaves unexplained (0: the linear model brings S to the destination's; near 1: Δ is
        about zero where e is not, a minimum of the linearised objective). NaN before a Δ."""
        if self.delta is None or self.jac.J is None:
            return math.nan
        b = self._error * self.weights
        norm = float(np.linalg.norm(b))
        if norm == 0.0:
            return 0.0
        return float(np.linalg.norm(b + (self.jac.J * self.weights[:, None]) @ np.asarray(self.delta))) / norm

    def solve(self) -> float:
        """Eq 7 with the current J for the last reading: sets ``delta`` and returns θ' (deg);
        call it again after changing J."""
        error = self._error = self.jac._diff(self._current, self.target)
        dn, de = newton_direction(self.jac.J, error, self.weights)  # eq 7
        self.delta = (dn, de)
        if dn != 0.0 or de != 0.0:
            self.theta = bearing_deg(dn, de)
        elif not math.isfinite(self.theta):
            self.theta = self._last_heading if math.isfinite(self._last_heading) else 0.0
        return self.theta


# The main field's horizontal gradient |∂(Bx, By, Bz)/∂(north, east)| (Frobenius) is at most 16.3 nT/km
# over |lat| <= 60° outside the caution zones (WMM2020, 2021.0, sea level, 1° grid; docs/paper.md,
# "Attention-DR as printed, and geomagnav's region-free attention-dr"): a measured gradient above
# this bound is no main field, so Δ there is not trusted (an anomaly).
REGULAR_GRADIENT_NT_KM = 20.0
VECTOR: tuple[Element, ...] = ("Bx", "By", "Bz")  # the measured vector


def _vector_rows(estimator: GradientHeadingEstimator) -> list[int]:
    return [i for i, c in enumerate(estimator.components) if c in VECTOR]


def gradient_nt_km(estimator: GradientHeadingEstimator) -> float:
    """A gradient estimator's horizontal gradient norm of (Bx, By, Bz), nT/km (NaN: none of
    them in its J, or no J yet)."""
    J, rows = estimator.jacobian, _vector_rows(estimator)
    return math.nan if J is None or not rows else 1000.0 * float(np.sqrt(np.sum(J[rows] ** 2)))


class AcrossRestorer:
    """Takes the part of an estimator's J across its last move from the last regular J, where J
    is irregular only across it.

    The relaxed Broyden update corrects J only along each move, so on a straight track J's
    cross-track part stays what the last turn measured: inside an anomaly, an anomaly's gradient,
    which no later move corrects, and which keeps the whole J above the main field's bound
    (`REGULAR_GRADIENT_NT_KM`) long after the anomaly is behind. Called after each update, it
    keeps J_r, the J of the last regular step; where J is irregular but its gradient along the
    last move u, which the update keeps fresh, is regular, ``patience`` steps in a row,

        J ← J·uuᵀ + J_r·(I − uuᵀ)

    and eq 7's Δ and θ' are solved again. Where the leg has had no regular step (it started
    inside an anomaly, so the probes measured the anomaly's J), there is no J_r: the estimator
    probes again instead (`GradientHeadingEstimator.reprobe`). A main field's J is never
    irregular, so outside anomalies this changes nothing.
    """

    def __init__(self, patience: int = 5):
        self.patience = int(patience)
        self.j_regular: np.ndarray | None = None
        self.stale = 0  # consecutive steps irregular across the move only

    def __call__(self, estimator: GradientHeadingEstimator) -> float:
        """Inspect (and maybe change) ``estimator``'s J after its update; returns its gradient
        norm (`gradient_nt_km`) after the change (NaN after a re-probe: no J)."""
        g = gradient_nt_km(estimator)
        jac = estimator.jac
        if not g > REGULAR_GRADIENT_NT_KM:
            if jac.J is not None:
                self.j_regular = jac.J.copy()
            self.stale = 0
            return g
        if not jac.moves or estimator.delta is None:
            return g
        dp = jac.moves[-1][0]
        if 1000.0 * float(np.linalg.norm(jac.J[_vector_rows(estimator)] @ dp)) / math.sqrt(dp @ dp) \
                > REGULAR_GRADIENT_NT_KM:
            self.stale = 0  # the field along the move is irregular too: an anomaly here
            return g
        self.stale += 1
        if self.stale < self.patience:
            return g
        self.stale = 0
        if self.j_regular is None:
            estimator.reprobe()
            return math.nan
        uu = np.outer(dp, dp) / float(dp @ dp)
        jac.J = jac.J @ uu + self.j_regular @ (np.eye(2) - uu)
        estimator.solve()
        return gradient_nt_km(estimator)


class Gradient2DParams(NavigatorParams):
    """``[methods.gradient-2d]``: the estimator's settings (defaults: eq 6 over two moves)."""

    components: tuple[Element, Element] = Field(
        ("D", "I"), description="The two elements of the signature S whose gradient J is "
                                "estimated (eq 5: D, I).")
    window: int = Field(2, ge=2, description="Moves in the eq 6 least-squares fit of J.")
    min_angle_deg: float = Field(
        20.0, gt=0.0, lt=90.0,
        description="Spread of the window's move directions, deg, that makes them span the plane "
                    "(eq 6); below it J is corrected along the latest move only.")
    keep_jacobian: bool = Field(
        False, description="Carry J into the next leg instead of re-probing (θ1 = 0, θ2 = 90) at "
                           "each destination, as Algorithm 1 does.")


class Gradient2D(Navigator):
    """Steer along θ' of eq 7 at every step (the paper's 2-D gradient baseline)."""

    name = "gradient-2d"
    Params = Gradient2DParams

    def __init__(self, params=None, rng=None):
        super().__init__(params, rng)
        p = self.params
        self.estimator = GradientHeadingEstimator(
            p.components, p.window, p.min_angle_deg, "secant", keep_jacobian=p.keep_jacobian
        )

    def reset(self, destination: Destination, first_observation: Observation) -> None:
        self.estimator.reset(destination)

    def step(self, observation: Observation) -> Command:
        theta = self.estimator.update(observation)
        return Command(theta, diagnostics={"theta_calc": theta, "probing": float(self.estimator.probing)})
