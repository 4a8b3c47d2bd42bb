"""The arm tab's controls and views (Dash components; no callbacks here)."""

from __future__ import annotations


import numpy as np
from dash import dcc, html

from ...arm.view3d import arm_view3d
from .context import APPROACHES, FRAME_MS, stowed
from .figures import side_view


def _field(fid: str, label: str, value: str) -> html.Div:
    return html.Div(
        className="field",
        children=[
            html.Label(label, htmlFor=f"in-{fid}"),
            dcc.Input(id=f"in-{fid}", type="text", value=value, debounce=0.3),
        ],
    )


def layout(context) -> html.Div:
    sc, arm, source = context
    if sc is None:
        return html.Div(
            id="arm-tab",
            className="main",
            children=html.Div(f"arm tab unavailable: {source}", className="error"),
        )
    target = sc.target.point if sc.target is not None else (1.0, 0.0, 1.5)
    approach = sc.target.approach if sc.target is not None else "any"
    approach = approach if isinstance(approach, str) and approach in APPROACHES else "any"
    obstacles = ", ".join(sc.obstacle_names) or "none"
    controls = html.Div(
        className="controls",
        children=[
            html.H3("Scene"),
            html.Div(
                f"{sc.name} ({source}); arm {arm.name}; obstacles: {obstacles}; required "
                f"clearance {sc.margin * 1e3:g} mm",
                className="note",
            ),
            dcc.Checklist(
                id="in-arm-layer1",
                value=[],
                options=[
                    {
                        "label": " layer 1: the design of the Designer tab (else the "
                        f"arm's own, {arm.layer1.scissor.name})",
                        "value": "designer",
                    }
                ],
            ),
            html.Div(id="arm-layer1-note", className="note"),
            html.H3("Target (world frame, m)"),
            _field("tx", "X", f"{target[0]:g}"),
            _field("ty", "Y", f"{target[1]:g}"),
            _field("tz", "Z (height above the floor)", f"{target[2]:g}"),
            html.Div(
                className="field",
                children=[
                    html.Label("approach", htmlFor="in-approach"),
                    dcc.Dropdown(
                        id="in-approach",
                        options=list(APPROACHES),
                        value=approach,
                        clearable=False,
                        searchable=False,
                    ),
                ],
            ),
            html.Div(
                "or click on the side view: the target goes to that point of the arm plane shown",
                className="note",
            ),
            html.Div(id="err-target", className="error"),
            html.H3("IK solutions (ranked)"),
            dcc.RadioItems(
                id="in-solution", options=[], value=None, labelStyle={"display": "block"}
            ),
            html.Div(
                style={"marginTop": "8px"},
                children=[
                    html.Button("Plan and play the motion", id="plan-btn"),
                    html.Button("Replay", id="replay-btn", style={"marginLeft": "6px"}),
                ],
            ),
            html.Div(id="plan-status", className="status"),
            html.Div(id="err-plan", className="error"),
        ],
    )
    views = html.Div(
        className="views",
        children=[
            html.Div(
                className="card",
                children=[
                    dcc.Graph(
                        id="fig-arm",
                        style={"height": "700px"},
                        config={"displaylogo": False},
                        figure=side_view(arm, sc, stowed(arm), target, note="stowed"),
                    ),
                ],
            ),
            html.Div(
                className="card",
                children=[
                    dcc.Graph(
                        id="fig-arm-3d",
                        style={"height": "600px"},
                        config={"displaylogo": False},
                        figure=arm_view3d(arm, stowed(arm), sc, target, note="stowed"),
                    ),
                ],
            ),
            html.Div(id="ik-table", className="readout"),
            html.Div(id="play-status", className="note"),
        ],
    )
    return html.Div(
        id="arm-tab",
        className="main",
        children=[
            controls,
            views,
            dcc.Store(id="arm-layer1", data=None),
            dcc.Store(id="arm-solutions", data=None),
            dcc.Store(id="arm-plan", data=None),
            dcc.Store(id="arm-shown", data=stowed(arm).tolist()),
            dcc.Interval(
                id="arm-interval", interval=FRAME_MS, disabled=True, n_intervals=0, max_intervals=-1
            ),
        ],
    )


def solutions_table(sol) -> html.Table:
    head = [
        "#",
        "yaw",
        "layer 1 q1, q2",
        "layer 2 q1, q2",
        "clearance (mm)",
        "torque margin (%)",
        "singularity margin (deg)",
        "travel (deg)",
        "score",
    ]
    rows = [html.Tr([html.Th(h) for h in head])]
    for i, q in enumerate(np.degrees(sol.joints)):
        rows.append(
            html.Tr(
                [
                    html.Td(str(i + 1)),
                    html.Td(f"{q[0]:.1f}°"),
                    html.Td(f"{q[1]:.1f}°, {q[2]:.1f}°"),
                    html.Td(f"{q[3]:.1f}°, {q[4]:.1f}°"),
                    html.Td(f"{sol.clearance[i] * 1e3:.0f}"),
                    html.Td(f"{sol.torque_margin[i] * 100:.1f}"),
                    html.Td(f"{np.degrees(sol.singularity_margin[i].min()):.1f}"),
                    html.Td(f"{np.degrees(sol.travel[i]):.0f}"),
                    html.Td(f"{sol.score[i]:.2f}"),
                ]
            )
        )
    return html.Table(rows, id="ik-solutions")
