"""``mera design``: the built-in designs and design files."""

from __future__ import annotations

from typing import Annotated

import typer

from ..design import resolve_design
from ..present.output import dumps, table
from .options import Commands, DesignOpt, JsonOpt

HELP = "Built-in designs and design files."
commands = Commands()


@commands.command("list")
def design_list() -> None:
    """List the built-in designs."""
    from ..design.presets import PRESETS

    for name in sorted(PRESETS):
        d = resolve_design(name)
        typer.echo(f"{name}\tn = {d.n}, L = {d.total_length:g} m, mass {d.total_mass:.3g} kg")


@commands.command("show")
def design_show(
    name: Annotated[str, typer.Argument(help="Preset name or TOML file.")],
    toml: Annotated[bool, typer.Option("--toml", help="Print a complete TOML file.")] = False,
    json_out: JsonOpt = False,
) -> None:
    """Show a design (``--toml`` prints a file that ``--design FILE`` reads back)."""
    d = resolve_design(name)
    if toml:
        typer.echo(d.to_toml(), nl=False)
        return
    summary = {
        "name": d.name,
        "segments": d.n,
        "half_link_length_m": d.half_lengths,
        "total_length_m": d.total_length,
        "area_m2": d.section.cross_section_area,
        "second_moment_m4": d.section.in_plane_second_moment,
        "bending_stiffness_Nm2": d.bending_stiffness,
        "mass_kg": d.total_mass,
        "clearance_m": d.joints.clearance,
        "continuous_torque_Nm": d.motors.continuous_torque,
        "max_base_angle_deg": d.limits.max_base_angle_deg,
        "min_base_angle_deg": d.limits.min_base_angle_deg,
    }
    if json_out:
        typer.echo(dumps(summary | {"design": d.to_dict()}))
        return
    typer.echo(table([[k, v] for k, v in summary.items()]))


@commands.command("placements")
def design_placements(
    design: DesignOpt = "iros2019",
    mass: Annotated[float, typer.Option(help="Mass of one joint part, kg.")] = 0.021,
    json_out: JsonOpt = False,
) -> None:
    """Motor torque at the contracted posture for each placement of the joint parts."""
    from ..analysis.summary import joint_placement_torques

    d = resolve_design(design)
    rows = joint_placement_torques(d, mass)
    if json_out:
        typer.echo(dumps({"placements": rows}))
        return
    typer.echo(
        table(
            [[r["placement"], r["torque_no_payload"], r["torque_1kg"]] for r in rows],
            header=["joint parts at", "tau1 no payload (N m)", "tau1 with 9.8 N (N m)"],
        )
    )
