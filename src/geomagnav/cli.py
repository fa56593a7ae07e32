"""The ``geomagnav`` command line.

This module holds `app`, the top-level error handler and the foundation commands (``field``,
``utm``, ``check``). Bad input of any kind (a `GeomagnavError`, a bad option value, a
non-finite number) prints one line ``error: ...`` on stderr and exits with status 2; an
unexpected exception (a bug) prints one line and exits with 3 (``GEOMAGNAV_TRACEBACK=1``
shows the traceback). Warnings print as one line ``warning: ...`` on stderr.

Adding a command from another module: add ``"name": "package.module:function"`` to
`LAZY_COMMANDS`. The function is a plain typer command function (annotated parameters); its
module is imported only when that command runs (``geomagnav --help`` reads the function's
docstring from the source), so ``geomagnav --help`` stays fast. Keep heavy imports (torch,
dask) inside the function body all the same, so that one command does not pay for another's.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import json
import math
import os
import sys
import warnings
from pathlib import Path
from typing import Annotated, Any, Optional

import typer
from typer.core import TyperCommand, TyperGroup

try:  # typer >= 0.20 vendors click as typer._click; older typer uses click itself
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover
    from click import exceptions as click_exceptions

from geomagnav.errors import GeomagnavError, InputError

# name -> "module:function", imported on first use (see the module docstring).
LAZY_COMMANDS: dict[str, str] = {
    "run": "geomagnav.experiments.run:run_command",
    "sweep": "geomagnav.experiments.sweep:sweep_command",
    "reproduce": "geomagnav.experiments.reproduce:reproduce_command",
    "bench": "geomagnav.experiments.robustness:bench_command",
    "train": "geomagnav.experiments.train:train_command",
}

EXIT_BAD_INPUT = 2
EXIT_CHECK_FAILED = 1
EXIT_INTERNAL_ERROR = 3


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _print_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"warning: {_one_line(message)}", file=sys.stderr)


def _lazy_docstring(target: str) -> str:
    """The docstring of "module:function", read from the source without importing it."""
    module_name, _, attr = target.partition(":")
    try:
        spec = importlib.util.find_spec(module_name)
        if spec is None or not spec.origin:
            return ""
        tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
    except (ImportError, OSError, SyntaxError, UnicodeDecodeError, ValueError):
        return ""  # no readable source (a partial or bytecode-only install): list it bare
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == attr:
            return ast.get_docstring(node) or ""
    return ""


class _GeomagnavGroup(TyperGroup):
    """Typer group with lazy commands and the one-line error handler."""

    _listing = False  # True while formatting help: lazy commands are shown, not imported

    def list_commands(self, ctx: typer.Context) -> list[str]:
        return super().list_commands(ctx) + [n for n in LAZY_COMMANDS if n not in self.commands]

    def format_help(self, ctx: typer.Context, formatter: Any) -> None:
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False

    def get_command(self, ctx: typer.Context, cmd_name: str) -> Any:
        target = None if cmd_name in self.commands else LAZY_COMMANDS.get(cmd_name)
        if target and self._listing:
            return TyperCommand(name=cmd_name, help=_lazy_docstring(target))
        if target:
            module_name, _, attr = target.partition(":")
            func = getattr(importlib.import_module(module_name), attr)
            single = typer.Typer(add_completion=False, pretty_exceptions_enable=False)
            single.command(name=cmd_name)(func)
            self.commands[cmd_name] = typer.main.get_command(single)
        return super().get_command(ctx, cmd_name)

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        code: Any = 0
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _print_warning
            try:
                code = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
            except click_exceptions.NoArgsIsHelpError as err:
                print(err.ctx.get_help())
            except (click_exceptions.ClickException, GeomagnavError) as err:
                text = err.format_message() if isinstance(err, click_exceptions.ClickException) else str(err)
                print(f"error: {_one_line(text)}", file=sys.stderr)
                code = EXIT_BAD_INPUT
            except typer.Abort:
                print("error: aborted", file=sys.stderr)
                code = EXIT_BAD_INPUT
            except Exception as err:  # a bug, not bad input: one line unless asked for more
                if os.environ.get("GEOMAGNAV_TRACEBACK"):
                    raise
                print(
                    f"error: internal error {type(err).__name__}: {_one_line(err)} "
                    "(set GEOMAGNAV_TRACEBACK=1 for the traceback)",
                    file=sys.stderr,
                )
                code = EXIT_INTERNAL_ERROR
        code = code if isinstance(code, int) else 0
        if standalone_mode:
            sys.exit(code)
        return code


app = typer.Typer(
    cls=_GeomagnavGroup,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    help="Map-free geomagnetic navigation (Yang et al., Attention-DR) and its field tools.",
)


@app.callback()
def _root() -> None:
    """Map-free geomagnetic navigation (Yang et al., Attention-DR) and its field tools."""


def _finite(option: str, value: float) -> float:
    if not math.isfinite(value):
        raise InputError(f"{option} must be a finite number, got {value}")
    return value


# --- field ---------------------------------------------------------------------------------

FIELD_TEXT = (
    ("Bx", "nT", "north"),
    ("By", "nT", "east"),
    ("Bz", "nT", "down"),
    ("F", "nT", "total intensity"),
    ("H", "nT", "horizontal intensity"),
    ("I", "deg", "inclination"),
    ("D", "deg", "declination"),
)


def compute_field(
    lat: float,
    lon: float,
    model: str,
    epoch: float,
    alt_m: float = 0.0,
    anomalies: Path | None = None,
    allow_outside_validity: bool = False,
) -> dict[str, float]:
    """The seven elements of eq 2 at one point, as floats keyed by name."""
    from geomagnav.field import GeomagneticField, get_model, load_anomalies

    for option, value in (("--lat", lat), ("--lon", lon), ("--epoch", epoch), ("--alt", alt_m)):
        _finite(option, value)
    main = get_model(model, allow_outside_validity=allow_outside_validity)
    extra = load_anomalies(anomalies) if anomalies is not None else ()
    values = GeomagneticField(main, extra)(lat, lon, alt_m, epoch).as_dict()
    if not all(math.isfinite(v) for v in values.values()):
        raise InputError(f"the field is not finite at {lat}°, {lon}°, {alt_m} m, {epoch}")
    return {k: float(v) for k, v in values.items()}


@app.command("field")
def field_command(
    lat: Annotated[float, typer.Option("--lat", help="Geodetic latitude, degrees [-90, 90].")],
    lon: Annotated[float, typer.Option("--lon", help="Longitude, degrees [-180, 360].")],
    epoch: Annotated[float, typer.Option("--epoch", help="Decimal year, e.g. 2021.0.")],
    model: Annotated[str, typer.Option("--model", help="wmm2020, wmm2025, igrf14 or wmmhr2025.")] = "wmm2020",
    alt: Annotated[float, typer.Option("--alt", help="Metres above the WGS84 ellipsoid.")] = 0.0,
    anomalies: Annotated[
        Optional[Path], typer.Option(
            "--anomalies",
            help="Anomaly TOML ([[anomaly]] tables), or a shipped name: paper-peaks, dipole-storm, crust.",
        )
    ] = None,
    allow_outside_validity: Annotated[
        bool, typer.Option("--allow-outside-validity", help="Extrapolate outside the model's dates.")
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """The field elements Bx, By, Bz, F, H (nT), I, D (deg) at one point (eq 2)."""
    values = compute_field(lat, lon, model, epoch, alt, anomalies, allow_outside_validity)
    if as_json:
        print(json.dumps(values))
        return
    print(f"{model} at {lat}°, {lon}°, {alt} m, {epoch}" + (f", + {anomalies}" if anomalies else ""))
    for name, unit, meaning in FIELD_TEXT:
        print(f"  {name:<2} = {values[name]:>12.4f} {unit:<3}  {meaning}")


# --- utm -----------------------------------------------------------------------------------


@app.command("utm")
def utm_command(
    lat: Annotated[float, typer.Option("--lat", help="Geodetic latitude, degrees.")],
    lon: Annotated[float, typer.Option("--lon", help="Longitude, degrees.")],
    zone: Annotated[int, typer.Option("--zone", help="UTM zone 1..60 (paper: 53).")],
    south: Annotated[bool, typer.Option("--south", help="Southern hemisphere.")] = False,
    ellipsoid: Annotated[str, typer.Option("--ellipsoid", help="pyproj name (paper: intl).")] = "intl",
    as_json: Annotated[bool, typer.Option("--json", help='Print {"x": easting, "y": northing}.')] = False,
) -> None:
    """UTM easting and northing (metres) of a point on a fixed zone."""
    from geomagnav.geo import UTMProjection

    _finite("--lat", lat)
    _finite("--lon", lon)
    projection = UTMProjection(zone, northern=not south, ellipsoid=ellipsoid)
    easting, northing = projection.forward(lat, lon)
    if as_json:
        print(json.dumps({"x": easting, "y": northing}))
        return
    print(f"{lat}°, {lon}° on zone {zone}{'S' if south else 'N'} ({ellipsoid}):")
    print(f"  easting  x = {easting:.3f} m")
    print(f"  northing y = {northing:.3f} m")


# --- check: the paper's printed field signatures and UTM positions ---------------------------

PAPER_ORIGIN = (22.6, 132.9)  # §4.1, deg N, deg E
PAPER_DESTINATION = (20.8, 136.0)
PAPER_VALUES = {  # §4.1 as printed
    "S_o": (-4.321, 30.861),  # (D, I) deg
    "S_d": (-3.425, 27.008),
    "L_o": (284116.65, 2500794.34),  # (easting, northing) m
    "L_d": (604074.88, 2300365.07),
}
ANGLE_TOL_DEG = 0.002
UTM_TOL_M = 0.05


def paper_check_rows() -> list[tuple[str, float, float, float, str]]:
    """(quantity, computed, printed, tolerance, unit) for S_o, S_d, L_o, L_d of §4.1.

    WMM2020 at 2021.0, sea level (FINDINGS §1); UTM zone 53N, International 1924 (§2).
    """
    from geomagnav.field import get_model
    from geomagnav.geo import UTMProjection

    wmm = get_model("wmm2020")
    utm = UTMProjection(53, northern=True, ellipsoid="intl")
    rows = []
    for tag, (lat, lon) in (("o", PAPER_ORIGIN), ("d", PAPER_DESTINATION)):
        el = wmm(lat, lon, 0.0, 2021.0)
        (d_p, i_p), (e_p, n_p) = PAPER_VALUES[f"S_{tag}"], PAPER_VALUES[f"L_{tag}"]
        easting, northing = utm.forward(lat, lon)
        rows += [
            (f"S_{tag} D", el.D, d_p, ANGLE_TOL_DEG, "deg"),
            (f"S_{tag} I", el.I, i_p, ANGLE_TOL_DEG, "deg"),
            (f"L_{tag} easting", easting, e_p, UTM_TOL_M, "m"),
            (f"L_{tag} northing", northing, n_p, UTM_TOL_M, "m"),
        ]
    return rows


@app.command("check")
def check_command() -> None:
    """Check the paper's S_o, S_d (WMM2020, 2021.0) and L_o, L_d (UTM 53N, intl); exit 1 on FAIL."""
    failed = 0
    rows = paper_check_rows()
    print("The paper's §4.1 values: computed vs printed (WMM2020 at 2021.0; UTM 53N intl)")
    for name, computed, printed, tol, unit in rows:
        diff = computed - printed
        ok = abs(diff) <= tol
        failed += not ok
        print(
            f"  {name:<12} computed {computed:>14.5f}  paper {printed:>14.5f}  "
            f"diff {diff:>+9.5f} {unit:<3} (tol {tol}) {'PASS' if ok else 'FAIL'}"
        )
    if failed:
        print(f"FAIL: {failed} of {len(rows)} outside tolerance")
    else:
        print(f"PASS: all {len(rows)} within tolerance")
    if failed:
        raise typer.Exit(EXIT_CHECK_FAILED)
