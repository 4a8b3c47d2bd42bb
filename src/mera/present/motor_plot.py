"""Figure of the two motors along a motion: each quantity against its limit."""

from __future__ import annotations

from ..motors import MotorRun, torque_bounds
from .plotting import plt


def motor_run_figure(run: MotorRun, title: str):
    """Torque, speed, current and power of both motors over time; limits dashed."""
    m = run.motors
    panels = [
        ("torque (N·m)", run.torque, m.peak_torque, "peak_torque"),
        ("speed (rad/s)", run.speed, m.max_speed, "max_speed"),
        ("current (A)", run.current, m.current_limit, "current_limit"),
        ("power at the output (W)", run.power, None, None),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.5, 9.0), sharex=True)
    t = run.time
    for ax, (label, values, bound, name) in zip(axes, panels, strict=True):
        if values is None:
            ax.text(
                0.5,
                0.5,
                "no torque_constant: current not computed",
                ha="center",
                va="center",
                transform=ax.transAxes,
            )
        else:
            for i, color in enumerate(("tab:blue", "tab:orange")):
                ax.plot(t, values[:, i], color=color, label=f"motor {i + 1}")
        if bound is not None and values is not None:
            ax.axhline(bound, color="tab:red", ls="--", lw=1, label=name)
            ax.axhline(-bound, color="tab:red", ls="--", lw=1)
        if name == "peak_torque" and m.current_limit is not None and m.torque_constant:
            # the torque the current limit allows, driving or braking along the motion
            lower, upper = torque_bounds(m.model_copy(update={"peak_torque": None}), run.direction)
            ax.plot(
                t, upper[:, 0], color="tab:purple", ls=":", lw=1, label="current limit (motor 1)"
            )
            ax.plot(t, lower[:, 0], color="tab:purple", ls=":", lw=1)
        if name == "peak_torque" and m.continuous_torque is not None:
            for i, color in enumerate(("tab:blue", "tab:orange")):
                ax.axhline(
                    run.rms_torque[i], color=color, ls="-.", lw=0.8, label=f"RMS motor {i + 1}"
                )
            ax.axhline(
                m.continuous_torque, color="tab:green", ls="--", lw=1, label="continuous_torque"
            )
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
