"""A 3D view of the scene and the arm as a plotly figure (a plain dict: ``mera arm show --3d``
writes it as an interactive HTML page, the app's arm tab shows it).

What it draws, in the world frame (X, Y, Z, m): the floor, walls and ceilings (squares of the
view's size), pipes (cylinders of the view's length), boxes, the vehicle and the table, every
scissor link of both layers (as its centre line), the bracket, the tool's collision body, the
tool point, the target and, when given, the planned tool path.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics import link_polylines
from ..present.output import write_text_atomic
from .design import ArmDesign
from .kinematics import arm_fk
from .scene import EMPTY_SCENE, Scene, _yaw_rotation, table_body, tool_body, vehicle_body

LAYER_COLORS = ("#1f77b4", "#ff7f0e")


def _lines(polylines) -> tuple[list, list, list]:
    """x, y, z lists of several polylines, separated by None (one plotly trace)."""
    xs, ys, zs = [], [], []
    for line in polylines:
        for p in line:
            xs.append(float(p[0]))
            ys.append(float(p[1]))
            zs.append(float(p[2]))
        xs.append(None)
        ys.append(None)
        zs.append(None)
    return xs, ys, zs


def _hull(points, name: str, color: str, opacity: float = 0.5) -> dict:
    """A convex body from its points (plotly's convex hull, ``alphahull`` 0)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return {
        "type": "mesh3d",
        "x": p[:, 0].tolist(),
        "y": p[:, 1].tolist(),
        "z": p[:, 2].tolist(),
        "alphahull": 0,
        "color": color,
        "opacity": opacity,
        "name": name,
        "showlegend": True,
        "hoverinfo": "name",
        "flatshading": True,
    }


def _ball_points(center, radius: float, n: int = 8) -> np.ndarray:
    th, ph = np.meshgrid(
        np.linspace(0, 2 * math.pi, 2 * n, endpoint=False),
        np.linspace(-math.pi / 2, math.pi / 2, n),
    )
    d = np.stack([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)], -1).reshape(-1, 3)
    return np.asarray(center, float) + radius * d


def tool_points(arm: ArmDesign, state) -> np.ndarray:
    """Points whose convex hull is the tool's collision body (mera.arm.scene.tool_body)."""
    body = tool_body(arm, state)
    if body.radius > 0:  # a capsule: balls at the ends of its segment
        return np.concatenate([_ball_points(v, body.radius) for v in body.vertices])
    return body.vertices


def view_box(arm: ArmDesign, scene: Scene) -> tuple[np.ndarray, float]:
    """Centre and half size (m) of the region drawn: most of the arm's reach about the
    vehicle, from the floor up."""
    reach = arm.layer1.scissor.total_length + arm.mount.offset + arm.layer2.scissor.total_length
    p = scene.pose
    return np.array([p[0], p[1], 0.5 * (arm.table.shaft_height + 0.8 * reach)]), 0.7 * reach


def _plane_square(point, normal, center, half: float) -> np.ndarray:
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    c = center - ((center - np.asarray(point, float)) @ n) * n
    a = np.cross(n, [0, 0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1.0, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    return np.array(
        [c + half * (sa * a + sb * b) for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    )


def scene_traces(arm: ArmDesign, scene: Scene) -> list[dict]:
    """The obstacles, the vehicle and the table (what does not move with the arm)."""
    center, half = view_box(arm, scene)
    traces = []
    for plane in scene.planes:
        sq = _plane_square(plane.point, plane.normal, center, half)
        traces.append(
            {
                "type": "mesh3d",
                "x": sq[:, 0].tolist(),
                "y": sq[:, 1].tolist(),
                "z": sq[:, 2].tolist(),
                "i": [0, 0],
                "j": [1, 2],
                "k": [2, 3],
                "color": "#9e9e9e",
                "opacity": 0.2,
                "name": plane.name,
                "showlegend": True,
                "hoverinfo": "name",
            }
        )
    for cyl in scene.cylinders:
        c, u = np.asarray(cyl.point, float), np.asarray(cyl.axis, float)
        u = u / np.linalg.norm(u)
        c = c + ((center - c) @ u) * u  # the stretch of pipe nearest the view's centre
        v1 = np.cross(u, [0, 0, 1.0]) if abs(u[2]) < 0.9 else np.cross(u, [1.0, 0, 0])
        v1 /= np.linalg.norm(v1)
        v2 = np.cross(u, v1)
        th, t = np.meshgrid(np.linspace(0, 2 * math.pi, 33), np.linspace(-half, half, 2))
        pts = (
            c
            + t[..., None] * u
            + cyl.radius * (np.cos(th)[..., None] * v1 + np.sin(th)[..., None] * v2)
        )
        traces.append(
            {
                "type": "surface",
                "x": pts[..., 0].tolist(),
                "y": pts[..., 1].tolist(),
                "z": pts[..., 2].tolist(),
                "showscale": False,
                "opacity": 0.6,
                "colorscale": [[0, "#2e7d32"], [1, "#2e7d32"]],
                "name": cyl.name,
                "showlegend": True,
                "hoverinfo": "name",
            }
        )
    from . import geometry as geo

    for box in scene.boxes:
        poly = geo.box_polytope(
            np.asarray(box.center, float), box.size, _yaw_rotation(math.radians(box.yaw_deg))
        )
        traces.append(_hull(poly.vertices, box.name, "#795548", 0.4))
    traces.append(_hull(vehicle_body(arm, scene.pose).vertices, "vehicle", "#9e9e9e", 0.6))
    traces.append(_hull(table_body(arm, scene.pose).vertices, "table", "#546e7a", 0.8))
    return traces


def arm_traces(arm: ArmDesign, scene: Scene, joints) -> list[dict]:
    """Every scissor link of both layers, the bracket, the tool body and the tool point."""
    st = arm_fk(arm, np.asarray(joints, dtype=float), scene.pose)
    traces = []
    for k in (1, 2):
        x, y, z = _lines(link_polylines(st.world(k)))
        traces.append(
            {
                "type": "scatter3d",
                "mode": "lines",
                "x": x,
                "y": y,
                "z": z,
                "line": {"color": LAYER_COLORS[k - 1], "width": 5},
                "name": f"layer {k} ({arm.layers[k - 1].scissor.name}): every link",
                "hoverinfo": "name",
            }
        )
    fr, pl = st.frame, st.planar
    b = np.stack([fr.to_world(pl.tip1), fr.to_world(pl.O2)])
    traces.append(
        {
            "type": "scatter3d",
            "mode": "lines",
            "x": b[:, 0].tolist(),
            "y": b[:, 1].tolist(),
            "z": b[:, 2].tolist(),
            "line": {"color": "#000000", "width": 9},
            "name": "bracket",
        }
    )
    traces.append(_hull(tool_points(arm, st), f"tool ({arm.tool.shape})", "#d62728", 0.5))
    tool = st.tool
    traces.append(
        {
            "type": "scatter3d",
            "mode": "markers",
            "x": [float(tool[0])],
            "y": [float(tool[1])],
            "z": [float(tool[2])],
            "name": "tool point",
            "marker": {"symbol": "diamond", "size": 4, "color": "#d62728"},
        }
    )
    return traces


def arm_view3d(
    arm: ArmDesign, joints, scene: Scene | None = None, target=None, path=None, note: str = ""
) -> dict:
    """The 3D view of one posture (joints (5,), rad) as a plotly figure dict; ``path`` (M, 3)
    the planned tool path (m)."""
    scene = EMPTY_SCENE if scene is None else scene
    data = scene_traces(arm, scene) + arm_traces(arm, scene, joints)
    if path is not None and len(path):
        p = np.asarray(path, dtype=float)
        data.append(
            {
                "type": "scatter3d",
                "mode": "lines",
                "x": p[:, 0].tolist(),
                "y": p[:, 1].tolist(),
                "z": p[:, 2].tolist(),
                "name": "planned tool path",
                "line": {"color": "#d62728", "dash": "dot", "width": 3},
            }
        )
    if target is not None:
        t = np.asarray(target, dtype=float)
        data.append(
            {
                "type": "scatter3d",
                "mode": "markers",
                "x": [float(t[0])],
                "y": [float(t[1])],
                "z": [float(t[2])],
                "name": "target",
                "marker": {"symbol": "x", "size": 6, "color": "#6a1b9a"},
            }
        )
    center, half = view_box(arm, scene)
    rng = [[center[i] - half, center[i] + half] for i in range(2)] + [[0.0, 2 * center[2]]]
    qd = np.degrees(np.asarray(joints, dtype=float))
    load = f"payload {arm.payload.mass:g} kg + tool {arm.end_effector.mass:g} kg"
    title = (
        f"arm {arm.name} in scene {scene.name}, {load}<br><sup>3D view: yaw {qd[0]:.1f}°, "
        f"layer 1 q = ({qd[1]:.1f}°, {qd[2]:.1f}°), layer 2 q = ({qd[3]:.1f}°, {qd[4]:.1f}°)"
        f"{'; ' + note if note else ''}</sup>"
    )

    def axis(label, r):
        return {"title": {"text": label}, "range": r}

    layout = {
        "template": "plotly_white",
        "title": {"text": title, "font": {"size": 13}},
        "margin": {"l": 0, "r": 0, "t": 60, "b": 0},
        "uirevision": "arm3d",
        "legend": {"font": {"size": 11}},
        "scene": {
            "xaxis": axis("X (m)", rng[0]),
            "yaxis": axis("Y (m)", rng[1]),
            "zaxis": axis("Z, height above the floor (m)", rng[2]),
            "camera": {"eye": {"x": 0.45, "y": -1.8, "z": 0.55}},
            "aspectmode": "manual",
            "aspectratio": {"x": 1, "y": 1, "z": (rng[2][1] - rng[2][0]) / (2 * half)},
        },
    }
    return {"data": data, "layout": layout}


def write_view3d_html(fig: dict, path) -> None:
    """The figure as a self-contained interactive HTML page (plotly.js inline), atomically."""
    from ..extras import require

    pio = require("plotly.io", "app", "an interactive .html view")

    write_text_atomic(path, pio.to_html(fig, include_plotlyjs=True, full_html=True, validate=True))
