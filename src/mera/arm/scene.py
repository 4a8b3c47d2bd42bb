"""Scenes (obstacles, vehicle pose, target) and the arm's collision checks, batch first.

Scene TOML (every key optional unless marked)::

    name = "pipe_inspection"
    arm = "mera"                  # arm preset or TOML file (relative to the scene file)
    margin = 0.02                 # m, clearance required between the moving arm and obstacles
    [vehicle]   x, y (m), heading_deg
    [target]    point = [X, Y, Z] (m), approach = "down" | "up" | "horizontal" | "any" | [x, y, z]
    [[planes]]     name, point = [..], normal = [..]   # normal towards the free side
    [[cylinders]]  name, point = [..], axis = [..], radius      # infinite pipes
    [[boxes]]      name, center = [..], size = [lx, ly, lz], yaw_deg
    [[forbidden]]  name, polygon = [[x, y], ...]   # a convex floor area the vehicle may not
                                                   # enter (mera arm park), m

Bodies of the arm (docs/arm.md):

* ``vehicle``: the box of the vehicle (length along its heading, width, height, on the floor);
* ``table``: the rotation table, a 12-sided prism circumscribing its disc;
* ``layer1``, ``layer2``: each scissor layer by its real envelope: the convex hull of its
  joints (for uniform links the hexagon O, D_0, D_{n-1}, C_n, E_{n-1}, E_0, whose width is
  2 l sin(Delta/2): it changes with the extension), inflated by half the link depth in the
  plane (section ``outer_height``: total width 2 l sin(Delta/2) + outer_height) and extruded
  out of the plane to the layer's depth (``envelope_depth``, default 2 x ``outer_width``, two
  tube layers side by side). The inflation is a ball, so the tube's square edges are rounded
  (radius outer_height/2) and the envelope's two ends are the hull's ends plus that radius;
* ``bracket``: the segment from layer 1's tip pin to layer 2's base shaft, a capsule of radius
  half layer 2's depth (the bracket and layer 2's motors);
* ``tool``: the end effector with its payload, from layer 2's tip pin to the tool point, by the
  arm's ``[tool]`` table (:func:`tool_body`: a capsule by default, 20 mm radius, or a cylinder
  or a box). It ends at the tool point, so a target's own clearance bounds the tool's.

Checked pairs: every moving body (layer 1, bracket, layer 2, tool) with every obstacle; layer
2, the bracket and the tool with the vehicle and the table; layer 1 with the vehicle; layer 2
with layer 1 (in the plane, exact polygon distance); the tool with layer 1. The vehicle and the
table may touch an obstacle (the floor): they fail only when they cut it. Moving bodies fail
when closer than the scene's ``margin``; layer 2 and the tool against layer 1 when they touch.

Layer 1 against the vehicle is checked but not *ranked* (:attr:`Clearances.ranked`): every
joint of layer 1 lies above its base shaft (0 < q1 < q2 < 180 deg), so that pair's clearance
is the same for nearly every posture (shaft height - vehicle height - half the link depth
whenever the shaft is over the vehicle) and would cap every posture's least clearance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, field_validator

from ..design.schema import _format_validation_error, read_toml
from ..errors import DesignError, MeraError
from . import geometry as geo
from .design import ArmDesign, resolve_arm
from .kinematics import ArmState, arm_fk, as_pose

#: A scene is at most a few hundred metres across (docs/limits.md): coordinates within
#: +-SCENE_EXTENT m, angles within one turn either way, finite everywhere.
SCENE_EXTENT = 1000.0
_Coord = Annotated[float, Field(ge=-SCENE_EXTENT, le=SCENE_EXTENT, allow_inf_nan=False)]
_Angle = Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False)]
_Vec = tuple[_Coord, _Coord, _Coord]
_Positive = Annotated[float, Field(gt=0, le=SCENE_EXTENT, allow_inf_nan=False)]


class _Item(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _unit(v, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"{what} must be a non-zero vector")
    return v / n


def _nonzero(v):
    _unit(v, "a direction")  # the error names the key (normal, axis) in front of this
    return v


#: A direction (any length but zero): a plane's normal, a pipe's axis.
_Direction = Annotated[_Vec, AfterValidator(_nonzero)]


class PlaneObstacle(_Item):
    """A plane, ``[[planes]]``: everything behind it is solid (a floor, a wall, a ceiling).

    Attributes
    ----------
    name : str, default "plane"
    point : tuple of 3 float
        A point of the plane, world X, Y, Z, m.
    normal : tuple of 3 float
        Towards the free side (any length but zero).
    """

    name: str = "plane"
    point: _Vec
    normal: _Direction


class CylinderObstacle(_Item):
    """An infinite cylinder, ``[[cylinders]]``: a pipe or a conduit.

    Attributes
    ----------
    name : str, default "pipe"
    point : tuple of 3 float
        A point of its axis, m.
    axis : tuple of 3 float
        The axis' direction (any length but zero).
    radius : float
        m.
    """

    name: str = "pipe"
    point: _Vec
    axis: _Direction
    radius: _Positive


class BoxObstacle(_Item):
    """A box, ``[[boxes]]``, turned about the vertical.

    Attributes
    ----------
    name : str, default "box"
    center : tuple of 3 float
        Its centre, m.
    size : tuple of 3 float
        Its edges along its own X, Y, Z, m.
    yaw_deg : float, default 0
        Its turn about the vertical, deg.
    """

    name: str = "box"
    center: _Vec
    size: tuple[_Positive, _Positive, _Positive]
    yaw_deg: _Angle = 0.0


class ForbiddenArea(_Item):
    """A convex polygon on the floor (world X, Y, m) that the vehicle's footprint may not
    overlap; stored counter-clockwise."""

    name: str = "forbidden"
    polygon: tuple[tuple[float, float], ...]

    @field_validator("polygon", mode="after")
    @classmethod
    def _convex(cls, value):
        pts = np.asarray(value, dtype=float)
        if len(pts) < 3 or not np.all(np.isfinite(pts)):
            raise ValueError("a polygon needs at least 3 finite [x, y] points")
        e = np.roll(pts, -1, axis=0) - pts
        turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        if not (np.all(turn > 1e-12) or np.all(turn < -1e-12)):
            raise ValueError("the polygon must be convex, with no repeated or collinear points")
        return tuple(map(tuple, pts if turn[0] > 0 else pts[::-1]))


class VehiclePose(_Item):
    """Where the vehicle stands, ``[vehicle]`` of a scene (and ``--vehicle X Y HEADING``).

    Attributes
    ----------
    x, y : float, default 0
        The vehicle's centre on the floor, world m.
    heading_deg : float, default 0
        Its heading from world +X, deg.
    """

    x: _Coord = 0.0
    y: _Coord = 0.0
    heading_deg: _Angle = 0.0

    @property
    def array(self) -> np.ndarray:
        """(x, y, heading), m and rad."""
        return np.array([self.x, self.y, math.radians(self.heading_deg)])


class Target(_Item):
    """What the tool should reach, ``[target]``.

    Attributes
    ----------
    point : tuple of 3 float
        The tool point's target, world m.
    approach : str or tuple of 3 float, default "any"
        The tool's direction there: ``"down"``, ``"up"``, ``"horizontal"``, ``"any"`` or a
        vector x, y, z (:func:`mera.arm.ik.parse_approach`).
    """

    point: _Vec
    approach: str | _Direction = "any"


class Scene(_Item):
    """A validated scene (immutable): obstacles, the vehicle's pose, an optional target."""

    name: str = "scene"
    arm: str = "mera"
    margin: Annotated[float, Field(ge=0, le=1.0, allow_inf_nan=False)] = 0.0  # m
    vehicle: VehiclePose = VehiclePose()
    target: Target | None = None
    planes: tuple[PlaneObstacle, ...] = ()
    cylinders: tuple[CylinderObstacle, ...] = ()
    boxes: tuple[BoxObstacle, ...] = ()
    forbidden: tuple[ForbiddenArea, ...] = ()

    @property
    def pose(self) -> np.ndarray:
        return self.vehicle.array

    @property
    def obstacle_names(self) -> list[str]:
        return [o.name for o in (*self.planes, *self.cylinders, *self.boxes)]


EMPTY_SCENE = Scene(name="empty")


def scene_from_dict(data: dict[str, Any], source: str = "scene") -> Scene:
    try:
        return Scene.model_validate(data)
    except ValidationError as err:
        raise DesignError(_format_validation_error(err, source)) from None


def load_scene(path: str | Path) -> tuple[Scene, ArmDesign]:
    """Read a scene TOML file and its arm (``arm`` key, relative to the file)."""
    path = Path(path)
    scene = scene_from_dict(read_toml(path, "scene"), source=str(path))
    spec = scene.arm
    candidate = path.parent / spec
    arm = resolve_arm(candidate if spec.endswith(".toml") and candidate.exists() else spec)
    return scene, arm


# ---- bodies ---------------------------------------------------------------------------------
def layer_hull(design, q1, q2, origin=(0.0, 0.0)) -> np.ndarray:
    """Convex hull of a scissor layer's joints in its plane, ccw, B + (6, 2), m.

    Vertices O, (a0, -w), (a1, -w), C_n, (a1, w), (a0, w) in the layer's axial / normal
    coordinates, with w = max(l_i) sin(Delta/2), a0 = l_1 cos(Delta/2) (the hinges D_0, E_0)
    and a1 = rho - l_n cos(Delta/2) (D_{n-1}, E_{n-1}). For uniform links this is exactly the
    joints' hull; otherwise it contains it.
    """
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    lengths = design.half_lengths
    phi = 0.5 * (q1 + q2)
    half = 0.5 * (q2 - q1)
    rho = design.total_length * np.cos(half)
    w = lengths.max() * np.sin(half)
    a0 = lengths[0] * np.cos(half)
    a1 = rho - lengths[-1] * np.cos(half)
    zero = np.zeros_like(rho)
    axial = np.stack([zero, a0, a1, rho, a1, a0], axis=-1)
    normal = np.stack([zero, -w, -w, zero, w, w], axis=-1)
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    pts = np.stack([axial * c - normal * s, axial * s + normal * c], axis=-1)
    return pts + np.asarray(origin, dtype=float)[..., None, :]


def _yaw_rotation(yaw) -> np.ndarray:
    yaw = np.asarray(yaw, dtype=float)
    c, s, z, o = np.cos(yaw), np.sin(yaw), np.zeros_like(yaw), np.ones_like(yaw)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


def vehicle_body(arm: ArmDesign, pose) -> geo.Polytope:
    p = as_pose(pose)
    v = arm.vehicle
    center = np.stack([p[..., 0], p[..., 1], np.full(p.shape[:-1], 0.5 * v.height)], -1)
    return geo.box_polytope(center, (v.length, v.width, v.height), _yaw_rotation(p[..., 2]))


def table_body(arm: ArmDesign, pose) -> geo.Polytope:
    from .kinematics import table_axis

    p = as_pose(pose)
    axis = table_axis(arm, p)
    t = arm.table
    k = 12
    circ = t.radius / math.cos(math.pi / k)
    ang = 2 * math.pi * (np.arange(k) + 0.5) / k
    poly = np.stack([circ * np.cos(ang), circ * np.sin(ang)], -1)
    z0 = arm.vehicle.height + 0.5 * t.thickness
    origin = np.concatenate([axis, np.full(axis.shape[:-1] + (1,), z0)], -1)
    shape = origin.shape[:-1]
    ex = np.broadcast_to([1.0, 0, 0], shape + (3,))
    ey = np.broadcast_to([0, 1.0, 0], shape + (3,))
    ez = np.broadcast_to([0, 0, 1.0], shape + (3,))
    return geo.prism_polytope(
        np.broadcast_to(poly, shape + poly.shape), origin, ex, ey, ez, 0.5 * t.thickness, 0.0
    )


def tool_length(arm: ArmDesign) -> float:
    """Distance from layer 2's tip pin to the tool point, m (the same in every posture)."""
    return math.hypot(arm.end_effector.offset_axial, arm.end_effector.offset_normal)


def _tool_axes(arm: ArmDesign, st: ArmState):
    """World tip pin a, unit axis u (tip pin to tool point; layer 2's axis if they coincide),
    in-plane normal v and the plane normal n, each B + (3,)."""
    fr, pl = st.frame, st.planar
    a = fr.to_world(pl.tip2)
    length = tool_length(arm)
    u = (fr.to_world(pl.tool) - a) / length if length > 1e-12 else st.approach
    v = np.cross(fr.n, u)  # in the arm plane, normal to the tool's axis
    return a, u, v, fr.n


#: Sides of the prism that stands in for a cylindrical tool (circumscribed: conservative by
#: 1/cos(pi/16) - 1 = 1.9 % of the radius).
_CYL_SIDES = 16


def tool_body(arm: ArmDesign, st: ArmState) -> geo.Polytope:
    """The tool's collision body (module notes) for the postures of ``st``.

    capsule: the segment from the tip pin to one radius short of the tool point (none if the
    tool is shorter than its radius: a ball at the tip pin), inflated by the radius, so its
    round end reaches the tool point; cylinder: from the tip pin to the tool point, a
    circumscribed 16-sided prism; box: from the tip pin to the tool point, ``size`` = (width
    in the arm plane, depth out of it).
    """
    tool = arm.tool
    a, u, v, n = _tool_axes(arm, st)
    length = tool_length(arm)
    if tool.shape == "capsule":
        r = tool.body_radius
        return geo.segment_polytope(a, a + max(length - r, 0.0) * u, r)
    mid = a + 0.5 * length * u
    if tool.shape == "box":
        return geo.box_polytope(mid, (length, *tool.size), np.stack([u, v, n], axis=-1))
    r = tool.body_radius / math.cos(math.pi / _CYL_SIDES)
    ang = 2 * math.pi * (np.arange(_CYL_SIDES) + 0.5) / _CYL_SIDES
    poly = np.stack([r * np.cos(ang), r * np.sin(ang)], -1)
    return geo.prism_polytope(
        np.broadcast_to(poly, mid.shape[:-1] + poly.shape),
        mid,
        v,
        np.cross(u, v),
        u,
        0.5 * length,
        0.0,
    )


def tool_outline(arm: ArmDesign, st: ArmState, index=()) -> np.ndarray:
    """The tool body's section by the arm plane, planar (r, h about O1), a closed (K, 2)
    polygon, for figures."""
    pl = st.planar
    a, b = np.asarray(pl.tip2[index], float), np.asarray(pl.tool[index], float)
    d = b - a
    length = float(np.hypot(*d))
    u = d / length if length > 1e-12 else np.asarray(pl.approach[index], float)
    v = np.array([-u[1], u[0]])
    tool = arm.tool
    if tool.shape == "capsule":
        r = tool.body_radius
        end = a + max(length - r, 0.0) * u
        th = np.linspace(-np.pi / 2, np.pi / 2, 13)

        def cap(c, s):  # the half circle of radius r about c, on the side s u (s = +-1)
            return c + r * (np.cos(th)[:, None] * s * u + np.sin(th)[:, None] * s * v)

        return np.vstack([cap(end, 1.0), cap(a, -1.0), cap(end, 1.0)[:1]])
    half = 0.5 * (tool.size[0] if tool.shape == "box" else 2 * tool.body_radius)
    return np.array([a - half * v, b - half * v, b + half * v, a + half * v, a - half * v])


@dataclass(frozen=True)
class ArmBodies:
    """The arm's collision bodies for a batch of postures, and each layer's planar hull."""

    state: ArmState
    bodies: dict[str, geo.Polytope]
    hulls: dict[str, np.ndarray]  # "layer1"/"layer2": B + (6, 2), planar, relative to O1
    radii: dict[str, float]


def _layer_body(arm: ArmDesign, st: ArmState, k: int):
    """Layer ``k``'s (1 or 2) body, its planar hull (relative to O1) and its inflation."""
    layer = arm.layers[k - 1]
    q, pl, fr = st.joints, st.planar, st.frame
    if k == 1:
        hull = layer_hull(layer.scissor, q[..., 1], q[..., 2], 0.0 * pl.O2)
    else:
        hull = layer_hull(layer.scissor, pl.Q1, pl.Q2, pl.O2)
    r = 0.5 * layer.link_depth
    t = max(0.5 * layer.depth - r, 0.0)
    return geo.prism_polytope(hull, fr.origin, fr.r, fr.z, fr.n, t, r), hull, r


def _bracket_body(arm: ArmDesign, st: ArmState) -> geo.Polytope:
    """The bracket: the capsule from layer 1's tip pin to layer 2's shaft."""
    fr, pl = st.frame, st.planar
    return geo.segment_polytope(fr.to_world(pl.tip1), fr.to_world(pl.O2), 0.5 * arm.layer2.depth)


def _moving_body(arm: ArmDesign, st: ArmState, label: str) -> geo.Polytope:
    """One of :data:`MOVING_BODIES` for the postures of ``st``."""
    if label == "bracket":
        return _bracket_body(arm, st)
    if label == "tool":
        return tool_body(arm, st)
    return _layer_body(arm, st, int(label[-1]))[0]


def arm_bodies(arm: ArmDesign, joints, pose=None) -> ArmBodies:
    """The arm's collision bodies and its layers' planar hulls for a batch of joints."""
    st = arm_fk(arm, np.asarray(joints, dtype=float), pose)
    bodies: dict[str, geo.Polytope] = {}
    hulls, radii = {}, {}
    for k in (1, 2):
        body, hull, r = _layer_body(arm, st, k)
        bodies[f"layer{k}"], hulls[f"layer{k}"], radii[f"layer{k}"] = body, hull, r
    bodies["bracket"] = _bracket_body(arm, st)
    bodies["tool"] = tool_body(arm, st)
    return ArmBodies(state=st, bodies=bodies, hulls=hulls, radii=radii)


@dataclass(frozen=True)
class Clearances:
    """Clearance (m) of each checked pair for a batch of postures.

    ``values`` B + (P,); ``pairs`` the P names "body/obstacle"; ``required`` (P,) the least
    clearance each pair must keep (the scene's margin for moving bodies, 0 between the two
    layers, a touching tolerance for the vehicle and the table); ``ranked`` (P,) the pairs
    that count in :attr:`min_clearance` (all but layer 1 against the vehicle: module notes).
    """

    pairs: tuple[str, ...]
    values: np.ndarray
    required: np.ndarray
    ranked: np.ndarray | None = None

    @property
    def ok(self) -> np.ndarray:
        return self.values >= self.required

    @property
    def collision_free(self) -> np.ndarray:
        return self.ok.all(axis=-1)

    @property
    def min_clearance(self) -> np.ndarray:
        """Least clearance over the ranked pairs, B (m)."""
        if self.ranked is None:
            return self.values.min(axis=-1)
        return self.values[..., self.ranked].min(axis=-1)

    def pair(self, name: str) -> np.ndarray:
        """The clearance of one pair ("tool/pipe"), B (m)."""
        return self.values[..., self.pairs.index(name)]

    def colliding(self, index=()) -> list[str]:
        bad = np.asarray(~self.ok)[index]
        return [p for p, b in zip(self.pairs, np.atleast_1d(bad), strict=True) if b]


def _plane_clearance(body: geo.Polytope, scene: Scene) -> list[np.ndarray]:
    """The body's clearance from every plane of the scene (floor, ceiling, walls)."""
    return [
        geo.halfspace_clearance(body, o.point, geo._normalize(np.asarray(o.normal, float))[0])
        for o in scene.planes
    ]


def _obstacle_clearance(
    body: geo.Polytope, scene: Scene, need: float | None = None
) -> list[np.ndarray]:
    """The body's clearance from every obstacle (``need``: :func:`geo.sat_clearance`'s)."""
    out = _plane_clearance(body, scene)
    out += [geo.cylinder_clearance(body, o.point, o.axis, o.radius) for o in scene.cylinders]
    for o in scene.boxes:
        box = geo.box_polytope(
            np.asarray(o.center, float), o.size, _yaw_rotation(math.radians(o.yaw_deg))
        )
        out.append(geo.sat_clearance(body, box, need))
    return out


#: The bodies that move with the joints, checked against every obstacle.
MOVING_BODIES = ("layer1", "bracket", "layer2", "tool")


def clear_of_planes(
    arm: ArmDesign,
    scene: Scene,
    joints,
    pose=None,
    labels: tuple[str, ...] = MOVING_BODIES,
    bodies: ArmBodies | None = None,
) -> np.ndarray:
    """Whether the moving bodies ``labels`` keep the scene's margin from every plane, batch
    of bool.

    These are pairs of :func:`clearances`, with the same values and the same test: a posture
    that fails here is not :attr:`Clearances.collision_free`. They cost a fraction of all the
    pairs, and in a room with a low ceiling they reject most of the postures a planner tries,
    so the planner asks them first (:func:`mera.arm.planning.validity`); the bracket alone
    needs only the forward kinematics.

    Parameters
    ----------
    arm : ArmDesign
        The arm.
    scene : Scene
        The scene (its planes and margin).
    joints : array_like, shape B + (5,)
        Joints, rad.
    pose : array_like, optional
        The vehicle's pose (default the scene's).
    labels : tuple of str, optional
        The bodies checked (default all of :data:`MOVING_BODIES`).
    bodies : ArmBodies, optional
        The bodies of these joints at this pose, already built (:func:`arm_bodies`).

    Returns
    -------
    numpy.ndarray of bool, shape B
    """
    pose = scene.pose if pose is None else pose
    ok = np.ones(np.asarray(joints).shape[:-1], dtype=bool)
    st = arm_fk(arm, np.asarray(joints, dtype=float), pose) if bodies is None else None
    for label in labels:
        body = _moving_body(arm, st, label) if st is not None else bodies.bodies[label]
        for value in _plane_clearance(body, scene):
            ok &= value >= scene.margin
    return ok


def clearances(
    arm: ArmDesign,
    scene: Scene,
    joints,
    pose=None,
    include_static: bool = True,
    with_vehicle: bool = True,
    decide_only: bool = False,
    with_obstacles: bool = True,
    with_self: bool = True,
    bodies: ArmBodies | None = None,
) -> Clearances:
    """Clearances of every checked pair (module notes) for a batch of joints; without the
    pairs of the arm with the vehicle and the table if ``with_vehicle`` is False (the pairs
    that a vehicle's heading changes, for mera.arm.parking), of the moving bodies with the
    obstacles if ``with_obstacles`` is False, of the arm with itself (layer 2 and the tool
    with layer 1) if ``with_self`` is False: the planner asks each group in turn, and stops
    at the first a posture fails (:func:`mera.arm.planning.validity`). With ``decide_only``
    the values are only good for :attr:`Clearances.ok` and :attr:`Clearances.collision_free`
    (the planner's question): a separating-axis pair that its bodies' face normals already
    show clear keeps that smaller value (:func:`mera.arm.geometry.sat_clearance`).
    ``bodies``: the arm's bodies for these joints at this pose, if already built."""
    pose = scene.pose if pose is None else pose
    ab = arm_bodies(arm, joints, pose) if bodies is None else bodies
    batch = np.asarray(joints).shape[:-1]
    names = scene.obstacle_names
    values, pairs, required = [], [], []
    vehicle = table = None  # built only when a pair needs them
    if include_static or with_vehicle:
        vehicle, table = vehicle_body(arm, pose), table_body(arm, pose)
    tol = -1e-9
    if include_static:
        for label, body in (("vehicle", vehicle), ("table", table)):
            for name, v in zip(names, _obstacle_clearance(body, scene), strict=True):
                values.append(np.broadcast_to(v, batch))
                pairs.append(f"{label}/{name}")
                required.append(tol)
    need = scene.margin if decide_only else None
    for label in MOVING_BODIES if with_obstacles else ():
        body = ab.bodies[label]
        for name, v in zip(names, _obstacle_clearance(body, scene, need), strict=True):
            values.append(v)
            pairs.append(f"{label}/{name}")
            required.append(scene.margin)
    for label, other in (
        ("layer1", "vehicle"),
        ("layer2", "vehicle"),
        ("bracket", "vehicle"),
        ("tool", "vehicle"),
        ("layer2", "table"),
        ("bracket", "table"),
        ("tool", "table"),
    )[: 7 if with_vehicle else 0]:
        body = vehicle if other == "vehicle" else table
        assert body is not None
        values.append(geo.sat_clearance(ab.bodies[label], body, need))
        pairs.append(f"{label}/{other}")
        required.append(scene.margin)
    if with_self:
        values.append(
            geo.polygon_clearance(
                ab.hulls["layer2"], ab.hulls["layer1"], ab.radii["layer1"] + ab.radii["layer2"]
            )
        )
        pairs.append("layer2/layer1")
        required.append(0.0)
        values.append(
            geo.sat_clearance(ab.bodies["tool"], ab.bodies["layer1"], 0.0 if decide_only else None)
        )
        pairs.append("tool/layer1")
        required.append(0.0)
    vals = np.stack([np.broadcast_to(v, batch) for v in values], axis=-1)
    ranked = np.array([p != "layer1/vehicle" for p in pairs])
    return Clearances(pairs=tuple(pairs), values=vals, required=np.array(required), ranked=ranked)


def point_clearances(arm: ArmDesign, scene: Scene, point, pose=None) -> list[tuple[str, float]]:
    """Clearance (m) of one point from every obstacle, the vehicle and the table: (name, value)
    pairs, negative inside."""
    pose = scene.pose if pose is None else pose  # (the obstacles need none)
    p = np.asarray(point, dtype=float)
    dot = geo.segment_polytope(p, p, 0.0)
    out = [
        (name, float(v))
        for name, v in zip(scene.obstacle_names, _obstacle_clearance(dot, scene), strict=True)
    ]
    for label, body in (("vehicle", vehicle_body(arm, pose)), ("table", table_body(arm, pose))):
        out.append((label, float(geo.sat_clearance(dot, body))))
    return out


def check_scene(arm: ArmDesign, scene: Scene) -> None:
    """Refuse a scene whose vehicle or table already cuts an obstacle (raise MeraError)."""
    for label, body in (
        ("vehicle", vehicle_body(arm, scene.pose)),
        ("table", table_body(arm, scene.pose)),
    ):
        for name, v in zip(scene.obstacle_names, _obstacle_clearance(body, scene), strict=True):
            if float(v) < -1e-9:
                raise MeraError(
                    f"scene {scene.name}: the {label} at the given pose cuts "
                    f"obstacle {name!r} (by {-float(v):.3g} m)"
                )
