"""Plotly figures and the verdict in words, from mera's results (no physics here).

Every figure has labelled axes with units and a title naming the design and the load.
"""

from __future__ import annotations

import html

import math

import numpy as np
import plotly.graph_objects as go

from ...deformation.result import DeformationResult
from ...design import ScissorDesign
from ...kinematics import JointPositions, link_polylines
from ...deformation.clearance import describe as describe_clearance
from ...present.output import describe_load, vector_text

GREY, BLUE, ORANGE, RED = "#9e9e9e", "#1f77b4", "#ff7f0e", "#d62728"
_LAYOUT = dict(
    template="plotly_white",
    margin=dict(l=60, r=20, t=70, b=100),
    font=dict(size=12),
    title_font=dict(size=13),
    legend=dict(orientation="h", yref="container", yanchor="bottom", y=0.01, x=0),
)


#: Characters per title line that a figure's card holds at a 1280 px wide window (the
#: narrower card, the mechanism's, is about 330 px: 13 px text); a title line longer than this
#: was cut off (issue 23).
TITLE_CHARACTERS = 46
#: Likewise for the smaller second lines (<sup>).
NOTE_CHARACTERS = 62
#: px from the figure's top edge to its title's first line (plotly anchors a title at the
#: middle of its first line: less cuts that line).
TITLE_PAD = 18


def figure_title(heading: list[str], notes: list[str] = (), bold: str = "") -> dict:
    """A title that fits its card: ``heading`` pieces joined into lines of at most
    :data:`TITLE_CHARACTERS`, then ``notes`` in small type wrapped at
    :data:`NOTE_CHARACTERS`, then a ``bold`` line (wrapped likewise); plus the top margin
    those lines need, px. The pieces are plain text (escaped here)."""
    import textwrap

    def lines(pieces, width):
        out: list[str] = []
        for piece in pieces:
            out += textwrap.wrap(piece, width) or [""]
        return out

    head = _joined(heading, TITLE_CHARACTERS)
    small = lines([n for n in notes if n], NOTE_CHARACTERS)
    strong = lines([bold], TITLE_CHARACTERS) if bold else []
    text = "<br>".join(html.escape(line) for line in head)
    if small:
        text += "<br><sup>" + "<br>".join(html.escape(line) for line in small) + "</sup>"
    if strong:
        text += "<br><b>" + "<br>".join(html.escape(line) for line in strong) + "</b>"
    top = TITLE_PAD + 14 + 18 * len(head) + 14 * len(small) + 18 * len(strong)
    return {"text": text, "top": top}


def _joined(pieces: list[str], width: int) -> list[str]:
    """Pieces (phrases that should not break) packed into lines of at most ``width``."""
    import textwrap

    out: list[str] = []
    for piece in pieces:
        if out and len(out[-1]) + 2 + len(piece) <= width:
            out[-1] += ", " + piece
        else:
            out += textwrap.wrap(piece, width) or [""]
    return out


def _titled(fig: go.Figure, title: dict, bottom: int = 100) -> None:
    """The layout with ``title`` (:func:`figure_title`) and room for it."""
    fig.update_layout(
        **_LAYOUT | {"margin": dict(l=60, r=20, t=title["top"], b=bottom)},
        # from the top of the figure down, in the top margin sized for its lines
        title=dict(
            text=title["text"], yref="container", y=1.0, yanchor="top", pad=dict(t=TITLE_PAD)
        ),
    )


def _polyline(lines: list[np.ndarray]) -> tuple[list, list]:
    xs, ys = [], []
    for line in lines:
        xs += [*line[:, 0].tolist(), None]
        ys += [*line[:, 1].tolist(), None]
    return xs, ys


def auto_exaggeration(design: ScissorDesign, result: DeformationResult) -> float:
    """A factor of the 1-2-5 series that shows the largest joint displacement as about 8% of
    L (1 when it is already that large)."""
    disp = result.displacements()
    finite = np.isfinite(disp.C)
    biggest = float(np.max(np.abs(disp.C[finite]))) if finite.any() else 0.0
    if biggest <= 0:
        return 1.0
    factor = 0.08 * design.total_length / biggest
    if factor <= 1:
        return 1.0
    decade = 10 ** math.floor(math.log10(factor))
    return float(max(m * decade for m in (1, 2, 5) if m * decade <= factor))


def mechanism_figure(
    design: ScissorDesign,
    result: DeformationResult,
    load,
    exaggeration: float,
    compensation=None,
    note: str = "",
) -> go.Figure:
    """The mechanism at one posture: undeformed (grey) and deformed (blue, exaggerated).

    With ``compensation`` (a :class:`mera.calibration.compensation.CompensatedIK` of this posture's
    rigid tip) it also marks the rigid tip (the target), the deformed tip, and where the deformed
    tip of the compensated command lands (true scale: on the target), and the title says by how much
    the rigid command misses. ``note``: a line for the title (why there is no compensation)."""
    ideal = result.ideal
    disp = result.displacements()
    shown = JointPositions(
        D=ideal.D + exaggeration * disp.D,
        E=ideal.E + exaggeration * disp.E,
        C=ideal.C + exaggeration * disp.C,
    )
    fig = go.Figure()
    x, y = _polyline(link_polylines(ideal))
    fig.add_scatter(
        x=x,
        y=y,
        mode="lines",
        name="undeformed (rigid)",
        line=dict(color=GREY, width=5),
        hoverinfo="skip",
    )
    closed = bool(np.asarray(result.closed))
    failed = int(np.asarray(result.failed_segment))
    if np.isfinite(shown.C).any():
        x, y = _polyline(link_polylines(shown))
        fig.add_scatter(
            x=x,
            y=y,
            mode="lines+markers",
            name=f"deformed, ×{exaggeration:g}",
            line=dict(color=BLUE, width=2),
            marker=dict(size=5),
            connectgaps=False,
        )
    notes: list[str] = []
    if compensation is not None:
        notes += _compensation_markers(fig, ideal, shown, compensation, exaggeration)
    if note:
        notes.append(note)
    tip = result.tip_displacement * 1e3
    q1 = math.atan2(ideal.D[0, 1], ideal.D[0, 0])
    q2 = math.atan2(ideal.E[0, 1], ideal.E[0, 0])
    status = ""
    if not closed:
        status = (
            "no stable equilibrium here: the frame snaps through"
            if failed == 0
            else f"segment {failed} is driven past 180°"
        )
    elif result.model != "nonlinear":  # an answer about the lock only from a model that can lock
        notes.append(f"(the {result.model} model cannot show a lock: the verdict is nonlinear)")
    tip_text = (
        f"tip displacement {vector_text(tip)} mm"
        if np.isfinite(tip).all()
        else "tip displacement: none (no equilibrium)"
    )
    title = figure_title(
        [
            f"{design.name}: mechanism at q1 = {math.degrees(q1):.1f}°",
            f"q2 = {math.degrees(q2):.1f}°",
            describe_load(load),
        ],
        [f"{result.model} model, displacements exaggerated ×{exaggeration:g}", tip_text, *notes],
        status,
    )
    _titled(fig, title)
    fig.update_xaxes(title_text="x (m)", zeroline=True)
    fig.update_yaxes(title_text="y (m)", scaleanchor="x", scaleratio=1)
    return fig


def _compensation_markers(fig, ideal, shown, comp, exaggeration) -> str:
    """The rigid / deformed / compensated tip markers; returns the title's words."""
    target = ideal.tip
    fig.add_scatter(
        x=[float(target[0])],
        y=[float(target[1])],
        mode="markers",
        name="rigid tip (eqs. 1-2): the target",
        marker=dict(symbol="x", size=11, color=GREY),
    )
    if np.isfinite(shown.tip).all():
        fig.add_scatter(
            x=[float(shown.tip[0])],
            y=[float(shown.tip[1])],
            mode="markers",
            name=f"deformed tip, ×{exaggeration:g}",
            marker=dict(symbol="circle", size=9, color=BLUE),
        )
    if comp.status[0] != "ok":
        return ["compensated IK: " + comp.explain(0)]
    landed = comp.deformed_tip[0]
    fig.add_scatter(
        x=[float(landed[0])],
        y=[float(landed[1])],
        mode="markers",
        name="compensated command's deformed tip",  # (short: the legend shares the card)
        marker=dict(symbol="circle-open", size=15, color="#2ca02c", line=dict(width=2)),
    )
    miss = comp.rigid_error[0]
    rigid = (
        f"the rigid command misses by {miss * 1e3:.3g} mm"
        if np.isfinite(miss)
        else "the rigid command locks"
    )
    return [
        rigid,
        f"compensated: q1 = {math.degrees(comp.q1[0]):.2f}°, q2 = {math.degrees(comp.q2[0]):.2f}°,"
        f" its deformed tip (true scale) {_residual_text(comp.residual[0])} from the target",
    ]


def _residual_text(residual_m: float) -> str:
    """How far the compensated tip lands from the target, to the solver's resolution: below
    a micrometre (the Newton tolerance's order, far below the 0.1 mm it is solved to) it is
    "under 1 µm", never a number of nanometres read as a result."""
    if not np.isfinite(residual_m):
        return "—"
    return "under 1 µm" if residual_m < 1e-6 else f"{residual_m * 1e3:.2g} mm"


def torque_figure(design: ScissorDesign, ext: dict, load, current_delta: float | None = None):
    """Holding torques along the vertical extension: rigid (fine curve) and deformed (the
    simulated path), with the motor's continuous torque."""
    run, curve = ext["run"], ext["curve"]
    fig = go.Figure()
    fine = np.degrees(curve.base_angle)
    delta = np.degrees(run.base_angle)
    for i, dash in ((0, "solid"), (1, "dash")):
        fig.add_scatter(
            x=fine,
            y=curve.torque[0, :, i],
            mode="lines",
            name=f"τ{i + 1} rigid",
            line=dict(color=GREY, dash=dash, width=2),
        )
    torque = run.torque
    for i, dash in ((0, "solid"), (1, "dash")):
        fig.add_scatter(
            x=delta,
            y=torque[:, i],
            mode="lines+markers",
            name=f"τ{i + 1} deformed ({run.model}, Ga {describe_clearance(run.clearance)})",
            line=dict(color=BLUE, dash=dash, width=2),
            marker=dict(size=6),
        )
    limit = design.motors.continuous_torque
    if limit is not None:
        for sign in (1, -1):
            fig.add_hline(y=sign * limit, line=dict(color=RED, dash="dot", width=1.5))
        fig.add_scatter(
            x=[None],
            y=[None],
            mode="lines",
            name=f"motor limit ±{limit:g} N·m",
            line=dict(color=RED, dash="dot"),
        )
    unsolved = ~run.solved
    if unsolved.any():
        fig.add_scatter(
            x=delta[unsolved],
            y=np.zeros(int(unsolved.sum())),
            mode="markers",
            name="no equilibrium",
            marker=dict(color=RED, symbol="x", size=11),
        )
    if current_delta is not None:
        fig.add_vline(x=current_delta, line=dict(color=ORANGE, width=1))
    title = figure_title(
        [f"{design.name}: holding torque along the vertical extension", describe_load(load)],
        [f"rigid statics (grey) and deformed frame (blue, {ext['points']} postures)"],
    )
    _titled(fig, title, bottom=140)
    fig.update_xaxes(
        title_text="base-link angle Δ = q2 − q1 (deg): contracted → extended", autorange="reversed"
    )
    fig.update_yaxes(title_text="motor torque (N·m)")
    return fig


def margins_figure(design: ScissorDesign, ext: dict, load, posture_margin=None):
    """Per-segment margin to 180°: at the contracted posture, the smallest along the
    extension, and at the posture shown (if given, deg)."""
    data = ext["verdict"].to_dict()
    segs = data["segments"]
    k = [s["k"] for s in segs]

    def nan(v):
        return float("nan") if v is None else v

    fig = go.Figure()
    fig.add_bar(
        x=k,
        y=[nan(s["margin_contracted_deg"]) for s in segs],
        name="at the contracted posture",
        marker_color=BLUE,
    )
    fig.add_bar(
        x=k,
        y=[nan(s["min_margin_deg"]) for s in segs],
        name="smallest along the extension",
        marker_color=ORANGE,
    )
    if posture_margin is not None:
        fig.add_bar(x=k, y=list(posture_margin), name="at the posture shown", marker_color=GREY)
    fig.add_hline(y=0, line=dict(color=RED, width=1.5))
    title = figure_title(
        [f"{design.name}: segment margins to 180°", describe_load(load)],
        [
            f"clearance {describe_clearance(data['clearance'])}, {data['model']} model; "
            "0° is the singular posture"
        ],
    )
    _titled(fig, title)
    fig.update_layout(barmode="group")
    if all(s["min_margin_deg"] is None for s in segs):  # locked: no branch, no margin
        from ...present.output import lock_sentence

        import textwrap

        fig.add_annotation(
            text="<br>".join(
                html.escape(line)
                for line in textwrap.wrap(f"No margin to show: {lock_sentence(data)}", 60)
            ),
            xref="paper",
            yref="paper",
            x=0.5,
            y=0.5,
            showarrow=False,
            font=dict(color=RED, size=12),
        )
    fig.update_xaxes(
        title_text=f"segment k (1 = base, {design.n} = the tip links)", tickmode="linear", dtick=1
    )
    fig.update_yaxes(title_text="margin to 180° (deg)")
    return fig


def tornado_figure(design: ScissorDesign, found, load) -> go.Figure:
    """The five largest elasticities of one critical value (``found``: the ``(label,
    ranked, method)`` of :func:`mera.app.designer.compute.sensitivity`)."""
    if found is None:
        return empty_figure("no critical value located to rank the design values by")
    label, ranked, method = found
    names = [s.name.replace("_", " ") for s in ranked][::-1]
    values = [s.elasticity for s in ranked][::-1]
    fig = go.Figure()
    fig.add_bar(
        x=values,
        y=names,
        orientation="h",
        marker_color=[BLUE if v >= 0 else ORANGE for v in values],
        hovertemplate="%{y}: %{x:.4f} % per %<extra></extra>",
    )
    fig.add_vline(x=0, line=dict(color="#222", width=1))
    title = figure_title(
        [f"{design.name}: what moves the {label} most", describe_load(load)],
        [f"elasticity: % change per % of the design value ({method}; mera critical --sensitivity)"],
    )
    _titled(fig, title, bottom=60)
    fig.update_layout(showlegend=False)
    fig.update_xaxes(title_text="elasticity (% per %)")
    return fig


def empty_figure(message: str) -> go.Figure:
    fig = go.Figure()
    fig.update_layout(**_LAYOUT, title=dict(text=message))
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return fig


# ---- the verdict in words -------------------------------------------------------------------
VERDICT_STYLE = {
    "extends": ("Extends", "#2e7d32", "✔"),
    "over_torque": ("Over torque", "#ef6c00", "✖"),
    "singular": ("Singular", "#6a1b9a", "✖"),
    "no_equilibrium": ("Locks: no equilibrium", "#c62828", "✖"),
    "overstressed": ("Overstressed", "#6d4c41", "✖"),
}


def strength_readout(ext: dict) -> str:
    """The designer's strength readout: the most loaded part on the verdict's branch, worded
    as `mera singularity` words it (:func:`mera.analysis.strength.strength_line`)."""
    from ...analysis.strength import strength_line

    return strength_line(ext["verdict"].strength)


def verdict_words(design: ScissorDesign, ext: dict, load) -> tuple[str, str, str, str]:
    """(verdict, headline, one sentence a person reads at a glance, colour)."""
    v = ext["verdict"]
    run = v.run
    d = v.to_dict()
    name, colour, mark = VERDICT_STYLE[v.verdict]
    where = ""
    if v.failure_index is not None:
        where = f"at Δ = {math.degrees(run.base_angle[v.failure_index]):.1f}°"
    peak = "no posture solved" if v.peak_torque is None else f"peak {v.peak_torque:.2f} N·m"
    limit = "no motor limit" if v.allowed_torque is None else f"motors {v.allowed_torque:g} N·m"
    margin = (
        ""
        if d["min_margin_deg"] is None
        else f"; smallest margin to 180°: {d['min_margin_deg']:.1f}°"
    )
    lim = design.limits
    if v.verdict == "extends":
        text = (
            f"It extends from Δ = {lim.max_base_angle_deg:g}° to {lim.min_base_angle_deg:g}° "
            f"under {describe_load(load)}: {peak} of {limit}{margin}."
        )
    elif v.verdict == "over_torque":
        i = v.failure_index
        need = float(np.abs(run.torque[i]).max())
        text = (
            f"It cannot hold {where}: it needs {need:.2f} N·m, more than the {limit} "
            f"(continuous){margin}."
        )
    elif v.verdict == "overstressed":
        strength = v.strength or {}
        text = (
            f"{strength.get('limiting')} is overloaded {where} under {describe_load(load)}: "
            f"{strength.get('utilization', float('nan')):.3g} of its capacity, above "
            f"1/{strength.get('required_safety_factor', float('nan')):g} (`mera strength`)."
        )
    elif v.verdict == "singular":
        i = v.failure_index
        opening = run.result.opening_angle[i]
        past = np.flatnonzero(np.nan_to_num(opening, nan=0.0) >= np.pi)
        seg = int(past[0]) + 1 if past.size else int(run.result.failed_segment[i])
        text = f"Segment {seg} is driven to 180° {where}: the motors cannot open it again."
    elif v.locked_at_contracted:
        lock = ext.get("critical_clearance")
        edge = ""
        if lock is not None and lock.critical is not None:
            edge = (
                f" It would hold up to a clearance of {lock.critical * 1e6:.3f} µm (this "
                f"design has {describe_clearance(run.clearance)}; `mera critical`)"
            )
            if lock.mode_segment:
                edge += f"; segment {lock.mode_segment} leads the snap"
            edge += "."
        text = (
            f"No stable equilibrium {where}, the contracted posture: the upper segments "
            f"snap through and the arm locks.{edge}"
        )
    else:
        text = (
            f"No stable equilibrium {where}: the upper segments snap through and the arm "
            f"locks ({peak} on the way there)."
        )
    return v.verdict, f"{mark} {name}", text, colour
