"""The figures of docs/calibration.md (run from the repository root, ~1 min):

    python examples/calibration_figures.py [--out docs/figures]

1. calibration_rigid_miss.png: how far the deformed tip of the prototype (`iros2019`,
   nonlinear model, Ga = 10 um) lands from the target when the motors are commanded by the
   rigid IK (paper eqs. 3-4), over the workspace, without payload and with 1 kg;
2. calibration_compensated.png: the same targets commanded by the compensated IK
   (`mera kinematics --ik X Y --compensate`): its residual on the model, solved again from
   scratch at the commanded angles;
3. calibration_residuals.png: the residual plot of `mera calibrate` on
   src/mera/examples/measurements_synthetic.csv.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mera.calibration import calibrate, load_measurements  # noqa: E402
from mera.calibration.compensation import compensated_ik  # noqa: E402
from mera.deformation.nonlinear import FrameSolver, deform_nonlinear  # noqa: E402
from mera.design import resolve_design  # noqa: E402
from mera.kinematics import forward_kinematics  # noqa: E402
from mera.present.plotting import calibration_figure, save_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAYLOADS = ((0.0, 0.0), (0.0, -9.80665))


def grid(design):
    lim = design.limits
    delta = np.radians(np.linspace(lim.min_base_angle_deg + 2, lim.max_base_angle_deg, 30))
    tilt = np.radians(np.linspace(30, 150, 25))
    dd, tt = np.meshgrid(delta, tilt)
    inside = (tt - dd / 2 > 0.02) & (tt + dd / 2 < np.pi - 0.02)
    return dd, tt, inside


def maps(design):
    dd, tt, inside = grid(design)
    target = forward_kinematics(design.total_length, tt - dd / 2, tt + dd / 2)
    out = []
    for load in PAYLOADS:
        r = compensated_ik(design, target[inside], load)
        ok = r.status == "ok"
        check = deform_nonlinear(
            design, r.base_q1[ok], r.base_q2[ok], load, solver=FrameSolver(design)
        )
        residual = np.full(dd.shape, np.nan)
        rigid = np.full(dd.shape, np.nan)
        res_in = np.full(inside.sum(), np.nan)
        res_in[ok] = np.linalg.norm(check.positions.tip - target[inside][ok], axis=1)
        residual[inside] = res_in
        rigid[inside] = r.rigid_error
        status = np.full(dd.shape, "", dtype=object)
        status[inside] = r.status
        out.append((load, rigid, residual, status))
    return dd, tt, out


def figure(design, dd, tt, out, which: str):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3), sharey=True)
    for ax, (load, rigid, residual, status) in zip(axes, out, strict=True):
        value = rigid if which == "rigid" else residual
        mm = value * 1e3
        if which == "rigid":
            mesh = ax.pcolormesh(
                np.degrees(dd), np.degrees(tt), mm, shading="nearest", cmap="viridis"
            )
            label = "deformed tip − target (mm), rigid IK"
        else:
            mesh = ax.pcolormesh(
                np.degrees(dd),
                np.degrees(tt),
                np.log10(np.maximum(mm, 1e-7)),
                shading="nearest",
                cmap="magma",
                vmin=-7,
                vmax=-1,
            )
            label = "log10 residual (mm), compensated IK"
        if which == "rigid":
            rigid_locks = (status != "") & ~np.isfinite(rigid)
            if rigid_locks.any():
                ax.plot(
                    np.degrees(dd[rigid_locks]),
                    np.degrees(tt[rigid_locks]),
                    "s",
                    mfc="none",
                    color="red",
                    ms=5,
                    label="the rigid command locks",
                )
        locked = status == "locks"
        if locked.any():
            ax.plot(
                np.degrees(dd[locked]),
                np.degrees(tt[locked]),
                "x",
                color="red",
                ms=4,
                label="locks (no equilibrium)",
            )
        outside = status == "outside_limits"
        if outside.any():
            ax.plot(
                np.degrees(dd[outside]),
                np.degrees(tt[outside]),
                "+",
                color="orange",
                ms=5,
                label="leaves the limits",
            )
        fig.colorbar(mesh, ax=ax, label=label)
        w = "self-weight only" if load[1] == 0 else f"payload {-load[1]:.3g} N (1 kg)"
        finite = np.isfinite(value)
        worst = np.nanmax(mm) if finite.any() else float("nan")
        ax.set_title(f"{w}: largest {worst:.3g} mm")
        ax.set_xlabel("base angle Δ of the target's rigid posture (deg)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="lower left")
    axes[0].set_ylabel("tilt φ (deg)")
    title = (
        "rigid IK (eqs. 3-4): how far the deformed tip misses"
        if which == "rigid"
        else "compensated IK: the deformed tip's residual, solved again at the commands"
    )
    fig.suptitle(
        f"{design.name}, nonlinear model, Ga = {design.joints.clearance * 1e6:g} µm: " + title
    )
    fig.tight_layout()
    return fig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    args = parser.parse_args()
    design = resolve_design("iros2019")
    dd, tt, out = maps(design)
    save_figure(figure(design, dd, tt, out, "rigid"), args.out / "calibration_rigid_miss.png")
    save_figure(
        figure(design, dd, tt, out, "compensated"), args.out / "calibration_compensated.png"
    )
    for load, rigid, residual, status in out:
        print(
            f"load {load}: rigid-IK miss up to {np.nanmax(rigid) * 1e3:.3g} mm (median "
            f"{np.nanmedian(rigid) * 1e3:.3g}); compensated residual up to "
            f"{np.nanmax(residual) * 1e3:.2g} mm; "
            f"{(status == 'ok').sum()} ok, {(status == 'locks').sum()} lock, "
            f"{(status == 'outside_limits').sum()} outside the limits"
        )
    data = load_measurements(
        ROOT / "src" / "mera" / "examples" / "measurements_synthetic.csv", design
    )
    result = calibrate(
        design, data, ["clearance", "youngs_modulus", "mass_outer", "q1_offset", "q2_offset"]
    )
    save_figure(calibration_figure(result), args.out / "calibration_residuals.png")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
