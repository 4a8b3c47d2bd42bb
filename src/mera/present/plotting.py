"""Figures: the mechanism (undeformed and deformed) and the torque curve.

Every figure has labelled axes with units and a title naming the design and the load. Files are
written atomically (to a temporary name, then renamed), in the format of their suffix.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no screen: figures go to files

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..deformation.result import DeformationResult  # noqa: E402
from ..design import ScissorDesign  # noqa: E402
from ..analysis.extension import TorqueCurve  # noqa: E402
from ..kinematics import JointPositions, link_polylines  # noqa: E402
from .output import describe_load, lock_sentence, with_self_weight  # noqa: E402, F401
from ..deformation.clearance import describe as describe_clearance  # noqa: E402


#: The label of a figure whose margins are laid out in inches (its text fits): it is saved
#: as it is, without the extra drawing that fits a tight bounding box.
FIXED_LAYOUT = "mera: fixed layout"
#: The resolution of every saved figure, dots per inch.
FIGURE_DPI = 130
#: Pillow's options for a PNG: zlib's fastest level. The pixels are the same (PNG is
#: lossless), the files 9 % larger, and a report's twelve figures take 0.17 s less of a core
#: to encode (of 3.4 s to draw and encode them).
PNG_OPTIONS = {"compress_level": 1}


def savefig_options(fig, suffix: str) -> dict:
    """The options of ``fig.savefig`` for a file of this suffix (without its dot), as every
    figure of mera is saved: the format, the resolution, the tight bounding box unless the
    figure is laid out already (:data:`FIXED_LAYOUT`), and Pillow's options for a PNG."""
    suffix = (suffix or "png").lower()
    options = {
        "format": suffix,
        "dpi": FIGURE_DPI,
        "bbox_inches": None if fig.get_label() == FIXED_LAYOUT else "tight",
    }
    if suffix == "png":
        options["pil_kwargs"] = dict(PNG_OPTIONS)
    return options


def save_figure(fig, path: str | Path) -> Path:
    """Write a figure atomically (format from the suffix): never a half-written file."""
    from .output import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, **savefig_options(fig, Path(path).suffix[1:]))
    finally:
        plt.close(fig)
    return Path(path)


def mechanism_figure(
    design: ScissorDesign,
    result: DeformationResult,
    load=(0.0, 0.0),
    index=(),
    exaggeration: float | None = None,
):
    """The mechanism at one posture, undeformed (grey) and deformed (blue, exaggerated)."""
    ideal = result.ideal
    disp = result.displacements()
    if exaggeration is None:
        biggest = np.nanmax(np.abs(disp.C[index])) if np.any(np.isfinite(disp.C[index])) else 0
        exaggeration = (
            1.0 if biggest <= 0 else float(max(1.0, 0.05 * design.total_length / biggest))
        )
        exaggeration = float(10 ** np.floor(np.log10(exaggeration))) if exaggeration > 1 else 1.0
    shown = JointPositions(
        D=ideal.D + exaggeration * disp.D,
        E=ideal.E + exaggeration * disp.E,
        C=ideal.C + exaggeration * disp.C,
    )
    fig, ax = plt.subplots(figsize=(6, 7))
    for line in link_polylines(ideal, index):
        ax.plot(line[:, 0], line[:, 1], color="0.7", lw=2.5, solid_capstyle="round")
    for i, line in enumerate(link_polylines(shown, index)):
        ax.plot(
            line[:, 0],
            line[:, 1],
            color="tab:blue",
            lw=1.4,
            marker="o",
            ms=2.5,
            label="deformed" if i == 0 else None,
        )
    ax.plot([], [], color="0.7", lw=2.5, label="undeformed")
    ax.plot(0, 0, marker="s", color="k", ms=7, label="base shaft O")
    q1 = float(np.arctan2(ideal.D[index][0, 1], ideal.D[index][0, 0]))
    q2 = float(np.arctan2(ideal.E[index][0, 1], ideal.E[index][0, 0]))
    tip = result.tip_displacement[index] * 1e3
    status = ""
    if not bool(np.asarray(result.closed)[index]):
        failed = int(np.asarray(result.failed_segment)[index])
        status = (
            "\nno stable equilibrium: the frame snaps through"
            if failed == 0
            else f"\nthe frame does not close: segment {failed} passes 180°"
        )
    # Δ is the base angle q2 - q1 only (docs/conventions.md): the tip's move is spelled out
    moved = (
        f"; tip displacement ({tip[0]:.3g}, {tip[1]:.3g}) mm" if np.all(np.isfinite(tip)) else ""
    )
    ax.set_title(
        f"{design.name}: q1 = {np.degrees(q1):.1f}°, q2 = {np.degrees(q2):.1f}°, "
        f"{describe_load(load)}\n{result.model} model, displacements ×{exaggeration:g}"
        f"{moved}{status}",
        fontsize=9,
    )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def torque_curve_figure(design: ScissorDesign, curve: TorqueCurve):
    """Both motor torques against the base-link angle, motor limit drawn (paper Fig. 13)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    delta = np.degrees(curve.base_angle)
    for k, load in enumerate(curve.loads):
        label = with_self_weight(load)
        (line,) = ax.plot(delta, curve.torque[k, :, 0], lw=1.8, label=f"τ1, {label}")
        ax.plot(
            delta,
            curve.torque[k, :, 1],
            lw=1.2,
            ls="--",
            color=line.get_color(),
            label=f"τ2, {label}",
        )
    limit = design.motors.continuous_torque
    if limit is not None:
        for sign in (1, -1):
            ax.axhline(
                sign * limit,
                color="tab:red",
                lw=1,
                ls=":",
                label="motor continuous torque" if sign == 1 else None,
            )
    ax.invert_xaxis()  # contracted on the left, as the arm extends
    ax.set_xlabel("base-link angle Δ = q2 − q1 (deg)  — contracted → extended")
    ax.set_ylabel("holding torque (N·m)")
    loads = "; ".join(with_self_weight(w) for w in curve.loads)
    ax.set_title(
        f"{design.name}: motor torque along the vertical extension, {delta.size} "
        f"postures\n{len(curve.loads)} load{'s' if len(curve.loads) > 1 else ''}: {loads}",
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncols=2)
    return fig


def extension_figure(run, verdict: dict):
    """Opening angles, holding torques and lost motion along the extension (section V).

    ``verdict`` is the run's verdict (``judge(run).to_dict()``): its margin, taken on the stable
    branch from the contracted posture, is the one the title shows, as every command does."""
    design = run.design
    delta = np.degrees(run.base_angle)
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    ax = axes[0]
    excess = np.degrees(run.result.opening_angle - run.base_angle[:, None])
    for k in range(excess.shape[1]):
        ax.plot(delta, excess[:, k], lw=1.2, marker=".", label=f"segment {k + 1}")
    ax.set_ylabel("opening beyond the ideal (deg)")
    margin = verdict["min_margin_deg"]
    if verdict["peak_torque"] is None:
        title = "no stable branch from the contracted posture: it locks there (mera critical)"
    elif margin is None:
        title = "no crossing segment to take a margin on"
    else:
        title = f"smallest margin to 180° on the stable branch: {margin:.4g}°"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncols=4)
    ax = axes[1]
    ax.plot(delta, run.rigid_torque[:, 0], color="0.5", lw=1.5, label="τ1 rigid (paper statics)")
    ax.plot(delta, run.torque[:, 0], color="tab:blue", lw=1.5, label=f"τ1 deformed ({run.model})")
    limit = design.motors.continuous_torque
    if limit is not None:
        ax.axhline(limit, color="tab:red", ls=":", lw=1, label="motor continuous torque")
    unsolved = ~run.solved
    if unsolved.any():
        for x in delta[unsolved]:
            ax.axvline(x, color="tab:red", alpha=0.15, lw=4)
        ax.plot([], [], color="tab:red", alpha=0.3, lw=4, label="no equilibrium")
    ax.set_ylabel("holding torque (N·m)")
    ax.legend(fontsize=7)
    ax = axes[2]
    ax.plot(
        delta,
        run.lost_motion[:, 1] * 1e3,
        color="tab:purple",
        lw=1.5,
        label="lost motion from clearance, vertical",
    )
    ax.plot(
        delta,
        run.result.tip_displacement[:, 1] * 1e3,
        color="tab:green",
        lw=1.2,
        label="total tip displacement, vertical",
    )
    ax.set_ylabel("tip displacement (mm)")
    ax.set_xlabel("base-link angle Δ = q2 − q1 (deg)  — contracted → extended")
    ax.legend(fontsize=7)
    ax.invert_xaxis()
    for a in axes:
        a.grid(alpha=0.3)
    fig.suptitle(
        f"{design.name}: extension, {describe_load(run.load)}, "
        f"clearance {describe_clearance(run.clearance)}",
        fontsize=10,
    )
    fig.tight_layout()
    fig.set_label(FIXED_LAYOUT)  # laid out: saved without a second drawing
    return fig


def margins_figure(verdict_data: dict, design: ScissorDesign):
    """Per-segment margin to 180°: at the contracted posture and the smallest along the path;
    for a design that locks at its contracted posture (no stable branch, no margin), what
    locks instead."""
    segs = verdict_data["segments"]
    k = np.array([s["k"] for s in segs])
    at_c = np.array(
        [np.nan if s["margin_contracted_deg"] is None else s["margin_contracted_deg"] for s in segs]
    )
    along = np.array([np.nan if s["min_margin_deg"] is None else s["min_margin_deg"] for s in segs])
    fig, ax = plt.subplots(figsize=(7, 3.8))
    load = verdict_data["load"]
    ax.set_title(
        f"{design.name}: segment margins, {describe_load(load)}, clearance "
        f"{describe_clearance(verdict_data['clearance'])} ({verdict_data['model']} model)",
        fontsize=9,
    )
    if not np.isfinite(along).any():
        import textwrap

        ax.set_axis_off()
        ax.text(
            0.5,
            0.5,
            textwrap.fill(f"No margin to show: {lock_sentence(verdict_data)}", 70),
            ha="center",
            va="center",
            fontsize=10,
            color="#b71c1c",
            transform=ax.transAxes,
        )
        return fig
    ax.bar(k - 0.2, at_c, width=0.4, label="at the contracted posture")
    ax.bar(k + 0.2, along, width=0.4, label="smallest along the extension")
    ax.axhline(0, color="tab:red", lw=1, label="180° (singular)")
    ax.set_xlabel(f"segment k (1 = base, {design.n} = the tip links)")
    ax.set_ylabel("margin to 180° (deg)")
    ax.set_xticks(k)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return fig


#: The word of each verdict inside a sweep map's cell (short, so that it stays in its cell);
#: the colour bar and the notes under the map give the full names.
CELL_WORDS = {
    "extends": "ok",
    "over_torque": "torque",
    "singular": "180°",
    "no_equilibrium": "locks",
    "overstressed": "part",
}
#: One colour per verdict, in the order of VERDICTS (overstressed last).
VERDICT_COLOURS = ["#4caf50", "#ff9800", "#9c27b0", "#e53935", "#795548"]


def _cell_edges(values) -> np.ndarray:
    """Edges of map cells centred on ``values`` (uneven spacing kept): midpoints between
    neighbours, and half a neighbour's spacing beyond the ends."""
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        step = max(abs(v[0]) * 0.1, 1.0)
        return np.array([v[0] - step / 2, v[0] + step / 2])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def sweep_figure(sweep, quantity: str):
    """Heat maps over contracted angle × clearance, one panel per payload.

    Cells sit at their real clearance and angle (uneven spacing shows); the lock boundary is
    drawn where it lies within the map, and a strip right of the map says how far it lies
    where it is beyond; the torque map marks the motors' limit; the notes under the map say
    what each verdict shown means.

    ``quantity``: ``verdict``, ``mechanism_verdict``, ``peak_torque`` or ``min_margin_deg``.
    """
    import textwrap

    from matplotlib.colors import BoundaryNorm, ListedColormap

    from ..analysis.sweeps import VERDICT_NOTES
    from ..analysis.verdict import VERDICTS

    s = sweep.spec
    angles = np.asarray(s.max_base_angle_deg, dtype=float)
    gaps = np.asarray(s.clearance, dtype=float) * 1e6
    K = len(s.payload)
    verdict_map = quantity in ("verdict", "mechanism_verdict")
    data = getattr(sweep, quantity)
    if data is None:  # a sweep without the strength checks has one verdict
        data = sweep.verdict
    codes = data if verdict_map else sweep.verdict
    allowed = getattr(sweep, "allowed_torque", None)
    seen = {VERDICTS[int(v)] for v in np.unique(codes)}
    notes = [
        f"{CELL_WORDS[n]} = {n}: {VERDICT_NOTES[n]}" if verdict_map else f"{n}: {VERDICT_NOTES[n]}"
        for n in VERDICTS
        if n in seen and (verdict_map or n in ("no_equilibrium", "singular"))
    ]
    if quantity == "peak_torque" and allowed is not None:
        notes.append(f"!: above the motors' {allowed:.4g} N·m: over_torque")
    width = 1.6 + 2.8 * K + 0.3 * len(gaps) * K  # inches
    text = "\n".join(textwrap.fill(n, int(17 * width)) for n in notes)
    note_height = 0.45 + 0.12 * (text.count("\n") + 1 if text else 0)
    height = 4.2 + note_height  # the maps and their axis labels, then the notes
    fig, axes = plt.subplots(1, K, figsize=(width, height), squeeze=False, sharey=True)
    fig.set_label(FIXED_LAYOUT)
    fig.subplots_adjust(
        left=0.75 / width,
        right=1 - 0.3 / width,
        top=1 - 0.6 / height,
        bottom=(note_height + 0.55) / height,
        wspace=0.15,
    )
    if verdict_map:
        cmap = ListedColormap(VERDICT_COLOURS)
        norm = BoundaryNorm(np.arange(len(VERDICTS) + 1) - 0.5, cmap.N)
        label = "verdict" if quantity == "verdict" else "verdict of the mechanism"
    else:
        cmap = "viridis" if quantity == "peak_torque" else "magma"
        finite = data[np.isfinite(data)]
        top = finite.max() if finite.size else 1.0
        if quantity == "peak_torque" and allowed is not None:
            top = max(top, allowed)
        norm = plt.Normalize(finite.min(), top) if finite.size else None
        label = (
            "peak holding torque (N·m)"
            if quantity == "peak_torque"
            else "smallest margin to 180° (deg)"
        )
    x_edges, y_edges = _cell_edges(gaps), _cell_edges(angles)
    image = None
    for k in range(K):
        ax = axes[0, k]
        image = ax.pcolormesh(x_edges, y_edges, data[:, :, k], cmap=cmap, norm=norm)
        ax.set_xticks(gaps, [f"{g:g}" for g in gaps], fontsize=7)
        ax.set_yticks(angles, [f"{a:g}" for a in angles], fontsize=7)
        ax.set_xlabel("joint clearance Ga (µm)", fontsize=8)
        ax.set_title(f"payload {s.payload[k]:g} kg", fontsize=9)
        for a in range(len(angles)):
            for c in range(len(gaps)):
                name = VERDICTS[int(codes[a, c, k])]
                v = data[a, c, k]
                locked = name in ("no_equilibrium", "singular")
                if verdict_map:
                    words = CELL_WORDS[name]
                else:
                    words = "locks" if locked else "–" if not np.isfinite(v) else f"{v:.1f}"
                    if quantity == "peak_torque" and allowed is not None and v > allowed:
                        words += "!"
                ax.text(
                    gaps[c],
                    angles[a],
                    words,
                    ha="center",
                    va="center",
                    fontsize=6,
                    color="#b71c1c" if locked and not verdict_map else _ink(image, v),
                    clip_on=True,
                )
        _draw_lock_boundary(ax, sweep, k, x_edges, angles)
    axes[0, 0].set_ylabel("contracted base-link angle (deg)", fontsize=8)
    if verdict_map:
        cbar = fig.colorbar(image, ax=axes.ravel().tolist(), ticks=range(len(VERDICTS)))
        cbar.ax.set_yticklabels(VERDICTS, fontsize=7)
    else:
        cbar = fig.colorbar(image, ax=axes.ravel().tolist())
        cbar.set_label(label, fontsize=8)
        if quantity == "peak_torque" and allowed is not None:
            cbar.ax.axhline(allowed, color="tab:red", lw=2)
            cbar.ax.text(
                -0.1,
                allowed,
                f"limit {allowed:.4g} ",
                color="tab:red",
                fontsize=6.5,
                va="center",
                ha="right",
                transform=cbar.ax.get_yaxis_transform(),
            )
    handles, names = axes[0, 0].get_legend_handles_labels()
    if handles:  # under the maps, never over a row
        fig.legend(
            handles,
            names,
            loc="upper left",
            bbox_to_anchor=(0.5 / width, note_height / height),
            fontsize=7,
            frameon=False,
            borderaxespad=0,
        )
    if text:
        fig.text(0.5 / width, (note_height - 0.28) / height, text, fontsize=6.5, va="top")
    strength = "strength checks included" if s.safety else "the mechanism alone"
    if quantity == "mechanism_verdict":
        strength = "the mechanism alone"
    fig.suptitle(
        f"{sweep.design}: {label} over contracted angle × clearance × payload ({s.model} model, "
        f"{s.points} postures a path, {strength})",
        fontsize=9,
    )
    return fig


def _ink(image, value) -> str:
    """Black or white, whichever reads on the colour ``image`` gives ``value``."""
    if not np.isfinite(value):
        return "black"
    r, g, b, _ = image.cmap(image.norm(value))
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.55 else "white"


def _draw_lock_boundary(ax, sweep, k: int, x_edges: np.ndarray, angles: np.ndarray) -> None:
    """The critical clearance against the contracted angle (payload k), in the map's own
    units: cells right of the line lock (the boundary is located by continuation, not read off
    the cells). Where it lies beyond the swept clearances, a blank strip right of the map says
    how far, instead of a line pinned to the map's edge."""
    ga = getattr(sweep, "critical_clearance", None)
    if ga is None:
        return
    um = ga[:, k] * 1e6
    low, high = x_edges[0], x_edges[-1]
    inside = np.isfinite(um) & (um >= low) & (um <= high)
    ax.plot(
        np.where(inside, um, np.nan),
        angles,
        color="#00e5ff",
        lw=1.6,
        marker="o",
        ms=3,
        label="lock boundary: the critical clearance, located by continuation (cells to its "
        "right lock at the contracted posture; → beyond the map: how far, µm)",
    )
    beyond = ~inside & ~(um < low)
    if not beyond.any():
        ax.set_xlim(low, high)
        return
    strip = 0.9 * (x_edges[-1] - x_edges[-2]) if len(x_edges) > 2 else 0.5 * (high - low)
    for a in np.flatnonzero(beyond):
        words = "> 1 mm" if not np.isfinite(um[a]) else f"{um[a]:.4g}"
        ax.text(
            high + 0.05 * strip,
            angles[a],
            "→ " + words,
            fontsize=5.5,
            color="#00838f",
            va="center",
            ha="left",
        )
    ax.axvline(high, color="0.3", lw=0.8)
    ax.set_xlim(low, high + strip)


def critical_mode_figure(design: ScissorDesign, value, title: str | None = None):
    """The frame at a located critical state (a :class:`mera.analysis.critical.CriticalValue`),
    grey, with its critical mode added (red, its largest node motion scaled to a fifth of the
    frame's height there): the shape in which the frame snaps, and the segment that leads it."""
    nodes, mode, link = value.nodes, value.mode_nodes, value.node_link
    extent = np.ptp(nodes, axis=0)
    fig, ax = plt.subplots(
        figsize=(6.5, max(3.0, min(8.0, 6.5 * extent[1] / max(extent[0], 1e-9) + 1.5)))
    )
    size = float(np.abs(mode).max()) if mode is not None else 0.0
    scale = 0.2 * extent[1] / size if size > 0 else 0.0
    for k in np.unique(link):
        on = np.flatnonzero(link == k)  # a link's nodes are stored in order along it
        ax.plot(
            nodes[on, 0],
            nodes[on, 1],
            color="0.6",
            lw=2.2,
            solid_capstyle="round",
            label="at the critical state" if k == 0 else None,
        )
        moved = nodes[on] + scale * mode[on]
        if scale > 0:
            ax.plot(
                moved[:, 0],
                moved[:, 1],
                color="tab:red",
                lw=1.2,
                label="+ critical mode (scaled)" if k == 0 else None,
            )
    ax.plot(0, 0, marker="s", color="k", ms=7, label="base shaft O")
    seg = value.mode_segment
    ax.set_title(
        title
        or (f"critical {value.vary}: {value.kind}" + (f", led by segment {seg}" if seg else "")),
        fontsize=10,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return fig


def calibration_figure(result):
    """Residuals of a calibration (:class:`mera.calibration.CalibrationResult`): the miss of
    every measured point before and after the fit by row (left, log scale), and the fitted
    residuals' x and y against the base angle with the +-2 sigma band (right)."""
    data = result.data
    before = np.linalg.norm(result.residuals_before, axis=-1) * 1e3
    after = np.linalg.norm(result.residuals_after, axis=-1) * 1e3
    rows = np.arange(1, len(data) + 1)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, name in enumerate(data.points):
        ax1.plot(
            rows, before[:, k], "o", mfc="none", color=f"C{k}", label=f"{name}, starting design"
        )
        ax1.plot(rows, after[:, k], "o", color=f"C{k}", label=f"{name}, calibrated")
    ax1.set_yscale("log")
    ax1.set_xlabel("measurement row")
    ax1.set_ylabel("|model − measured| (mm)")
    ax1.set_title(f"RMS {result.rms_before * 1e3:.3g} → {result.rms_after * 1e3:.3g} mm")
    ax1.legend(fontsize=7)
    delta = np.degrees(data.q2 - data.q1)
    for k, name in enumerate(data.points):
        for axis, marker in ((0, "o"), (1, "s")):
            ax2.plot(
                delta,
                result.residuals_after[:, k, axis] * 1e3,
                marker,
                ms=4,
                color=f"C{k}",
                alpha=0.8 if axis else 0.5,
                label=f"{name} {'xy'[axis]}",
            )
    sigma = result.sigma_estimated if result.sigma is None else float(np.median(result.sigma))
    ax2.axhspan(
        -2e3 * sigma,
        2e3 * sigma,
        color="0.9",
        zorder=0,
        label=f"±2σ ({'estimated' if result.sigma is None else 'sigma_m'})",
    )
    ax2.axhline(0, color="0.5", lw=0.8)
    ax2.set_xlabel("base angle Δ = q2 − q1 (deg, readings)")
    ax2.set_ylabel("calibrated residual (mm)")
    ax2.set_title("residuals after the fit")
    ax2.legend(fontsize=7)
    fitted = ", ".join(p.name for p in result.parameters)
    fig.suptitle(
        f"{result.initial_design.name}: calibration of {fitted} "
        f"({result.model} model, {len(data)} rows)"
    )
    fig.tight_layout()
    fig.set_label(FIXED_LAYOUT)  # laid out: saved without a second drawing
    return fig


def modes_figure(modes, index: int = 0, count: int = 3, title: str = ""):
    """The first ``count`` mode shapes of one posture of a
    :class:`mera.deformation.modes.Modes`: the equilibrium (grey) and the mode, scaled so that
    its largest joint moves a tenth of the frame's size, each way (blue, orange).

    Parameters
    ----------
    modes : mera.deformation.modes.Modes
        The frequencies and shapes.
    index : int, optional
        The posture of the batch.
    count : int, optional
        How many modes (panels).
    title : str, optional
        The figure's title (the design, posture and loads).

    Returns
    -------
    matplotlib.figure.Figure
    """
    nodes = modes.nodes[index]
    elements = modes.frame.elements
    size = float(np.nanmax(np.ptp(nodes, axis=0)))
    count = min(count, modes.frequencies_hz.shape[1])
    fig, axes = plt.subplots(1, count, figsize=(4.2 * count, 5.2), squeeze=False)
    for k, ax in enumerate(axes[0]):
        shape = modes.shapes[index, k].reshape(-1, 3)[:, :2]
        largest = float(np.abs(shape).max())
        scale = 0.1 * size / largest if largest > 0 else 0.0
        for seg in nodes[elements]:
            ax.plot(seg[:, 0], seg[:, 1], color="0.75", lw=2.5, solid_capstyle="round")
        for sign, color in ((1.0, "tab:blue"), (-1.0, "tab:orange")):
            moved = nodes + sign * scale * shape
            for seg in moved[elements]:
                ax.plot(seg[:, 0], seg[:, 1], color=color, lw=1.1)
        ax.plot(0, 0, marker="s", color="k", ms=6)
        f = modes.frequencies_hz[index, k]
        ax.set_title(f"mode {k + 1}: {f:.4g} Hz" if np.isfinite(f) else f"mode {k + 1}: —")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("y (m)")
    fig.suptitle(title + "\n(equilibrium grey; each mode both ways, largest joint at 10 % of size)")
    fig.tight_layout()
    fig.set_label(FIXED_LAYOUT)  # laid out: saved without a second drawing
    return fig


def frequency_figure(angles_deg, curves: dict, title: str = ""):
    """The first natural frequency along the extension: ``curves`` label -> (n,) Hz (NaN where
    the frame has no stable equilibrium) against the contracted angle ``angles_deg`` (n,)."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, values in curves.items():
        values = np.asarray(values, dtype=float)
        line = ax.plot(angles_deg, values, marker="o", ms=3, label=label)[0]
        missing = ~np.isfinite(values)
        if missing.any():
            ax.plot(
                np.asarray(angles_deg)[missing],
                np.zeros(int(missing.sum())),
                "x",
                color=line.get_color(),
                label=f"{label}: no equilibrium (locks)",
            )
    ax.set_xlabel("base angle Δ = q2 − q1 (deg; 180° is singular)")
    ax.set_ylabel("first natural frequency (Hz)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    fig.set_label(FIXED_LAYOUT)  # laid out: saved without a second drawing
    return fig


def strength_figure(paths, safety: float | None = None):
    """The utilisation of every link and pin along the extension, one panel per path.

    ``paths`` are :class:`mera.analysis.strength.PathStrength` results (one per load). Each
    line is one part's largest utilisation (demand over capacity, :mod:`mera.strength`): the
    links' stress or buckling, the pins' shear, wall or bearing rating. The dashed line is
    1 / the required safety factor: above it a part is overstressed. Postures without an
    equilibrium are shaded and have no value."""
    from matplotlib import colormaps
    from matplotlib.ticker import LogLocator, NullFormatter

    paths = list(paths)
    fig, axes = plt.subplots(
        len(paths), 2, figsize=(10, 3.6 * len(paths)), squeeze=False, sharey=True
    )
    for row, path in zip(axes, paths, strict=True):
        result = path.result
        delta = np.degrees(path.base_angle)
        factor = result.safety if safety is None else safety
        for ax, names, values, what in (
            (row[0], result.forces.links, result.link_utilization, "links (stress, buckling)"),
            (row[1], result.forces.pins, result.pin_utilization, "pins (shear, wall, bearing)"),
        ):
            colours = colormaps["viridis"](np.linspace(0, 0.9, len(names)))
            peak = np.nanmax(np.where(np.isfinite(values), values, -np.inf), axis=0)
            top = set(np.argsort(-peak)[:3])
            for i, name in enumerate(names):
                ax.plot(
                    delta,
                    values[:, i],
                    color=colours[i],
                    lw=1.6 if i in top else 0.8,
                    label=name if i in top else None,
                )
            ax.axhline(
                1.0 / factor, color="tab:red", ls="--", lw=1, label=f"1 / safety factor {factor:g}"
            )
            # the postures without an equilibrium, shaded: one collection (a line each took
            # half a second to draw when a whole path locks)
            ax.vlines(
                delta[~path.evaluated],
                0,
                1,
                transform=ax.get_xaxis_transform(),
                color="tab:red",
                alpha=0.12,
                lw=4,
            )
            ax.set_yscale("log")
            # minor ticks at 2 and 5 of each decade only, unlabelled: the parts span five
            # decades, and matplotlib's eight a decade cost 0.5 s of the figure's 1.4 s
            ax.yaxis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.set_title(f"{what}, {describe_load(path.load)}", fontsize=9)
            ax.set_xlabel("base-link angle Δ = q2 − q1 (deg), contracted → extended")
            ax.invert_xaxis()
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
        row[0].set_ylabel("utilisation (demand / capacity)")
    first = paths[0]
    fig.suptitle(
        f"{first.design.name}: utilisation along the extension, {first.model} model, "
        f"clearance {describe_clearance(first.clearance)}, {len(first.q1)} postures",
        fontsize=10,
    )
    fig.tight_layout()
    fig.set_label(FIXED_LAYOUT)  # laid out: saved without a second drawing
    return fig


def tornado_figure(panels, title: str = ""):
    """Tornado charts: per critical value, its largest elasticities (per cent per per cent).

    ``panels``: (label, list of :class:`mera.analysis.sensitivity.Sensitivity`, largest
    first), one panel each; a bar to the right raises the critical value."""
    fig, axes = plt.subplots(1, len(panels), figsize=(3.9 * len(panels) + 0.6, 3.2), squeeze=False)
    for ax, (label, ranked) in zip(axes[0], panels, strict=True):
        names = [s.name.replace("_", " ") for s in ranked][::-1]
        values = np.array([s.elasticity for s in ranked][::-1])
        ax.barh(names, values, color=np.where(values >= 0, "tab:blue", "tab:orange"))
        ax.axvline(0, color="k", lw=0.8)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("elasticity (% per %)")
        ax.tick_params(axis="y", labelsize=8)
        ax.grid(alpha=0.3, axis="x")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
