"""What the commands share: the common options, the parsers of their values (each refuses a
bad value with one line, :class:`~mera.errors.MeraError`) and :class:`Commands`, the explicit
registration of a module's commands on an app (`mera.cli` assembles the app from them).

One rule for loads and masses (:func:`tip_load`): the tip load is `--payload KG`, a mass whose
weight is m·g with g = :data:`mera.design.GRAVITY` = 9.80665 m/s² (and, in the dynamics, whose
inertia the motors move), plus `--load WX WY`, a force in N. Give neither and the design's
rated payload applies (`[payload] mass`; the paper's prototype `iros2019`: 1 kg, 9.807 N), in
every command, the report and the app alike; give either and only what is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Callable, Optional

import numpy as np
import typer

from .. import kinematics as kin
from ..design import GRAVITY, ScissorDesign
from ..design.units import parse_quantity
from ..errors import MeraError

LOAD_HELP = (
    "The tip load is --payload KG (a mass, weighing m × 9.80665 N) plus --load WX WY (a "
    "force, N); with neither, every command takes the design's payload ([payload] mass; "
    "iros2019: the paper's 1 kg, 9.807 N)."
)


class Commands:
    """The commands of one CLI module, registered on an app only when asked
    (:meth:`register`), so that importing a module has no side effect on any app."""

    def __init__(self) -> None:
        self._entries: list[tuple[tuple, dict, Callable[..., Any]]] = []

    def command(
        self, *args: Any, **kwargs: Any
    ) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        """Decorator with the arguments of :meth:`typer.Typer.command`."""

        def record(func: Callable[..., Any]) -> Callable[..., Any]:
            self._entries.append((args, kwargs, func))
            return func

        return record

    def register(self, app: typer.Typer) -> None:
        for args, kwargs, func in self._entries:
            app.command(*args, **kwargs)(func)


DesignOpt = Annotated[str, typer.Option("--design", "-d", help="Preset name or TOML file.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]
QuietOpt = Annotated[
    bool,
    typer.Option(
        "--quiet",
        "-q",
        help="No progress on standard error (by default: a bar on a terminal, one line per "
        "stage otherwise).",
    ),
]
Q1Opt = Annotated[Optional[float], typer.Option("--q1", help="Base link 1 angle, deg.")]
Q2Opt = Annotated[Optional[float], typer.Option("--q2", help="Base link 2 angle, deg.")]


def _model_names() -> tuple[str, ...]:
    from ..deformation.models import MODELS

    return tuple(MODELS)


LoadOpt = Annotated[
    Optional[tuple[float, float]],
    typer.Option(
        "--load",
        help="Tip load WX WY at C_n, N (added to --payload's weight; default: the design's "
        "payload).",
    ),
]
PayloadOpt = Annotated[
    Optional[float],
    typer.Option(
        "--payload",
        help="Payload at the tip pin, kg, weighing m × 9.80665 N (default: the design's "
        "[payload] mass).",
    ),
]


# the deformation models of the registry (mera.deformation.models): one name set everywhere
Model = Enum("Model", {name: name for name in _model_names()}, type=str)
ClearanceOpt = Annotated[
    Optional[str],
    typer.Option("--clearance", help="Joint clearance Ga (m, or e.g. 10um); default the design's."),
]
ModelOpt = Annotated[Model, typer.Option("--model", help="Deformation model.")]
PlotOpt = Annotated[Optional[Path], typer.Option("--plot", help="Figure file (.png/.svg/.pdf).")]


def status_word(closed: bool, failed_segment: int) -> str:
    from ..deformation.models import Status, status_of

    return Status(int(status_of(closed, failed_segment))).word


def posture(design: ScissorDesign, q1_deg: float | None, q2_deg: float | None):
    if q1_deg is None or q2_deg is None:
        raise MeraError("give both --q1 and --q2 (degrees)")
    q1, q2 = kin.check_postures(math.radians(q1_deg), math.radians(q2_deg))
    return float(q1), float(q2)


def parse_load(load) -> np.ndarray:
    from ..design.limits import MAX_LOAD

    w = np.asarray(load, dtype=float)
    if not np.all(np.isfinite(w)):
        raise MeraError("--load: values must be finite")
    if np.any(np.abs(w) > MAX_LOAD):
        raise MeraError(f"--load: each component at most {MAX_LOAD:g} N (docs/limits.md)")
    return w


@dataclass(frozen=True)
class TipLoad:
    """The tip load of a command: the force at C_n (N) and the payload's mass in it (kg)."""

    force: np.ndarray  # (2,), N: the payload's weight plus --load
    mass: float  # kg: the payload (its inertia, for the dynamics)

    @property
    def words(self) -> str:
        """The load as every command's header says it (:func:`describe_load`)."""
        from ..present.output import describe_load

        return describe_load(self.force)


def parse_payload(payload: float, option: str = "--payload") -> float:
    """A payload mass, kg: finite, >= 0 and within ``[payload] mass``'s range."""
    from ..design.limits import RANGES

    low, high, _ = RANGES["payload.mass"]
    if not (math.isfinite(payload) and low <= payload <= high):
        raise MeraError(f"{option}: a mass from {low:g} to {high:g} kg (docs/limits.md)")
    return float(payload) + 0.0


def tip_load(design: ScissorDesign, load, payload) -> TipLoad:
    """The one rule for the tip load (module notes): ``--payload`` (kg) plus ``--load`` (N),
    or the design's payload when neither is given."""
    if load is None and payload is None:
        mass = design.payload.mass
        return TipLoad(force=np.array([0.0, -mass * GRAVITY]) + 0.0, mass=mass)
    mass = 0.0 if payload is None else parse_payload(payload)
    force = parse_load((0.0, 0.0) if load is None else load) + np.array([0.0, -mass * GRAVITY])
    return TipLoad(force=parse_load(force) + 0.0, mass=mass)


def limits_note(design: ScissorDesign, q1: float, q2: float) -> list[str]:
    outside = kin.describe_limit_violations(design, q1, q2)
    if outside:
        typer.echo(f"note: posture outside the design's limits: {'; '.join(outside)}", err=True)
    return outside


def point(p) -> list[float]:
    return [float(p[0]), float(p[1])]


def parse_clearance(d: ScissorDesign, text: str | None):
    """``--clearance``: one Ga for every pin, m (or with a unit, ``10um``); without it the
    design's clearance (one float, or each pin group's: :mod:`mera.deformation.clearance`)."""
    if text is None:
        from ..deformation.clearance import design_clearance

        return design_clearance(d)
    from ..design.limits import check_clearance

    value = parse_quantity(text, "length", "--clearance")
    if value < 0:
        raise MeraError("--clearance: must not be negative")
    return check_clearance(value, "--clearance")


def check_model_clearance(model: str, clearance: str | None) -> None:
    """``--clearance`` with ``--model rigid``: refused, not silently ignored (issue 23): the
    rigid model has no pins to play."""
    if (
        clearance is not None
        and model == "rigid"
        and parse_quantity(clearance, "length", "--clearance") != 0
    ):
        raise MeraError(
            "--clearance: the rigid model has no joint clearance (it would be ignored); use "
            "--model paper or nonlinear, or leave out --clearance"
        )


def check_figure_path(path: Path | None) -> None:
    from ..present.output import check_file_target

    if path is not None and path.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise MeraError(f"--plot: {path} must end in .png, .svg or .pdf")
    if path is not None:
        check_file_target(path)  # before the work, not after it


LOADS_HELP = (
    "--load WX WY / --payload KG",
    (
        "Tip load at C_n, a force in N or a mass in kg; repeat for several loads (default: "
        "self-weight only, and the design's payload)."
    ),
)


def listing_extra_options(*records: tuple[str, str]) -> type:
    """A command class for `commands.command(cls=...)` whose `--help` lists, beside the
    declared options, the `(name, help)` `records` of options it parses from its extra
    arguments itself (typer has no repeatable two-value option: `--load WX WY --load ...`)."""
    from typer.core import TyperCommand

    class ExtraOptionsCommand(TyperCommand):
        def format_options(self, ctx, formatter) -> None:
            opts = [
                rv
                for p in self.get_params(ctx)
                if p.param_type_name == "option" and (rv := p.get_help_record(ctx)) is not None
            ]
            at = next(
                (i for i, (name, _) in enumerate(opts) if name.startswith("--help")), len(opts)
            )
            opts[at:at] = list(records)
            with formatter.section("Options"):
                formatter.write_dl(opts)

    return ExtraOptionsCommand


def repeated_loads(extra: list[str]) -> np.ndarray | None:
    """Parse `--load WX WY` (N) and `--payload KG` (a mass: its weight), each repeatable, in
    their order, from a command's extra arguments; None when there are none."""
    if not extra:
        return None
    loads = []
    i = 0
    while i < len(extra):
        if extra[i] == "--payload":
            if len(extra) - i < 2:
                raise MeraError("--payload needs a mass, kg")
            try:
                mass = float(extra[i + 1])
            except ValueError:
                raise MeraError(f"--payload: {extra[i + 1]!r} is not a number") from None
            loads.append((0.0, -parse_payload(mass) * GRAVITY + 0.0))
            i += 2
            continue
        if extra[i] != "--load":
            raise MeraError(f"unexpected argument {extra[i]!r}")
        if len(extra) - i < 3:
            raise MeraError("--load needs two values: WX WY (N)")
        try:
            loads.append((float(extra[i + 1]), float(extra[i + 2])))
        except ValueError:
            raise MeraError(f"--load: {extra[i + 1]!r} {extra[i + 2]!r} are not numbers") from None
        i += 3
    return np.array(loads)


def check_points(points: int, maximum: int) -> None:
    """`--points`: 2 to `maximum` postures (each command's cap, in docs/limits.md)."""
    if not 2 <= points <= maximum:
        raise MeraError(f"--points: need 2 to {maximum} postures (docs/limits.md)")


def check_extension_points(points: int) -> None:
    """`--points` of the commands that solve the extension on the deformed frame."""
    from ..design.limits import MAX_EXTENSION_POINTS

    check_points(points, MAX_EXTENSION_POINTS)
