"""The tool (end effector and payload) as a collision body: the ``[tool]`` table, its
clearances against independent sampling, and the issue's three reproductions.

The reproductions' paths are checked by sampling the tool's body finely along every straight
segment of the plan with the reference geometry of ``_arm_reference`` (docs/conventions.md
closed forms), never with ``mera.arm.scene``'s own checker.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from _arm_reference import planar, tool_and_approach, world
from conftest import assert_user_error, run_cli
from mera.arm.design import arm_from_dict, resolve_arm
from mera.arm.ik import solve_arm_ik
from mera.arm.kinematics import JOINT_NAMES, joint_bounds, within_limits
from mera.arm.planning import validity
from mera.arm.scene import clearances, load_scene, scene_from_dict
from mera.errors import DesignError, MeraError
from mera.examples import example_path

EXAMPLE = example_path("pipe_inspection.toml")
ARM = resolve_arm("mera")


def _with_tool(tool: dict):
    data = ARM.to_dict()
    data["tool"] = tool
    return arm_from_dict(data)


# ---- the [tool] table ---------------------------------------------------------------------------
def test_default_tool_is_a_20_mm_capsule():
    assert ARM.tool.shape == "capsule" and ARM.tool.body_radius == 0.02
    again = arm_from_dict(ARM.to_dict())
    assert again.tool == ARM.tool


@pytest.mark.parametrize(
    "tool, match",
    [
        ({"shape": "sphere"}, "shape"),
        ({"shape": "box"}, "size"),
        ({"shape": "box", "size": [0.03, 0.03], "radius": 0.01}, "radius"),
        ({"shape": "capsule", "size": [0.03, 0.03]}, "size"),
        ({"radius": -0.01}, "tool.radius"),
        ({"radius": 0.02, "colour": "red"}, "unknown key"),
        ({"shape": "box", "size": [0.03]}, "tool.size"),
    ],
)
def test_malformed_tool_table_is_refused(tool, match):
    with pytest.raises(DesignError, match=match):
        _with_tool(tool)


def test_malformed_tool_in_an_arm_file_exits_2(capsys, tmp_path):
    path = tmp_path / "arm.toml"
    data = ARM.to_dict()
    data["tool"] = {"shape": "box", "radius": 0.02}
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    code, out, err = run_cli(
        capsys, "arm", "fk", "--arm", str(path), "--joints", "l1q1=5 l1q2=175 l2q1=5 l2q2=175"
    )
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "tool" in lines[0]


# ---- an independent tool body ----------------------------------------------------------------
def tool_surface(arm, q, pose=(0.0, 0.0, 0.0), n=24):
    """Points on (capsule: the axis of) the tool body, from the reference geometry, and the
    radius to subtract from their distances (0 for points on a box or cylinder surface)."""
    _, _, _, tip2, tool, phi2 = planar(arm, q)
    a, b = world(arm, q, tip2, pose), world(arm, q, tool, pose)
    length = float(np.linalg.norm(b - a))
    ax = (b - a) / length
    psi = pose[2] + q[0]
    n_out = np.array([math.sin(psi), -math.cos(psi), 0.0])  # the arm plane's normal
    side = np.cross(n_out, ax)
    t = arm.tool
    if t.shape == "capsule":
        s = np.linspace(0.0, max(length - t.body_radius, 0.0), n)
        return a + s[:, None] * ax, t.body_radius
    s = np.linspace(0.0, length, n)
    if t.shape == "cylinder":
        th = np.linspace(0, 2 * math.pi, 4 * n, endpoint=False)
        ring = t.body_radius * (np.cos(th)[:, None] * side + np.sin(th)[:, None] * n_out)
        pts = [a + si * ax + ring for si in s]
        disc = [b + f * ring for f in np.linspace(0, 1, n)] + [
            a + f * ring for f in np.linspace(0, 1, n)
        ]
        return np.concatenate(pts + disc), 0.0
    w, d = t.size
    g = np.linspace(-0.5, 0.5, n)
    U, V, W = np.meshgrid(s, g * w, g * d, indexing="ij")
    pts = a + U[..., None] * ax + V[..., None] * side + W[..., None] * n_out
    return pts.reshape(-1, 3), 0.0


def independent_tool_clearance(arm, scene, q, pose=None):
    """Least clearance (m) of the sampled tool body from each obstacle of the scene."""
    pose = scene.vehicle.array if pose is None else pose
    pts, r = tool_surface(arm, q, pose)
    out = {}
    for c in scene.cylinders:
        ax = np.asarray(c.axis, float) / np.linalg.norm(c.axis)
        d = pts - np.asarray(c.point, float)
        out[c.name] = float(
            (np.linalg.norm(d - (d @ ax)[:, None] * ax, axis=1) - c.radius).min() - r
        )
    for p in scene.planes:
        nrm = np.asarray(p.normal, float) / np.linalg.norm(p.normal)
        out[p.name] = float(((pts - np.asarray(p.point, float)) @ nrm).min() - r)
    return out


def _random_valid(arm, rng, count):
    low, high = joint_bounds(arm)
    q = rng.uniform(low, high, size=(20 * count, 5))
    return q[within_limits(arm, q)][:count]


@pytest.mark.parametrize(
    "tool",
    [
        {},
        {"shape": "capsule", "radius": 0.035},
        {"shape": "cylinder", "radius": 0.025},
        {"shape": "box", "size": [0.04, 0.06]},
    ],
)
def test_tool_clearance_agrees_with_sampling_its_body(tool):
    arm = _with_tool(tool)
    scene = scene_from_dict(
        {
            "planes": [{"name": "ceiling", "point": [0, 0, 1.6], "normal": [0, 0, -1]}],
            "cylinders": [
                {"name": "pipe", "point": [0.9, 0, 1.2], "axis": [0.3, 1, 0.2], "radius": 0.07}
            ],
        }
    )
    q = _random_valid(arm, np.random.default_rng(4), 60)
    c = clearances(arm, scene, q)
    for name in ("pipe", "ceiling"):
        mine = c.pair(f"tool/{name}")
        ref = np.array([independent_tool_clearance(arm, scene, qi)[name] for qi in q])
        # the checker may only err towards a collision: never above the sampled body's value
        assert (mine <= ref + 1e-9).all()
        # and close to it: the cylinder is a circumscribed 16-gon (1.9 % of its radius), the
        # sampling of a surface is as coarse as its grid
        slack = 0.02 * arm.tool.body_radius + (0.004 if arm.tool.shape != "capsule" else 1e-9)
        assert (ref - mine).max() < slack + 1e-6


def test_tool_sticking_into_a_pipe_is_a_collision():
    """The posture of the issue's second reproduction: its tool is 5.7 mm inside the pipe
    (74.3 mm from the axis of an 80 mm pipe), though no other body touches it."""
    scene, arm = load_scene(EXAMPLE)
    q = np.radians([-160.7699, 135.2327, 170.9542, 51.0391, 128.501])
    _, _, _, _, tool, _ = planar(arm, q)
    p = world(arm, q, tool, scene.vehicle.array)
    assert math.hypot(p[0] - 1.2, p[2] - 1.70) == pytest.approx(0.0743, abs=1e-4)
    c = clearances(arm, scene, q)
    assert "tool/pipe" in c.colliding()
    assert not validity(arm, scene, q[None])[0]
    others = [
        v
        for name, v in zip(c.pairs, c.values, strict=True)
        if name.endswith("/pipe") and name != "tool/pipe"
    ]
    assert min(others) > 0  # before, nothing saw it


# ---- the reproductions ------------------------------------------------------------------
def test_target_inside_the_pipe_is_refused(capsys):
    for cmd in ("ik", "plan"):
        code, out, err = run_cli(
            capsys,
            "arm",
            cmd,
            "--scene",
            str(EXAMPLE),
            "--target",
            "1.2",
            "0",
            "1.76",
            "--approach",
            "down",
        )
        line = assert_user_error(code, out, err)  # (after plan's stage line: found in IK)
        assert "inside 'pipe'" in line and "20.0 mm" in line


def test_target_closer_than_the_margin_is_refused():
    scene, arm = load_scene(EXAMPLE)
    with pytest.raises(MeraError, match="less than the scene's margin"):
        solve_arm_ik(arm, [1.2, 0.0, 1.79], "down", scene)


def _check_path_independently(arm, scene, waypoints, per_segment=600):
    """Fine sampling of every straight segment of the plan: the tool's least clearance from
    each obstacle (m). Between two of the planner's checked postures no point moves more than
    its check resolution, so the body may come up to half of it closer than the margin."""
    worst = {}
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        for t in np.linspace(0.0, 1.0, per_segment):
            for name, v in independent_tool_clearance(arm, scene, a + t * (b - a)).items():
                worst[name] = min(worst.get(name, np.inf), v)
    return worst


@pytest.fixture(scope="module")
def reproduction_plans():
    """The issue's two plan reproductions run as it ran them: ``mera arm plan ... --approach
    any`` with seed 1, each in a fresh process (OMPL takes its seed once per process, so this is
    the same search every time; the time limit only bounds it)."""
    procs = {
        t: subprocess.Popen(
            [
                sys.executable,
                "-m",
                "mera",
                "arm",
                "plan",
                "--scene",
                str(EXAMPLE),
                "--target",
                *map(str, t),
                "--approach",
                "any",
                "--seed",
                "1",
                "--time-limit",
                "30",
                "--json",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "MPLBACKEND": "Agg"},
        )
        for t in ((1.75, 0.0, 1.75), (1.4, 0.0, 1.95))
    }
    out = {}
    for t, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 0, stderr
        out[t] = json.loads(stdout)
    return out


@pytest.mark.parametrize("target", [(1.75, 0.0, 1.75), (1.4, 0.0, 1.95)])
def test_reproduction_paths_keep_the_tool_clear(reproduction_plans, target):
    """Before, the first passed the tool 5.7 mm inside the pipe and the second 1.4 mm from it:
    now both are planned around, every straight segment sampled finely."""
    scene, arm = load_scene(EXAMPLE)
    data = reproduction_plans[target]
    assert data["collision_free"]
    waypoints = np.radians([[w["joints"][k] for k in JOINT_NAMES] for w in data["waypoints"]])
    worst = _check_path_independently(arm, scene, waypoints)
    assert min(worst.values()) >= scene.margin - 0.5 * data["check_resolution_m"]
    assert worst["pipe"] > 0.0
    tool, _ = tool_and_approach(arm, waypoints[-1], scene.vehicle.array)
    assert np.linalg.norm(tool - np.asarray(target)) < 1e-6


def test_layer1_vehicle_pair_is_checked_but_not_ranked():
    """Every joint of layer 1 lies above its base shaft, so its clearance to the vehicle is
    the shaft's height above the vehicle less half the link depth, whatever the posture: it
    is not what makes one posture safer than another."""
    q = _random_valid(ARM, np.random.default_rng(2), 200)
    from mera.arm.scene import EMPTY_SCENE

    c = clearances(ARM, EMPTY_SCENE, q)
    fixed = ARM.table.shaft_height - ARM.vehicle.height - 0.5 * ARM.layer1.link_depth
    assert c.pair("layer1/vehicle") == pytest.approx(fixed, abs=1e-9)
    assert (c.min_clearance > fixed + 1e-3).any()
    sol = solve_arm_ik(ARM, [1.0, 0.3, 1.6], "any", EMPTY_SCENE, count=5)
    assert sol.clearance.max() > fixed + 1e-3  # no longer capped at 0.09 m
