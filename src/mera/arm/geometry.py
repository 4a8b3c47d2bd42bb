"""Convex geometry for collision checks, batch first.

A body is a convex polytope (vertices, edges, face planes) inflated by a ball of radius ``r``
(its Minkowski sum with the ball): a scissor layer is the prism of its joints' convex hull,
inflated by half the links' depth. Obstacles are half-spaces, infinite cylinders and boxes.

Distances returned are *clearances*: positive when apart, negative (or zero) when touching or
overlapping. Exact for half-spaces, for cylinders (line-to-polytope distance) and between two
convex polygons in one plane; against boxes the separating-axis value is used, a lower bound
of the distance (exact whenever a face normal or an edge-edge cross product separates, which is
the usual case), so a box check can only err towards reporting a collision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_EPS = 1e-12


@dataclass(frozen=True)
class Polytope:
    """A batch of convex polytopes with one topology, inflated by ``radius``.

    ``vertices`` B + (V, 3); ``edges`` (E, 2) vertex indices; ``normals`` B + (F, 3) outward
    unit face normals and ``offsets`` B + (F,) with the inside ``normals . x <= offsets``
    (F may be 0 for a degenerate polytope such as a segment); ``edge_dirs`` B + (K, 3) the
    distinct edge directions (for the separating-axis test); ``radius`` m.
    """

    vertices: np.ndarray
    edges: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    edge_dirs: np.ndarray
    radius: float = 0.0


def _normalize(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = norm[..., 0] > 1e-12
    return np.where(norm > 1e-12, v / np.where(norm > 1e-12, norm, 1.0), 0.0), ok


def box_polytope(center, size, rotation) -> Polytope:
    """An oriented box: ``center`` B + (3,), ``size`` (3,) full edge lengths, ``rotation``
    B + (3, 3) whose columns are the box axes in the world."""
    center = np.asarray(center, dtype=float)
    R = np.asarray(rotation, dtype=float)
    half = 0.5 * np.asarray(size, dtype=float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    local = signs * half  # (8, 3)
    verts = center[..., None, :] + np.einsum("...ij,vj->...vi", R, local)
    axes = np.swapaxes(R, -1, -2)  # rows: box axes
    normals = np.concatenate([axes, -axes], axis=-2)
    offsets = np.einsum("...fi,...i->...f", normals, center) + np.concatenate([half, half])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.sum(signs[a] != signs[b]) == 1]
    return Polytope(
        vertices=verts, edges=np.array(edges), normals=normals, offsets=offsets, edge_dirs=axes
    )


def prism_polytope(polygon, origin, e1, e2, e3, half_thickness: float, radius: float) -> Polytope:
    """A convex polygon extruded out of its plane, inflated by ``radius``.

    ``polygon`` B + (P, 2): vertices in counter-clockwise order in the (e1, e2) coordinates
    about ``origin`` (B + (3,)); ``e1, e2, e3``: B + (3,) orthonormal, right-handed; the prism
    spans ``+-half_thickness`` along e3. Repeated vertices (zero-length edges) are allowed.
    """
    poly = np.asarray(polygon, dtype=float)
    P = poly.shape[-2]
    o, a, b, c = (np.asarray(v, dtype=float)[..., None, :] for v in (origin, e1, e2, e3))
    base = o + poly[..., :1] * a + poly[..., 1:2] * b
    verts = np.concatenate([base - half_thickness * c, base + half_thickness * c], axis=-2)
    edge2 = np.roll(poly, -1, axis=-2) - poly
    out2 = np.stack([edge2[..., 1], -edge2[..., 0]], axis=-1)  # outward for a ccw polygon
    out2, _ = _normalize(out2)
    side = out2[..., :1] * a + out2[..., 1:2] * b
    side_off = np.einsum("...fi,...fi->...f", side, base)
    normals = np.concatenate([side, c, -c], axis=-2)
    top = np.einsum("...i,...i->...", c[..., 0, :], o[..., 0, :]) + half_thickness
    bottom = -np.einsum("...i,...i->...", c[..., 0, :], o[..., 0, :]) + half_thickness
    offsets = np.concatenate([side_off, top[..., None], bottom[..., None]], axis=-1)
    idx = np.arange(P)
    edges = np.concatenate(
        [
            np.stack([idx, (idx + 1) % P], -1),
            np.stack([idx + P, (idx + 1) % P + P], -1),
            np.stack([idx, idx + P], -1),
        ]
    )
    dirs = edge2[..., :1] * a + edge2[..., 1:2] * b
    dirs, _ = _normalize(dirs)
    edge_dirs = np.concatenate([dirs, c], axis=-2)
    return Polytope(
        vertices=verts,
        edges=edges,
        normals=normals,
        offsets=offsets,
        edge_dirs=edge_dirs,
        radius=radius,
    )


def segment_polytope(a, b, radius: float) -> Polytope:
    """A capsule: the segment a-b (B + (3,) each) inflated by ``radius``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a, b = np.broadcast_arrays(a, b)
    verts = np.stack([a, b], axis=-2)
    d, _ = _normalize(b - a)
    batch = a.shape[:-1]
    return Polytope(
        vertices=verts,
        edges=np.array([[0, 1]]),
        normals=np.zeros(batch + (0, 3)),
        offsets=np.zeros(batch + (0,)),
        edge_dirs=d[..., None, :],
        radius=radius,
    )


# ---- distances ---------------------------------------------------------------------------------
def halfspace_clearance(body: Polytope, point, normal) -> np.ndarray:
    """Clearance of a body from the half-space behind a plane (``normal`` points to the free
    side, unit), m, batch shape. Exact."""
    n = np.asarray(normal, dtype=float)
    h = np.einsum("...vi,i->...v", body.vertices - np.asarray(point, dtype=float), n)
    return h.min(axis=-1) - body.radius


def _line_segment_distance(p, u, a, b) -> np.ndarray:
    """Distance from the line p + s u (u unit; p, u: B + (1, 3)) to segments a-b (B + (E, 3))."""
    w = a - p
    e = b - a
    wp = w - np.sum(w * u, -1, keepdims=True) * u
    ep = e - np.sum(e * u, -1, keepdims=True) * u
    ee = np.sum(ep * ep, -1)
    t = np.where(ee > _EPS, -np.sum(wp * ep, -1) / np.where(ee > _EPS, ee, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(wp + t[..., None] * ep, axis=-1)


def line_intersects(body: Polytope, point, direction) -> np.ndarray:
    """Whether the infinite line meets the (uninflated) polytope: Cyrus-Beck clipping."""
    p = np.asarray(point, dtype=float)
    u = np.asarray(direction, dtype=float)
    if body.normals.shape[-2] == 0:
        return np.zeros(body.vertices.shape[:-2], dtype=bool)
    num = body.offsets - np.einsum("...fi,i->...f", body.normals, p)  # n.(p + s u) <= c
    den = np.einsum("...fi,i->...f", body.normals, u)
    tiny = np.abs(den) < 1e-14
    ratio = num / np.where(tiny, 1.0, den)
    lo = np.where(~tiny & (den < 0), ratio, -np.inf).max(axis=-1)
    hi = np.where(~tiny & (den > 0), ratio, np.inf).min(axis=-1)
    outside_parallel = (tiny & (num < -1e-12)).any(axis=-1)
    return (lo <= hi) & ~outside_parallel


def cylinder_clearance(body: Polytope, point, axis, radius: float) -> np.ndarray:
    """Clearance of a body from an infinite cylinder (axis through ``point`` along unit
    ``axis``, ``radius`` m). Exact: the line-polytope distance is attained on an edge when the
    line misses the polytope (the squared distance to a line is convex, so over a face it is
    least on the face's boundary). A line through the body gives ``-(radius + r)``."""
    p = np.asarray(point, dtype=float)
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    V = body.vertices
    a = V[..., body.edges[:, 0], :]
    b = V[..., body.edges[:, 1], :]
    dist = _line_segment_distance(p[None], u[None], a, b).min(axis=-1)
    dist = np.where(line_intersects(body, p, u), 0.0, dist)
    return dist - radius - body.radius


def sat_clearance(A: Polytope, B: Polytope, need: float | None = None) -> np.ndarray:
    """Largest separation of two polytopes over the separating-axis candidates, minus both
    radii: a lower bound of the clearance (exact for the uninflated polytopes when they
    overlap, or are separated by a face normal or an edge-edge axis).

    With ``need`` (m) the caller only asks whether the value reaches ``need``: the face normals
    are tried first, and the edge-edge axes (most of the work) only for the postures the faces
    leave short of it. The value returned is then the faces' alone where they already reach
    ``need`` (a smaller lower bound, on the same side of ``need``), the full value elsewhere.
    """
    batch = np.broadcast_shapes(A.vertices.shape[:-2], B.vertices.shape[:-2])
    radii = A.radius + B.radius
    if need is None:
        return _axis_separation(A, B, _axes(A, B, batch, faces=True, cross=True)) - radii
    value = _axis_separation(A, B, _axes(A, B, batch, faces=True, cross=False)) - radii
    short = value < need
    if not short.any():
        return value
    value = np.array(np.broadcast_to(value, batch))
    sub = _subset(A, batch, short), _subset(B, batch, short)
    cross = _axes(*sub, (int(short.sum()),), faces=False, cross=True)
    value[short] = np.maximum(value[short], _axis_separation(*sub, cross) - radii)
    return value


def _axes(A: Polytope, B: Polytope, batch, faces: bool, cross: bool):
    """The separating-axis candidates (unit, B + (N, 3)) and which are usable (B + (N,)):
    both bodies' face normals and/or the cross products of their edge directions."""
    parts = [A.normals, B.normals] if faces else []
    if cross:
        c = np.cross(A.edge_dirs[..., :, None, :], B.edge_dirs[..., None, :, :])
        parts.append(c.reshape(c.shape[:-3] + (-1, 3)))
    return _normalize(
        np.concatenate([np.broadcast_to(x, batch + x.shape[-2:]) for x in parts], axis=-2)
    )


def _axis_separation(A: Polytope, B: Polytope, candidates) -> np.ndarray:
    """The largest gap between the two vertex sets' projections on the usable axes."""
    axes, ok = candidates
    # batched matrix products (far faster than einsum over broadcast batch axes)
    pa = axes @ np.swapaxes(A.vertices, -1, -2)
    pb = axes @ np.swapaxes(B.vertices, -1, -2)
    sep = np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1))
    return np.where(ok, sep, -np.inf).max(axis=-1)


def _subset(P: Polytope, batch, where: np.ndarray) -> Polytope:
    """The polytopes of the batch entries ``where`` (bool, ``batch``), as a flat batch."""

    def part(a, tail: int):
        a = np.asarray(a)
        return np.broadcast_to(a, batch + a.shape[a.ndim - tail :])[where]

    return Polytope(
        vertices=part(P.vertices, 2),
        edges=P.edges,
        normals=part(P.normals, 2),
        offsets=part(P.offsets, 1),
        edge_dirs=part(P.edge_dirs, 2),
        radius=P.radius,
    )


def polygon_clearance(P, Q, radius: float = 0.0) -> np.ndarray:
    """Clearance between two convex polygons in one plane (B + (n, 2), B + (m, 2)), minus
    ``radius`` (the sum of their inflations). Exact: when apart, the least vertex-to-edge
    distance; when overlapping, minus the smallest push along the edge normals."""
    P, Q = np.asarray(P, dtype=float), np.asarray(Q, dtype=float)

    def point_edges(pts, poly):
        a = poly[..., None, :, :]
        e = np.roll(poly, -1, axis=-2)[..., None, :, :] - a
        w = pts[..., :, None, :] - a
        ee = np.sum(e * e, -1)
        t = np.clip(
            np.where(ee > _EPS, np.sum(w * e, -1) / np.where(ee > _EPS, ee, 1.0), 0.0), 0, 1
        )
        return np.linalg.norm(w - t[..., None] * e, axis=-1).min(axis=(-1, -2))

    def axes_of(poly):
        e = np.roll(poly, -1, axis=-2) - poly
        return _normalize(np.stack([e[..., 1], -e[..., 0]], axis=-1))

    (aP, okP), (aQ, okQ) = axes_of(P), axes_of(Q)
    batch = np.broadcast_shapes(P.shape[:-2], Q.shape[:-2])
    axes = np.concatenate(
        [np.broadcast_to(aP, batch + aP.shape[-2:]), np.broadcast_to(aQ, batch + aQ.shape[-2:])],
        axis=-2,
    )
    ok = np.concatenate(
        [
            np.broadcast_to(okP, batch + okP.shape[-1:]),
            np.broadcast_to(okQ, batch + okQ.shape[-1:]),
        ],
        axis=-1,
    )
    pp = np.einsum("...ki,...vi->...kv", axes, P)
    pq = np.einsum("...ki,...vi->...kv", axes, Q)
    sep = np.where(ok, np.maximum(pq.min(-1) - pp.max(-1), pp.min(-1) - pq.max(-1)), -np.inf).max(
        -1
    )
    dist = np.minimum(point_edges(P, Q), point_edges(Q, P))
    return np.where(sep > 0, dist, sep) - radius
