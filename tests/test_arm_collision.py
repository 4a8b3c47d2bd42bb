"""Collision checks against hand-built cases with known distances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mera.arm import geometry as geo
from mera.arm.design import resolve_arm
from mera.arm.scene import arm_bodies, clearances, scene_from_dict

ARM = resolve_arm("mera")
D1 = ARM.layer1.scissor
L_HALF = float(D1.half_lengths[0])
H1 = D1.section.outer_height  # link depth in the plane
DEPTH1 = 2 * D1.section.outer_width  # two tube layers out of the plane


def _vertical(delta_deg: float) -> np.ndarray:
    """Yaw 0, layer 1 vertical at base angle delta, layer 2 folded to the side, up high."""
    half = math.radians(delta_deg) / 2
    return np.array(
        [0.0, math.pi / 2 - half, math.pi / 2 + half, math.radians(20), math.radians(120)]
    )


def _pair(scene_dict, q, pair):
    c = clearances(ARM, scene_from_dict(scene_dict), q)
    return float(c.values[..., c.pairs.index(pair)]), c


@pytest.mark.parametrize("gap", [1e-4, -1e-4])
def test_pipe_just_touching_the_side_of_the_envelope(gap):
    delta = 120.0
    q = _vertical(delta)
    half_width = L_HALF * math.sin(math.radians(delta) / 2) + H1 / 2  # 2 l sin(D/2) + h, halved
    R = 0.05
    z = ARM.table.shaft_height + 0.5  # beside the middle of layer 1
    # the arm plane is X-Z (yaw 0, heading 0): a pipe along Y crosses it
    pipe = {
        "cylinders": [
            {"name": "p", "point": [half_width + R + gap, 0, z], "axis": [0, 1, 0], "radius": R}
        ]
    }
    value, c = _pair(pipe, q, "layer1/p")
    assert value == pytest.approx(gap, abs=1e-9)
    assert bool(c.ok[c.pairs.index("layer1/p")]) is (gap > 0)


@pytest.mark.parametrize("gap", [1e-4, -1e-4])
def test_pipe_just_touching_the_face_of_the_envelope(gap):
    q = _vertical(120.0)
    R = 0.03
    # a pipe along X, in front of the layer's face (out of the plane), across its middle
    y = -(DEPTH1 / 2 + R + gap)
    pipe = {
        "cylinders": [
            {
                "name": "p",
                "point": [0, y, ARM.table.shaft_height + 0.5],
                "axis": [1, 0, 0],
                "radius": R,
            }
        ]
    }
    value, _ = _pair(pipe, q, "layer1/p")
    assert value == pytest.approx(gap, abs=1e-9)


def test_compressed_layer_wider_than_a_gap_collides_extended_fits():
    gap = 0.20  # between two walls either side of the vertical layer 1
    walls = {
        "planes": [
            {"name": "left", "point": [-gap / 2, 0, 0], "normal": [1, 0, 0]},
            {"name": "right", "point": [gap / 2, 0, 0], "normal": [-1, 0, 0]},
        ]
    }
    for delta, fits in ((170.0, False), (120.0, False), (40.0, True)):
        width = 2 * L_HALF * math.sin(math.radians(delta) / 2) + H1
        assert (width < gap) is fits  # the hand computation
        value, _ = _pair(walls, _vertical(delta), "layer1/right")
        assert value == pytest.approx(gap / 2 - width / 2, abs=1e-9)
        assert (value >= 0) is fits


def test_box_face_and_ceiling():
    q = _vertical(90.0)
    half_width = L_HALF * math.sin(math.radians(45)) + H1 / 2
    box = {
        "boxes": [
            {"name": "b", "center": [half_width + 0.1 + 0.003, 0, 1.0], "size": [0.2, 0.3, 0.3]}
        ]
    }
    value, _ = _pair(box, q, "layer1/b")
    assert value == pytest.approx(0.003, abs=1e-9)
    # the top of layer 2 under a ceiling: clearance = ceiling - highest envelope point
    ab = arm_bodies(ARM, q)
    top = ab.bodies["layer2"].vertices[..., 2].max() + ab.bodies["layer2"].radius
    value, _ = _pair(
        {"planes": [{"name": "c", "point": [0, 0, top + 0.01], "normal": [0, 0, -1]}]},
        q,
        "layer2/c",
    )
    assert value == pytest.approx(0.01, abs=1e-12)


def test_cylinder_distance_against_brute_force_on_skew_pipes():
    rng = np.random.default_rng(4)
    q = _vertical(100.0)
    body = arm_bodies(ARM, q).bodies["layer1"]
    # dense points of the uninflated prism's surface (edges and faces by convex combinations)
    V = body.vertices
    w = rng.dirichlet(np.ones(len(V)) * 0.05, size=60000)
    pts = np.concatenate([w @ V, V])
    for _ in range(5):
        p = np.array([rng.uniform(0.2, 0.6), rng.uniform(-0.3, 0.3), rng.uniform(0.6, 1.4)])
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        d = pts - p
        brute = np.linalg.norm(d - (d @ a)[:, None] * a, axis=1).min()
        got = float(geo.cylinder_clearance(body, p, a, 0.0)) + body.radius
        if brute > 1e-3:  # the line misses the prism
            assert got <= brute + 1e-9  # exact minimum is below any sample
            assert got == pytest.approx(brute, abs=4e-3)


def test_polygon_clearance_exact_cases():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert geo.polygon_clearance(sq, sq + [3, 0]) == pytest.approx(2.0)
    assert geo.polygon_clearance(sq, sq + [3, 4]) == pytest.approx(math.hypot(2, 3))
    assert geo.polygon_clearance(sq, sq + [0.5, 0]) < 0
    assert geo.polygon_clearance(sq, sq + [3, 0], radius=0.5) == pytest.approx(1.5)


def test_layer2_folded_onto_layer1_collides():
    # layer 2's frame x-axis is at phi1 + mid_direction - 90 deg = -135 deg for a vertical
    # layer 1, so layer 1's reversed axis (-90 deg) is at 45 deg in layer 2's frame: a layer-2
    # tilt of 45 deg folds it straight back down onto layer 1; a tilt of 110 deg points it
    # out at -25 deg, clear of layer 1.
    base = _vertical(60.0)
    base[3], base[4] = math.radians(60.0), math.radians(160.0)
    folded = base.copy()
    folded[3], folded[4] = math.radians(25.0), math.radians(65.0)
    ok = clearances(ARM, scene_from_dict({}), np.stack([base, folded]))
    i = ok.pairs.index("layer2/layer1")
    assert ok.values[0, i] > 0 and ok.values[1, i] < 0
