"""Figures of the arm: a side view in the arm plane and a 3D view, and the motion as a GIF.

Every figure has labelled axes with units and a title naming the arm, the payload and the
scene. Files are written atomically (mera.present.plotting.save_figure; the GIF through a temporary
name in the same folder).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..kinematics import link_polylines
from ..present.output import atomic_path
from ..present.plotting import plt  # (importing mera.present.plotting sets the Agg backend)
from .design import ArmDesign
from .kinematics import ArmState, arm_fk
from .scene import EMPTY_SCENE, Scene, layer_hull

_LAYER_COLORS = ("tab:blue", "tab:orange")


def _title(arm: ArmDesign, scene: Scene, extra: str = "") -> str:
    load = f"payload {arm.payload.mass:g} kg + tool {arm.end_effector.mass:g} kg"
    return f"arm {arm.name}, {load}, scene {scene.name}" + (f"\n{extra}" if extra else "")


def _plane_coords(state: ArmState, pts: np.ndarray, index=()) -> np.ndarray:
    """World points -> (r, z) in the arm plane of posture ``index``."""
    o, r = state.frame.origin[index], state.frame.r[index]
    return np.stack([(pts - o) @ r, pts[..., 2]], axis=-1)


def cylinder_section(state, cyl, index=()):
    """Points of a cylinder's section by the arm plane, in (r, z), or None if parallel."""
    o, n = state.frame.origin[index], state.frame.n[index]
    c, u = np.asarray(cyl.point, float), np.asarray(cyl.axis, float)
    u = u / np.linalg.norm(u)
    nu = float(n @ u)
    if abs(nu) < 1e-6:
        return None
    v1 = np.cross(u, [0, 0, 1.0]) if abs(u[2]) < 0.9 else np.cross(u, [1.0, 0, 0])
    v1 /= np.linalg.norm(v1)
    v2 = np.cross(u, v1)
    th = np.linspace(0, 2 * np.pi, 73)
    ring = cyl.radius * (np.cos(th)[:, None] * v1 + np.sin(th)[:, None] * v2)
    t = -((c - o) @ n + ring @ n) / nu
    pts = c + t[:, None] * u + ring
    return _plane_coords(state, pts, index)


def _draw_side(ax, arm: ArmDesign, scene: Scene, state: ArmState, index=(), ghost=False):
    alpha = 0.25 if ghost else 1.0
    for k, jp in enumerate((state.layer1, state.layer2)):
        for line in link_polylines(jp, index):
            ax.plot(line[:, 0], line[:, 1], color=_LAYER_COLORS[k], lw=1.2, alpha=alpha)
    if not ghost:
        q = state.joints[index]
        pl = state.planar
        hulls = [
            layer_hull(arm.layer1.scissor, q[1], q[2]),
            layer_hull(arm.layer2.scissor, pl.Q1[index], pl.Q2[index], pl.O2[index]),
        ]
        for k, h in enumerate(hulls):
            ax.fill(
                h[:, 0],
                h[:, 1],
                color=_LAYER_COLORS[k],
                alpha=0.12,
                label=f"layer {k + 1} envelope",
            )
        b = np.array([pl.tip1[index], pl.O2[index]])
        ax.plot(b[:, 0], b[:, 1], color="k", lw=3, label="bracket")
        from .scene import tool_outline

        body = tool_outline(arm, state, index)
        ax.fill(
            body[:, 0], body[:, 1], color="tab:red", alpha=0.3, label=f"tool ({arm.tool.shape})"
        )
        tool = pl.tool[index]
        ax.plot(*tool, marker="*", color="tab:red", ms=10, label="tool point")


def _draw_scene_side(ax, arm, scene, state, index=()):
    shaft = arm.table.shaft_height
    # vehicle and table as their side silhouettes (projected on the plane)
    from .scene import table_body, vehicle_body

    for body, color, label in (
        (vehicle_body(arm, scene.pose), "0.6", "vehicle"),
        (table_body(arm, scene.pose), "0.3", "table"),
    ):
        p = _plane_coords(state, body.vertices, index)
        p[:, 1] -= shaft
        ax.fill(
            [p[:, 0].min(), p[:, 0].max(), p[:, 0].max(), p[:, 0].min()],
            [p[:, 1].min(), p[:, 1].min(), p[:, 1].max(), p[:, 1].max()],
            color=color,
            alpha=0.4,
            label=label,
        )
    for plane in scene.planes:
        nrm = np.asarray(plane.normal, float)
        pt = np.asarray(plane.point, float)
        o, r = state.frame.origin[index], state.frame.r[index]
        nr, nz = float(nrm @ r), float(nrm[2])
        c = float(nrm @ (pt - o))  # nr * a + nz * b = c in plane coordinates (b from O1)
        span = np.linspace(-3, 3, 2)
        if abs(nz) >= abs(nr):
            ax.plot(span, (c - nr * span) / nz, color="k", lw=2, label=plane.name)
        else:
            ax.plot((c - nz * span) / nr, span, color="k", lw=2, label=plane.name)
    for cyl in scene.cylinders:
        sec = cylinder_section(state, cyl, index)
        if sec is not None:
            ax.fill(sec[:, 0], sec[:, 1] - shaft, color="tab:green", alpha=0.5, label=cyl.name)
    for box in scene.boxes:
        from .scene import _yaw_rotation
        from . import geometry as geo

        poly = geo.box_polytope(
            np.asarray(box.center, float), box.size, _yaw_rotation(np.radians(box.yaw_deg))
        )
        p = _plane_coords(state, poly.vertices, index)
        ax.fill(
            [p[:, 0].min(), p[:, 0].max(), p[:, 0].max(), p[:, 0].min()],
            [p[:, 1].min() - shaft] * 2 + [p[:, 1].max() - shaft] * 2,
            color="tab:brown",
            alpha=0.3,
            label=f"{box.name} (projected)",
        )


def _side_axes(ax, arm, scene, state, index=(), target=None):
    _draw_scene_side(ax, arm, scene, state, index)
    _draw_side(ax, arm, scene, state, index)
    if target is not None:
        t = _plane_coords(state, np.asarray(target, float), index)
        ax.plot(t[0], t[1] - arm.table.shaft_height, "x", color="tab:red", ms=9, label="target")
    ax.set_xlabel("r, along the arm plane from the table axis (m)")
    # drawn about the layer-1 shaft, read as height above the floor, the scene's Z (as the
    # app's arm view and every scene file give heights: issue 23)
    shaft = arm.table.shaft_height
    height = ax.secondary_yaxis(
        "left",
        functions=(lambda y: y + shaft, lambda z: z - shaft),  # shaft -> floor
    )
    height.set_ylabel("height above the floor Z (m)")
    ax.yaxis.set_visible(False)
    ax.set_aspect("equal", adjustable="box")
    ax.grid(alpha=0.3)


def _set_side_limits(ax, arm, state_all):
    reach = arm.layer1.scissor.total_length + arm.mount.offset + arm.layer2.scissor.total_length
    ax.set_xlim(-0.6, reach * 0.95)
    ax.set_ylim(-arm.table.shaft_height - 0.05, reach * 0.95)


def _draw_3d(ax, arm: ArmDesign, scene: Scene, state: ArmState, index=()):
    for k in (1, 2):
        jp = state.world(k)
        for line in link_polylines(jp, index):
            ax.plot(line[:, 0], line[:, 1], line[:, 2], color=_LAYER_COLORS[k - 1], lw=1.0)
    from .scene import table_body, vehicle_body

    for body, color in (
        (vehicle_body(arm, scene.pose), "0.4"),
        (table_body(arm, scene.pose), "0.2"),
    ):
        v = body.vertices
        for a, b in body.edges:
            ax.plot(*np.stack([v[a], v[b]]).T, color=color, lw=0.8)
    for cyl in scene.cylinders:
        c, u = np.asarray(cyl.point, float), np.asarray(cyl.axis, float)
        u = u / np.linalg.norm(u)
        v1 = np.cross(u, [0, 0, 1.0]) if abs(u[2]) < 0.9 else np.cross(u, [1.0, 0, 0])
        v1 /= np.linalg.norm(v1)
        v2 = np.cross(u, v1)
        th, t = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(-1.5, 1.5, 2))
        pts = (
            c
            + t[..., None] * u
            + cyl.radius * (np.cos(th)[..., None] * v1 + np.sin(th)[..., None] * v2)
        )
        ax.plot_surface(pts[..., 0], pts[..., 1], pts[..., 2], color="tab:green", alpha=0.4)
    for plane in scene.planes:
        nrm = np.asarray(plane.normal, float)
        if abs(nrm[2]) > 0.9:
            xx, yy = np.meshgrid([-1.5, 3.0], [-1.5, 1.5])
            zz = (
                plane.point[2]
                - (nrm[0] * (xx - plane.point[0]) + nrm[1] * (yy - plane.point[1])) / nrm[2]
            )
            ax.plot_surface(xx, yy, zz, color="0.5", alpha=0.15)
    tool = state.tool[index]
    ax.scatter(*tool, color="tab:red", marker="*", s=60)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")


def arm_figure(arm: ArmDesign, joints, scene: Scene | None = None, target=None, note: str = ""):
    """Side view (in the arm plane) and 3D view of one posture (joints (5,), rad)."""
    scene = EMPTY_SCENE if scene is None else scene
    q = np.asarray(joints, dtype=float)
    state = arm_fk(arm, q, scene.pose)
    fig = plt.figure(figsize=(13, 6))
    ax = fig.add_subplot(1, 2, 1)
    _side_axes(ax, arm, scene, state, (), target)
    _set_side_limits(ax, arm, state)
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title("side view (arm plane)", fontsize=9)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    _draw_3d(ax3, arm, scene, state)
    ax3.set_title("3D view", fontsize=9)
    qd = np.degrees(q)
    fig.suptitle(
        _title(
            arm,
            scene,
            note
            or (
                f"yaw {qd[0]:.1f}°, layer 1 q = ({qd[1]:.1f}°, {qd[2]:.1f}°), "
                f"layer 2 q = ({qd[3]:.1f}°, {qd[4]:.1f}°)"
            ),
        ),
        fontsize=10,
    )
    return fig


def arm_figure_3d(arm: ArmDesign, joints, scene: Scene | None = None, target=None):
    """The 3D view alone, larger (``mera arm show --3d --out F.png``): every link, the scene,
    the tool's body and the target."""
    from .view3d import tool_points

    scene = EMPTY_SCENE if scene is None else scene
    q = np.asarray(joints, dtype=float)
    state = arm_fk(arm, q, scene.pose)
    fig = plt.figure(figsize=(9, 8))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    _draw_3d(ax, arm, scene, state)
    pts = tool_points(arm, state)
    ax.scatter(
        pts[:, 0],
        pts[:, 1],
        pts[:, 2],
        color="tab:red",
        s=2,
        alpha=0.4,
        label=f"tool ({arm.tool.shape})",
    )
    if target is not None:
        ax.scatter(*np.asarray(target, float), color="tab:purple", marker="x", s=60, label="target")
    ax.legend(loc="upper left", fontsize=7)
    qd = np.degrees(q)
    fig.suptitle(
        _title(
            arm,
            scene,
            f"3D view: yaw {qd[0]:.1f}°, layer 1 q = ({qd[1]:.1f}°, "
            f"{qd[2]:.1f}°), layer 2 q = ({qd[3]:.1f}°, {qd[4]:.1f}°)",
        ),
        fontsize=10,
    )
    return fig


def save_animation(
    arm: ArmDesign, scene: Scene, time, joints, path, target=None, fps: int = 10
) -> Path:
    """A GIF of a trajectory in the side view (frames at ``fps`` from the sampled trajectory)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    time = np.asarray(time, dtype=float)
    joints = np.asarray(joints, dtype=float)
    frames = np.unique(
        np.searchsorted(time, np.arange(0.0, time[-1] + 1e-9, 1.0 / fps)).clip(0, len(time) - 1)
    )
    frames = np.append(frames, len(time) - 1) if frames[-1] != len(time) - 1 else frames
    state = arm_fk(arm, joints[frames], scene.pose)
    fig, ax = plt.subplots(figsize=(7, 6))

    def draw(i):
        ax.clear()
        _side_axes(ax, arm, scene, state, (i,), target)
        _set_side_limits(ax, arm, state)
        ax.set_title(
            _title(arm, scene, f"t = {time[frames[i]]:.2f} s of {time[-1]:.2f} s"), fontsize=9
        )
        return []

    try:
        with atomic_path(path) as tmp:
            # built only once the temporary file exists: an animation that is never saved
            # warns from matplotlib when it is garbage-collected (after the CLI's error line)
            anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
            anim.save(tmp, writer=PillowWriter(fps=fps))
    finally:
        plt.close(fig)
    return Path(path)
