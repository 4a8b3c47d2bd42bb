"""The arm tab's side view: MERA in the arm plane, drawn from :mod:`mera.arm`'s own geometry."""

from __future__ import annotations

import math

import numpy as np

from ...arm.plotting import cylinder_section
from ...kinematics import link_polylines
from .context import LAYER_COLORS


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
    reach = arm.layer1.scissor.total_length + arm.mount.offset + arm.layer2.scissor.total_length
    return [-0.9, reach * 0.85], [-0.05, arm.table.shaft_height + reach * 0.8]


def side_view(arm, scene, joints, target=None, path=None, note: str = "") -> dict:
    """The side view (arm plane) of one posture as a plotly figure dict."""
    from ...arm.kinematics import arm_fk
    from ...arm.scene import layer_hull, table_body, vehicle_body

    q = np.asarray(joints, dtype=float)
    st = arm_fk(arm, q, scene.pose)
    shaft = arm.table.shaft_height
    xr, yr = view_ranges(arm)
    data: list[dict] = []
    # a transparent grid that turns a click anywhere in the view into a point
    gx = np.linspace(xr[0], xr[1], 90)
    gy = np.linspace(yr[0], yr[1], 90)
    data.append(
        {
            "type": "heatmap",
            "x": gx.tolist(),
            "y": gy.tolist(),
            "z": np.zeros((len(gy), len(gx))).tolist(),
            "opacity": 0,
            "showscale": False,
            "hoverinfo": "none",
            "name": "click to pick a target",
            "showlegend": False,
        }
    )
    for body, colour, name in (
        (vehicle_body(arm, scene.pose), "#9e9e9e", "vehicle"),
        (table_body(arm, scene.pose), "#546e7a", "table"),
    ):
        x, y = _rect(_plane(st, body.vertices))
        data.append(
            {
                "type": "scatter",
                "x": x,
                "y": y,
                "fill": "toself",
                "mode": "lines",
                "line": {"color": colour, "width": 1},
                "name": name,
                "hoverinfo": "name",
            }
        )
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
        data.append(
            {
                "type": "scatter",
                "x": x,
                "y": y,
                "mode": "lines",
                "name": plane.name,
                "line": {"color": "#212121", "width": 3},
                "hoverinfo": "name",
            }
        )
    for cyl in scene.cylinders:
        sec = cylinder_section(st, cyl)
        if sec is not None:
            data.append(
                {
                    "type": "scatter",
                    "x": sec[:, 0].tolist(),
                    "y": sec[:, 1].tolist(),
                    "fill": "toself",
                    "mode": "lines",
                    "name": cyl.name,
                    "line": {"color": "#2e7d32"},
                    "fillcolor": "rgba(46,125,50,0.45)",
                    "hoverinfo": "name",
                }
            )
    for box in scene.boxes:
        from ...arm import geometry as geo

        yaw = math.radians(box.yaw_deg)
        rot = np.array(
            [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1.0]]
        )
        poly = geo.box_polytope(np.asarray(box.center, float), box.size, rot)
        x, y = _rect(_plane(st, poly.vertices))
        data.append(
            {
                "type": "scatter",
                "x": x,
                "y": y,
                "fill": "toself",
                "mode": "lines",
                "name": f"{box.name} (projected)",
                "line": {"color": "#795548"},
                "hoverinfo": "name",
            }
        )
    pl = st.planar
    hulls = (
        layer_hull(arm.layer1.scissor, q[1], q[2]),
        layer_hull(arm.layer2.scissor, pl.Q1, pl.Q2, pl.O2),
    )
    for k, (jp, hull) in enumerate(zip((st.layer1, st.layer2), hulls, strict=True)):
        h = np.vstack([hull, hull[:1]])
        data.append(
            {
                "type": "scatter",
                "x": h[:, 0].tolist(),
                "y": (h[:, 1] + shaft).tolist(),
                "fill": "toself",
                "mode": "lines",
                "line": {"width": 0},
                "fillcolor": "rgba(31,119,180,0.12)" if k == 0 else "rgba(255,127,14,0.15)",
                "name": f"layer {k + 1} envelope",
                "hoverinfo": "skip",
            }
        )
        x, y = _xy(link_polylines(jp), shaft)
        data.append(
            {
                "type": "scatter",
                "x": x,
                "y": y,
                "mode": "lines",
                "line": {"color": LAYER_COLORS[k], "width": 2},
                "name": f"layer {k + 1} ({arm.layers[k].scissor.name})",
                "hoverinfo": "skip",
            }
        )
    b = np.array([pl.tip1, pl.O2])
    data.append(
        {
            "type": "scatter",
            "x": b[:, 0].tolist(),
            "y": (b[:, 1] + shaft).tolist(),
            "mode": "lines",
            "line": {"color": "#000", "width": 4},
            "name": "bracket",
        }
    )
    from ...arm.scene import tool_outline

    body = tool_outline(arm, st)
    data.append(
        {
            "type": "scatter",
            "x": body[:, 0].tolist(),
            "y": (body[:, 1] + shaft).tolist(),
            "fill": "toself",
            "mode": "lines",
            "line": {"color": "#d62728", "width": 1},
            "fillcolor": "rgba(214,39,40,0.25)",
            "name": f"tool ({arm.tool.shape})",
            "hoverinfo": "name",
        }
    )
    if path is not None and len(path):
        tool_path = _plane(st, np.asarray(path, float))
        data.append(
            {
                "type": "scatter",
                "x": tool_path[:, 0].tolist(),
                "y": tool_path[:, 1].tolist(),
                "mode": "lines",
                "line": {"color": "#d62728", "dash": "dot", "width": 1.5},
                "name": "planned tool path",
            }
        )
    tool = pl.tool
    data.append(
        {
            "type": "scatter",
            "x": [float(tool[0])],
            "y": [float(tool[1] + shaft)],
            "mode": "markers",
            "marker": {"symbol": "star", "size": 14, "color": "#d62728"},
            "name": "tool point",
        }
    )
    if target is not None:
        t = _plane(st, np.asarray(target, float))
        data.append(
            {
                "type": "scatter",
                "x": [float(t[0])],
                "y": [float(t[1])],
                "mode": "markers",
                "marker": {"symbol": "x", "size": 13, "color": "#6a1b9a", "line": {"width": 2}},
                "name": "target",
            }
        )
    qd = np.degrees(q)
    load = f"payload {arm.payload.mass:g} kg + tool {arm.end_effector.mass:g} kg"
    title = (
        f"arm {arm.name} in scene {scene.name}, {load}<br><sup>side view in the arm plane "
        f"(yaw {qd[0]:.1f}°): layer 1 q = ({qd[1]:.1f}°, {qd[2]:.1f}°), layer 2 q = "
        f"({qd[3]:.1f}°, {qd[4]:.1f}°){'; ' + note if note else ''}</sup>"
    )
    layout = {
        "template": "plotly_white",
        "title": {"text": title, "font": {"size": 13}},
        "margin": {"l": 60, "r": 20, "t": 70, "b": 60},
        "clickmode": "event",
        "xaxis": {
            "title": {"text": "r: along the arm plane from the table axis (m)"},
            "range": xr,
            "zeroline": False,
        },
        "yaxis": {
            "title": {"text": "height above the floor Z (m)"},
            "range": yr,
            "scaleanchor": "x",
            "scaleratio": 1,
        },
        "legend": {"orientation": "v", "x": 1.01, "y": 1, "font": {"size": 11}},
        "uirevision": "arm",
    }
    return {"data": data, "layout": layout}


def click_to_world(arm, scene, joints, r: float, z: float) -> np.ndarray:
    """A point (r, Z) of the side view of ``joints`` -> world X, Y, Z (m)."""
    from ...arm.kinematics import arm_fk

    st = arm_fk(arm, np.asarray(joints, float), scene.pose)
    return st.frame.origin + r * st.frame.r + (z - arm.table.shaft_height) * st.frame.z
