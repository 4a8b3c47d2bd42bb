"""The arm tab: MERA in a scene (side view in the arm plane), a target, the ranked IK
solutions, and a planned motion played back in the view.

Every number comes from :mod:`mera.arm` (:func:`~mera.arm.scene.load_scene`,
:func:`~mera.arm.kinematics.arm_fk`, :func:`~mera.arm.ik.solve_arm_ik`,
:func:`~mera.arm.planning.plan_motion`, :func:`~mera.arm.trajectory.time_parametrize`); this
module draws them. Bounded work per request: the IK uses mera's default sampling (200 lengths,
48 approach angles for ``any``); one motion is planned at a time, with at most
:data:`PLAN_TIME` s per attempt and :data:`PLAN_ATTEMPTS` attempts; the playback is at most
:data:`MAX_FRAMES` frames, each one forward-kinematics call.
"""

from __future__ import annotations

import logging
import math
import threading
from pathlib import Path

import numpy as np
from dash import Input, Output, State, ctx, dcc, html, no_update
from dash.exceptions import PreventUpdate

from ..errors import MeraError
from .guard import (design_of, index_of, joints_of, number_of, plan_of, point_of,
                    solutions_of)
from ..arm.plotting import cylinder_section
from ..arm.view3d import arm_view3d
from ..kinematics import link_polylines

log = logging.getLogger("mera.app")

PLAN_TIME = 5.0  # s per planner attempt
PLAN_ATTEMPTS = 2
MAX_FRAMES = 60
#: IK solutions listed (and accepted back from the page).
SOLUTIONS = 5
#: Largest tool path a page may send back for the playback (points).
MAX_PATH = 5_000
FRAME_MS = 100  # playback interval
APPROACHES = ("down", "up", "horizontal", "any")
LAYER_COLORS = ("#1f77b4", "#ff7f0e")
_plan_lock = threading.Lock()


def default_scene():
    """The pipe-inspection scene shipped in :mod:`mera.examples` (package data, so it is there
    after a plain wheel install)."""
    from ..examples import PIPE_SCENE, example

    return example(PIPE_SCENE)


def load_context(scene: str | None, strict: bool = False):
    """(scene, arm, source text) for ``--scene`` (default: the pipe-inspection example), or
    (None, None, reason) when it cannot be loaded and ``strict`` is False."""
    from importlib.resources import as_file

    from ..arm.scene import load_scene

    try:
        if scene:
            path = Path(scene)
            sc, arm = load_scene(path)
        else:
            with as_file(default_scene()) as packaged:
                sc, arm = load_scene(packaged)
            return sc, arm, f"mera's example {packaged.name}"
    except MeraError as err:
        if strict:
            raise MeraError(f"--scene: {err}") from None
        return None, None, str(err)
    except Exception as err:  # noqa: BLE001  (the arm package is optional for the designer)
        if strict:
            raise
        log.exception("arm tab")
        return None, None, f"{type(err).__name__}: {err}"
    try:
        shown = str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        shown = path.name
    return sc, arm, shown


def _joint_names():
    from ..arm.kinematics import JOINT_NAMES

    return JOINT_NAMES


def stowed(arm) -> np.ndarray:
    return np.array([arm.stowed_joints[k] for k in _joint_names()])


# ---- drawing -------------------------------------------------------------------------------
def _plane(state, pts: np.ndarray) -> np.ndarray:
    """World points -> (r, Z) in the arm plane of a single posture (Z: height above floor)."""
    o, r = state.frame.origin, state.frame.r
    pts = np.asarray(pts, dtype=float)
    return np.stack([(pts - o) @ r, pts[..., 2]], axis=-1)


def _xy(lines, dz: float = 0.0) -> tuple[list, list]:
    xs, ys = [], []
    for line in lines:
        xs += [*np.asarray(line)[:, 0].tolist(), None]
        ys += [*(np.asarray(line)[:, 1] + dz).tolist(), None]
    return xs, ys


def _rect(p: np.ndarray) -> tuple[list, list]:
    x0, x1, y0, y1 = p[:, 0].min(), p[:, 0].max(), p[:, 1].min(), p[:, 1].max()
    return [x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0]


def view_ranges(arm) -> tuple[list[float], list[float]]:
    reach = (arm.layer1.scissor.total_length + arm.mount.offset
             + arm.layer2.scissor.total_length)
    return [-0.9, reach * 0.85], [-0.05, arm.table.shaft_height + reach * 0.8]


def side_view(arm, scene, joints, target=None, path=None, note: str = "") -> dict:
    """The side view (arm plane) of one posture as a plotly figure dict."""
    from ..arm.kinematics import arm_fk
    from ..arm.scene import layer_hull, table_body, vehicle_body

    q = np.asarray(joints, dtype=float)
    st = arm_fk(arm, q, scene.pose)
    shaft = arm.table.shaft_height
    xr, yr = view_ranges(arm)
    data: list[dict] = []
    # a transparent grid that turns a click anywhere in the view into a point
    gx = np.linspace(xr[0], xr[1], 90)
    gy = np.linspace(yr[0], yr[1], 90)
    data.append({"type": "heatmap", "x": gx.tolist(), "y": gy.tolist(),
                 "z": np.zeros((len(gy), len(gx))).tolist(), "opacity": 0, "showscale": False,
                 "hoverinfo": "none", "name": "click to pick a target", "showlegend": False})
    for body, colour, name in ((vehicle_body(arm, scene.pose), "#9e9e9e", "vehicle"),
                               (table_body(arm, scene.pose), "#546e7a", "table")):
        x, y = _rect(_plane(st, body.vertices))
        data.append({"type": "scatter", "x": x, "y": y, "fill": "toself", "mode": "lines",
                     "line": {"color": colour, "width": 1}, "name": name, "hoverinfo": "name"})
    for plane in scene.planes:
        nrm, pt = np.asarray(plane.normal, float), np.asarray(plane.point, float)
        nr, nz = float(nrm @ st.frame.r), float(nrm[2])
        c = float(nrm @ (pt - st.frame.origin)) + nz * shaft  # nr r + nz Z = c
        if abs(nz) >= abs(nr):
            x = list(xr)
            y = [(c - nr * v) / nz for v in x]
        else:
            y = list(yr)
            x = [(c - nz * v) / nr for v in y]
        data.append({"type": "scatter", "x": x, "y": y, "mode": "lines", "name": plane.name,
                     "line": {"color": "#212121", "width": 3}, "hoverinfo": "name"})
    for cyl in scene.cylinders:
        sec = cylinder_section(st, cyl)
        if sec is not None:
            data.append({"type": "scatter", "x": sec[:, 0].tolist(), "y": sec[:, 1].tolist(),
                         "fill": "toself", "mode": "lines", "name": cyl.name,
                         "line": {"color": "#2e7d32"}, "fillcolor": "rgba(46,125,50,0.45)",
                         "hoverinfo": "name"})
    for box in scene.boxes:
        from ..arm import geometry as geo

        yaw = math.radians(box.yaw_deg)
        rot = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0],
                        [0, 0, 1.0]])
        poly = geo.box_polytope(np.asarray(box.center, float), box.size, rot)
        x, y = _rect(_plane(st, poly.vertices))
        data.append({"type": "scatter", "x": x, "y": y, "fill": "toself", "mode": "lines",
                     "name": f"{box.name} (projected)", "line": {"color": "#795548"},
                     "hoverinfo": "name"})
    pl = st.planar
    hulls = (layer_hull(arm.layer1.scissor, q[1], q[2]),
             layer_hull(arm.layer2.scissor, pl.Q1, pl.Q2, pl.O2))
    for k, (jp, hull) in enumerate(zip((st.layer1, st.layer2), hulls)):
        h = np.vstack([hull, hull[:1]])
        data.append({"type": "scatter", "x": h[:, 0].tolist(), "y": (h[:, 1] + shaft).tolist(),
                     "fill": "toself", "mode": "lines", "line": {"width": 0},
                     "fillcolor": "rgba(31,119,180,0.12)" if k == 0 else "rgba(255,127,14,0.15)",
                     "name": f"layer {k + 1} envelope", "hoverinfo": "skip"})
        x, y = _xy(link_polylines(jp), shaft)
        data.append({"type": "scatter", "x": x, "y": y, "mode": "lines",
                     "line": {"color": LAYER_COLORS[k], "width": 2},
                     "name": f"layer {k + 1} ({arm.layers[k].scissor.name})",
                     "hoverinfo": "skip"})
    b = np.array([pl.tip1, pl.O2])
    data.append({"type": "scatter", "x": b[:, 0].tolist(), "y": (b[:, 1] + shaft).tolist(),
                 "mode": "lines", "line": {"color": "#000", "width": 4}, "name": "bracket"})
    from ..arm.scene import tool_outline

    body = tool_outline(arm, st)
    data.append({"type": "scatter", "x": body[:, 0].tolist(), "y": (body[:, 1] + shaft).tolist(),
                 "fill": "toself", "mode": "lines", "line": {"color": "#d62728", "width": 1},
                 "fillcolor": "rgba(214,39,40,0.25)", "name": f"tool ({arm.tool.shape})",
                 "hoverinfo": "name"})
    if path is not None and len(path):
        tool_path = _plane(st, np.asarray(path, float))
        data.append({"type": "scatter", "x": tool_path[:, 0].tolist(),
                     "y": tool_path[:, 1].tolist(), "mode": "lines",
                     "line": {"color": "#d62728", "dash": "dot", "width": 1.5},
                     "name": "planned tool path"})
    tool = pl.tool
    data.append({"type": "scatter", "x": [float(tool[0])], "y": [float(tool[1] + shaft)],
                 "mode": "markers", "marker": {"symbol": "star", "size": 14, "color": "#d62728"},
                 "name": "tool point"})
    if target is not None:
        t = _plane(st, np.asarray(target, float))
        data.append({"type": "scatter", "x": [float(t[0])], "y": [float(t[1])], "mode": "markers",
                     "marker": {"symbol": "x", "size": 13, "color": "#6a1b9a",
                                "line": {"width": 2}}, "name": "target"})
    qd = np.degrees(q)
    load = f"payload {arm.payload.mass:g} kg + tool {arm.end_effector.mass:g} kg"
    title = (f"arm {arm.name} in scene {scene.name}, {load}<br><sup>side view in the arm plane "
             f"(yaw {qd[0]:.1f}°): layer 1 q = ({qd[1]:.1f}°, {qd[2]:.1f}°), layer 2 q = "
             f"({qd[3]:.1f}°, {qd[4]:.1f}°){'; ' + note if note else ''}</sup>")
    layout = {
        "template": "plotly_white", "title": {"text": title, "font": {"size": 13}},
        "margin": {"l": 60, "r": 20, "t": 70, "b": 60}, "clickmode": "event",
        "xaxis": {"title": {"text": "r: along the arm plane from the table axis (m)"},
                  "range": xr, "zeroline": False},
        "yaxis": {"title": {"text": "height above the floor Z (m)"}, "range": yr,
                  "scaleanchor": "x", "scaleratio": 1},
        "legend": {"orientation": "v", "x": 1.01, "y": 1, "font": {"size": 11}},
        "uirevision": "arm",
    }
    return {"data": data, "layout": layout}


def click_to_world(arm, scene, joints, r: float, z: float) -> np.ndarray:
    """A point (r, Z) of the side view of ``joints`` -> world X, Y, Z (m)."""
    from ..arm.kinematics import arm_fk

    st = arm_fk(arm, np.asarray(joints, float), scene.pose)
    return st.frame.origin + r * st.frame.r + (z - arm.table.shaft_height) * st.frame.z


# ---- layout --------------------------------------------------------------------------------
def _field(fid: str, label: str, value: str) -> html.Div:
    return html.Div(className="field", children=[
        html.Label(label, htmlFor=f"in-{fid}"),
        dcc.Input(id=f"in-{fid}", type="text", value=value, debounce=0.3),
    ])


def layout(context) -> html.Div:
    sc, arm, source = context
    if sc is None:
        return html.Div(id="arm-tab", className="main",
                        children=html.Div(f"arm tab unavailable: {source}", className="error"))
    target = sc.target.point if sc.target is not None else (1.0, 0.0, 1.5)
    approach = sc.target.approach if sc.target is not None else "any"
    approach = approach if isinstance(approach, str) and approach in APPROACHES else "any"
    obstacles = ", ".join(sc.obstacle_names) or "none"
    controls = html.Div(className="controls", children=[
        html.H3("Scene"),
        html.Div(f"{sc.name} ({source}); arm {arm.name}; obstacles: {obstacles}; required "
                 f"clearance {sc.margin * 1e3:g} mm", className="note"),
        dcc.Checklist(id="in-arm-layer1", value=[],
                      options=[{"label": " layer 1: the design of the Designer tab (else the "
                                f"arm's own, {arm.layer1.scissor.name})", "value": "designer"}]),
        html.Div(id="arm-layer1-note", className="note"),
        html.H3("Target (world frame, m)"),
        _field("tx", "X", f"{target[0]:g}"),
        _field("ty", "Y", f"{target[1]:g}"),
        _field("tz", "Z (height above the floor)", f"{target[2]:g}"),
        html.Div(className="field", children=[
            html.Label("approach", htmlFor="in-approach"),
            dcc.Dropdown(id="in-approach", options=list(APPROACHES), value=approach,
                         clearable=False, searchable=False),
        ]),
        html.Div("or click on the side view: the target goes to that point of the arm plane "
                 "shown", className="note"),
        html.Div(id="err-target", className="error"),
        html.H3("IK solutions (ranked)"),
        dcc.RadioItems(id="in-solution", options=[], value=None,
                       labelStyle={"display": "block"}),
        html.Div(style={"marginTop": "8px"}, children=[
            html.Button("Plan and play the motion", id="plan-btn"),
            html.Button("Replay", id="replay-btn", style={"marginLeft": "6px"}),
        ]),
        html.Div(id="plan-status", className="status"),
        html.Div(id="err-plan", className="error"),
    ])
    views = html.Div(className="views", children=[
        html.Div(className="card", children=[
            dcc.Graph(id="fig-arm", style={"height": "700px"}, config={"displaylogo": False},
                      figure=side_view(arm, sc, stowed(arm), target, note="stowed")),
        ]),
        html.Div(className="card", children=[
            dcc.Graph(id="fig-arm-3d", style={"height": "600px"}, config={"displaylogo": False},
                      figure=arm_view3d(arm, stowed(arm), sc, target, note="stowed")),
        ]),
        html.Div(id="ik-table", className="readout"),
        html.Div(id="play-status", className="note"),
    ])
    return html.Div(id="arm-tab", className="main", children=[
        controls, views,
        dcc.Store(id="arm-layer1", data=None),
        dcc.Store(id="arm-solutions", data=None),
        dcc.Store(id="arm-plan", data=None),
        dcc.Store(id="arm-shown", data=stowed(arm).tolist()),
        dcc.Interval(id="arm-interval", interval=FRAME_MS, disabled=True, n_intervals=0,
                     max_intervals=-1),
    ])


# ---- callbacks -----------------------------------------------------------------------------
def _target(tx, ty, tz) -> np.ndarray:
    try:
        t = np.array([float(tx), float(ty), float(tz)])
    except (TypeError, ValueError):
        raise MeraError("target: X, Y and Z must be numbers (m)") from None
    if not np.all(np.isfinite(t)) or np.abs(t).max() > 50:
        raise MeraError("target: coordinates must be finite and within 50 m")
    return t


def _solutions_table(sol) -> html.Table:
    head = ["#", "yaw", "layer 1 q1, q2", "layer 2 q1, q2", "clearance (mm)",
            "torque margin (%)", "singularity margin (deg)", "travel (deg)", "score"]
    rows = [html.Tr([html.Th(h) for h in head])]
    for i, q in enumerate(np.degrees(sol.joints)):
        rows.append(html.Tr([
            html.Td(str(i + 1)), html.Td(f"{q[0]:.1f}°"), html.Td(f"{q[1]:.1f}°, {q[2]:.1f}°"),
            html.Td(f"{q[3]:.1f}°, {q[4]:.1f}°"), html.Td(f"{sol.clearance[i] * 1e3:.0f}"),
            html.Td(f"{sol.torque_margin[i] * 100:.1f}"),
            html.Td(f"{np.degrees(sol.singularity_margin[i].min()):.1f}"),
            html.Td(f"{np.degrees(sol.travel[i]):.0f}"), html.Td(f"{sol.score[i]:.2f}"),
        ]))
    return html.Table(rows, id="ik-solutions")


def arm_with_layer1(arm, layer1: dict | None):
    """``arm`` with its layer-1 scissor replaced by the design dict ``layer1`` (None: as it
    is); raises MeraError (DesignError) naming the problem.

    ``layer1`` comes from the page: it must be a table of design keys, validated here
    (:func:`mera.app.guard.design_of`) and handed to the arm as a design object, so that no
    string a page sends is ever taken for a preset name or a file to read."""
    if layer1 is None:
        return arm
    from ..arm.design import arm_from_dict

    design = design_of(layer1, "layer 1")
    data = arm.to_dict()
    data["layer1"] = {**data["layer1"], "design": design}
    return arm_from_dict(data, source="arm with the designer's layer 1")


def register(app, context) -> None:
    sc, base_arm, _ = context
    if sc is None:
        return
    arms: dict[str, object] = {}  # the arms of recent designer designs, by their JSON

    def current(layer1):
        """(arm, stowed posture) of a request: the scene's arm, or it with the designer's
        design as layer 1."""
        key = None if layer1 is None else design_of(layer1, "layer 1").to_toml()
        if key not in arms:
            if len(arms) > 8:
                arms.clear()
            arms[key] = arm_with_layer1(base_arm, layer1)
        a = arms[key]
        return a, stowed(a)

    @app.callback(
        Output("arm-layer1", "data"), Output("arm-layer1-note", "children"),
        Input("in-arm-layer1", "value"), Input("design", "data"),
    )
    def on_layer1(choice, design):
        if not isinstance(choice, list) or "designer" not in choice or not design:
            return None, ""
        try:
            d = design_of(design, "layer 1")
        except MeraError as err:
            return None, f"layer 1 stays the arm's own: {err}"
        return d.to_dict(), f"layer 1 is the designer's {d.name}"

    @app.callback(
        Output("arm-solutions", "data"), Output("in-solution", "options"),
        Output("in-solution", "value"), Output("ik-table", "children"),
        Output("err-target", "children"),
        Input("in-tx", "value"), Input("in-ty", "value"), Input("in-tz", "value"),
        Input("in-approach", "value"), Input("arm-layer1", "data"),
    )
    def on_target(tx, ty, tz, approach, layer1):
        from . import compute
        from ..arm.ik import solve_arm_ik

        try:
            arm, start = current(layer1)
            t = _target(tx, ty, tz)
            approach = approach or "any"
            if not isinstance(approach, str) or approach not in APPROACHES:
                raise MeraError(f"approach: one of {', '.join(APPROACHES)}")
            with compute.slot():
                sol = solve_arm_ik(arm, t, approach, sc, count=SOLUTIONS, start=start)
        except MeraError as err:
            return None, [], None, "", f"no solution: {err}"
        except Exception as err:  # noqa: BLE001  (never crash the server)
            log.exception("IK")
            return None, [], None, "", f"internal error ({type(err).__name__}): {err}"
        options = [{"label": f" #{i + 1}: score {s:.2f}, clearance {c * 1e3:.0f} mm",
                    "value": i} for i, (s, c) in enumerate(zip(sol.score, sol.clearance))]
        data = {"target": t.tolist(), "joints": sol.joints.tolist()}
        return data, options, 0, _solutions_table(sol), ""

    @app.callback(
        Output("in-tx", "value"), Output("in-ty", "value"), Output("in-tz", "value"),
        Input("fig-arm", "clickData"), State("arm-shown", "data"), State("arm-layer1", "data"),
        prevent_initial_call=True,
    )
    def on_click(click, shown, layer1):
        try:
            arm, start = current(layer1)
            point = click["points"][0]
            r, z = number_of(point["x"], "click"), number_of(point["y"], "click")
            shown = start if shown is None else joints_of(shown, "posture shown")
            w = click_to_world(arm, sc, shown, r, z)
            point_of(w.tolist(), "click")
        except (KeyError, IndexError, TypeError, ValueError, MeraError):
            raise PreventUpdate from None
        return f"{w[0]:.3f}", f"{w[1]:.3f}", f"{w[2]:.3f}"

    @app.callback(
        Output("arm-plan", "data"), Output("arm-interval", "disabled"),
        Output("arm-interval", "n_intervals"), Output("plan-status", "children"),
        Output("err-plan", "children"),
        Input("plan-btn", "n_clicks"), State("arm-solutions", "data"),
        State("in-solution", "value"), State("arm-layer1", "data"), prevent_initial_call=True,
        running=[(Output("plan-btn", "disabled"), True, False)],
    )
    def on_plan(n_clicks, solutions, index, layer1):
        from ..arm.planning import plan_motion
        from ..arm.trajectory import time_parametrize

        if not n_clicks:
            raise PreventUpdate
        if not solutions or index is None:
            return no_update, True, 0, "", "pick a reachable target first"
        try:
            solutions = solutions_of(solutions, SOLUTIONS)
            index = index_of(index, len(solutions["joints"]))
            arm, start = current(layer1)
        except MeraError as err:
            return None, True, 0, "", f"no motion: {err}"
        if not _plan_lock.acquire(blocking=False):
            return no_update, no_update, no_update, "", "busy: another motion is being planned"
        try:
            goal = solutions["joints"][index]
            plan = plan_motion(arm, sc, start, goal, time_limit=PLAN_TIME,
                               attempts=PLAN_ATTEMPTS)
            traj = time_parametrize(arm, plan.waypoints)
        except MeraError as err:
            return None, True, 0, "", f"no motion: {err}"
        except Exception as err:  # noqa: BLE001
            log.exception("planning")
            return None, True, 0, "", f"internal error ({type(err).__name__}): {err}"
        finally:
            _plan_lock.release()
        T = traj.duration
        step = max(FRAME_MS / 1000, T / (MAX_FRAMES - 1)) if T > 0 else 1.0
        times = np.append(np.arange(0.0, T, step), T) if T > 0 else np.array([0.0])
        idx = np.clip(np.searchsorted(traj.time, times), 0, len(traj.time) - 1)
        from ..arm.kinematics import arm_fk

        tool = arm_fk(arm, traj.joints, sc.pose).tool
        data = {"time": times.tolist(), "joints": traj.joints[idx].tolist(),
                "tool_path": tool[:: max(1, -(-len(tool) // MAX_PATH))].tolist(),
                "duration": T, "target": solutions["target"].tolist(),
                "speed": step / (FRAME_MS / 1000)}
        status = (f"collision-free motion from stowed to solution #{int(index) + 1}: "
                  f"{T:.2f} s, {len(plan.waypoints)} waypoints, {len(plan.checked)} postures "
                  f"checked every {plan.check_resolution * 1e3:.0f} mm ({plan.planner}); no layer "
                  f"locks (smallest deformed margin "
                  + " / ".join(f"{np.degrees(m):.1f}°" for m in plan.lock_margin)
                  + f", {plan.lock_model} model)")
        return data, False, 0, status, ""

    @app.callback(
        Output("arm-interval", "disabled", allow_duplicate=True),
        Output("arm-interval", "n_intervals", allow_duplicate=True),
        Input("replay-btn", "n_clicks"), State("arm-plan", "data"), prevent_initial_call=True,
    )
    def on_replay(n_clicks, plan):
        if not n_clicks or not plan:
            raise PreventUpdate
        return False, 0

    @app.callback(
        Output("fig-arm", "figure"), Output("fig-arm-3d", "figure"), Output("arm-shown", "data"),
        Output("play-status", "children"),
        Output("arm-interval", "disabled", allow_duplicate=True),
        Input("arm-interval", "n_intervals"), Input("in-solution", "value"),
        Input("arm-solutions", "data"), State("arm-plan", "data"),
        State("arm-interval", "disabled"), State("arm-layer1", "data"),
        prevent_initial_call=True,
    )
    def on_frame(n, index, solutions, plan, disabled, layer1):
        try:
            arm, start = current(layer1)
            # the page's stores, checked before anything is drawn from them (mera.app.guard);
            # what passes is lists of finite numbers, drawn as they are
            if solutions:
                checked = solutions_of(solutions, SOLUTIONS)
                if index is not None:
                    index_of(index, len(checked["joints"]))
            if plan:
                plan_of(plan, MAX_FRAMES + 1, MAX_PATH)
            if n is not None:
                index_of(n, 2**31, "frame")
            target = solutions["target"] if solutions else None
            trigger = ctx.triggered_id
            if trigger == "arm-interval" and plan and not disabled:
                i = min(int(n or 0), len(plan["joints"]) - 1)
                q = plan["joints"][i]
                done = i >= len(plan["joints"]) - 1
                note = (f"t = {plan['time'][i]:.2f} s of {plan['duration']:.2f} s"
                        + (f" (played ×{plan['speed']:.1f})" if plan["speed"] > 1.01 else ""))
                fig = side_view(arm, sc, q, plan["target"], plan["tool_path"], note)
                fig3 = arm_view3d(arm, q, sc, plan["target"], plan["tool_path"], note)
                return fig, fig3, q, ("motion played" if done else "playing: " + note), done
            if solutions and index is not None:
                q = solutions["joints"][int(index)]
                note = f"IK solution #{int(index) + 1}"
                return (side_view(arm, sc, q, target, note=note),
                        arm_view3d(arm, q, sc, target, note=note), q, "", no_update)
            return (side_view(arm, sc, start, target, note="stowed"),
                    arm_view3d(arm, start, sc, target, note="stowed"), start.tolist(), "", no_update)
        except (MeraError, KeyError, IndexError, TypeError, ValueError) as err:
            return no_update, no_update, no_update, f"cannot draw: {err}", True
