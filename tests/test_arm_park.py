"""``mera arm park``: vehicle poses from which the arm reaches the target, checked by the
reference geometry (tests/_arm_reference.py) and by the collision and statics checks at each
returned pose; forbidden floor areas; the errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from _arm_reference import tool_and_approach
from conftest import assert_user_error, run_cli
from mera.arm.ik import solve_arm_ik
from mera.arm.kinematics import within_limits
from mera.arm.parking import find_parking
from mera.arm.planning import lock_margins
from mera.arm.scene import clearances, load_scene, scene_from_dict
from mera.arm.statics import arm_statics
from mera.errors import DesignError, MeraError, ReachError
from mera.examples import example_path

EXAMPLE = example_path("pipe_inspection.toml")
FAR = (-3.0, 0.0, 0.0)  # the vehicle 4.2 m from the target: out of the arm's reach


@pytest.fixture(scope="module")
def pipe():
    return load_scene(EXAMPLE)


def _corners(arm, pose):
    """The vehicle's footprint corners from its pose (an independent route), (4, 2)."""
    x, y, h = pose
    c, s = math.cos(h), math.sin(h)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [
        arm.vehicle.length / 2,
        arm.vehicle.width / 2,
    ]
    return np.array([[x + c * a - s * b, y + s * a + c * b] for a, b in half])


def _check_poses(arm, scene, target, found, start, approach=None):
    for pose, q in zip(found.poses, found.joints, strict=True):
        tool, app = tool_and_approach(arm, q, pose)
        assert np.linalg.norm(tool - target) < 1e-6  # the candidate reaches the target
        if approach is not None:
            assert app @ approach > 1 - 1e-9
        assert within_limits(arm, q)
        assert clearances(arm, scene, q, pose).collision_free  # with the vehicle and the table
        assert arm_statics(arm, q).min_torque_margin >= 0.05
        assert lock_margins(arm, q).min() >= math.radians(2.0)

    # ranked by the drive from the start: table axes' distance + half length x heading change
    def axis(pose):  # the mera preset's table axis is the vehicle origin
        return np.array(pose[:2])

    drive = [
        float(np.linalg.norm(axis(p) - axis(start)))
        + 0.5 * arm.vehicle.length * abs((p[2] - start[2] + math.pi) % (2 * math.pi) - math.pi)
        for p in found.poses
    ]
    assert np.allclose(drive, found.drive, atol=1e-9)
    assert np.all(np.diff(found.drive) >= -1e-12)


def test_pipe_scene_out_of_reach_finds_a_pose(pipe):
    scene, arm = pipe
    target = np.asarray(scene.target.point)
    with pytest.raises(ReachError):  # from where it starts, the arm cannot reach
        solve_arm_ik(arm, target, "down", scene, pose=np.array(FAR))
    found = find_parking(arm, scene, target, "down", FAR)
    assert len(found.poses) >= 1
    _check_poses(arm, scene, target, found, FAR, np.array([0, 0, -1.0]))
    # and at the best pose, the arm's own IK agrees that it is reachable
    sol = solve_arm_ik(arm, target, "down", scene, pose=found.poses[0])
    assert sol.collision_free.all()


def test_any_approach_and_rank_by_score(pipe):
    scene, arm = pipe
    target = np.asarray(scene.target.point)
    found = find_parking(arm, scene, target, "any", FAR, rank="score")
    assert np.all(np.diff(found.score) <= 1e-12)
    for pose, q in zip(found.poses, found.joints, strict=True):
        tool, _ = tool_and_approach(arm, q, pose)
        assert np.linalg.norm(tool - target) < 1e-6
        assert clearances(arm, scene, q, pose).collision_free


def _inside_convex(poly, pts):
    poly = np.asarray(poly, float)
    e = np.roll(poly, -1, axis=0) - poly
    w = pts[:, None, :] - poly[None]
    cross = e[None, :, 0] * w[..., 1] - e[None, :, 1] * w[..., 0]
    return (cross > 0).all(-1) | (cross < 0).all(-1)


def test_forbidden_floor_area_is_avoided(pipe):
    scene, arm = pipe
    target = np.asarray(scene.target.point)
    best = find_parking(arm, scene, target, "down", FAR).poses[0]
    # a walkway over the best pose and every place on the near side of the pipe
    area = [[-3.5, -0.4], [1.0, -0.4], [1.0, 0.4], [-3.5, 0.4]]
    walled = scene_from_dict(
        scene.model_dump() | {"forbidden": [{"name": "walkway", "polygon": area}]}
    )
    found = find_parking(arm, walled, target, "down", FAR)
    assert not np.allclose(found.poses[0], best)
    for pose in found.poses:
        corners = _corners(arm, pose)
        # no corner of the vehicle inside the area and no corner of the area inside the vehicle
        assert not _inside_convex(area, corners).any()
        assert not _inside_convex(corners, np.asarray(area, float)).any()
        # and no edge crossing: sample the footprint's boundary finely
        t = np.linspace(0, 1, 50)[:, None]
        edge = np.concatenate(
            [a + t * (b - a) for a, b in zip(corners, np.roll(corners, -1, 0), strict=True)]
        )
        assert not _inside_convex(area, edge).any()


def test_no_admissible_pose_names_why(pipe):
    scene, arm = pipe
    target = np.asarray(scene.target.point)
    everywhere = [[-10, -10], [10, -10], [10, 10], [-10, 10]]
    closed = scene_from_dict(
        scene.model_dump() | {"forbidden": [{"name": "hall", "polygon": everywhere}]}
    )
    with pytest.raises(ReachError, match="forbidden area 'hall'"):
        find_parking(arm, closed, target, "down", FAR)
    with pytest.raises(ReachError, match="out of reach"):
        find_parking(arm, scene_from_dict({}), [1.2, 0.0, 9.0], "down", FAR)
    with pytest.raises(ReachError, match="inside 'pipe'"):
        find_parking(arm, scene, [1.2, 0.0, 1.76], "down", FAR)


def test_non_convex_forbidden_area_is_refused():
    with pytest.raises(DesignError, match="convex"):
        scene_from_dict({"forbidden": [{"polygon": [[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]]}]})
    with pytest.raises(DesignError, match="at least 3"):
        scene_from_dict({"forbidden": [{"polygon": [[0, 0], [2, 0]]}]})


def test_park_cli_plans_at_the_best_pose(capsys, pipe):
    scene, arm = pipe
    code, out, err = run_cli(
        capsys,
        "arm",
        "park",
        "--scene",
        str(EXAMPLE),
        "--from",
        "-3",
        "0",
        "0",
        "--time-limit",
        "5",
        "--json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["poses"] and data["best"] is not None
    best = data["best"]
    pose = (best["pose"]["x"], best["pose"]["y"], math.radians(best["pose"]["heading_deg"]))
    goal = np.radians([best["goal"]["joints"][k] for k in ("yaw", "l1q1", "l1q2", "l2q1", "l2q2")])
    tool, _ = tool_and_approach(arm, goal, pose)
    assert np.linalg.norm(tool - np.asarray(scene.target.point)) < 1e-6
    last = best["plan"]["waypoints"][-1]["joints"]
    assert np.allclose(
        [last[k] for k in best["goal"]["joints"]], list(best["goal"]["joints"].values())
    )
    # the JSON is a result, not a stopwatch: the same inputs and seed give the same JSON
    # (test_park_is_reproducible); the search's time is in the human output only
    assert "search_time_s" not in data


def test_park_is_reproducible():
    """Issue 23: four runs once gave 3, 4, 4 and 3 waypoints (OMPL's simplification ran for a
    time budget). Two processes with the same inputs and seed now give identical JSON."""
    import subprocess
    import sys

    argv = [sys.executable, "-m", "mera", "arm", "park", "--scene", str(EXAMPLE)]
    argv += ["--from", "-3", "0", "0", "--seed", "3", "--json", "--quiet"]
    runs = [subprocess.run(argv, capture_output=True, text=True, timeout=300) for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
        assert r.stderr == ""  # --quiet: no progress lines
    assert runs[0].stdout == runs[1].stdout
    data = json.loads(runs[0].stdout)
    assert data["best"]["plan"]["planner"] == "ompl.RRTConnect"  # the planner's random part ran


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--target", "1.2", "0", "1.76", "--approach", "down"], "inside 'pipe'"),
        (["--target", "1.2", "0", "9", "--approach", "down", "--scene", "OPEN"], "out of reach"),
        (["--scene", "CLOSED"], "forbidden area 'hall'"),
        (["--rank", "nearest"], "--rank"),
    ],
)
def test_park_cli_errors(capsys, tmp_path, argv, match):
    (tmp_path / "open.toml").write_text(
        'name = "open"\n[[planes]]\nname = "floor"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n'
    )
    closed = EXAMPLE.read_text().replace(
        "[[planes]]",
        '[[forbidden]]\nname = "hall"\n'
        "polygon = [[-10, -10], [10, -10], [10, 10], [-10, 10]]\n\n"
        "[[planes]]",
        1,
    )
    (tmp_path / "closed.toml").write_text(closed)
    scenes = {"OPEN": str(tmp_path / "open.toml"), "CLOSED": str(tmp_path / "closed.toml")}
    argv = [scenes.get(a, a) for a in argv]
    if "--scene" not in argv:
        argv = ["--scene", str(EXAMPLE), *argv]
    code, out, err = run_cli(capsys, "arm", "park", "--no-plan", *argv)
    assert match in assert_user_error(code, out, err)


def test_unknown_rank_is_refused(pipe):
    scene, arm = pipe
    with pytest.raises(MeraError, match="rank"):
        find_parking(arm, scene, scene.target.point, "down", rank="nearest")


def test_an_approach_vector_fixes_the_arm_plane(pipe):
    scene, arm = pipe
    target = np.asarray(scene.target.point)
    approach = np.array([1.0, 0.0, -1.0]) / math.sqrt(2)
    found = find_parking(arm, scene, target, "1,0,-1", FAR)
    _check_poses(arm, scene, target, found, FAR, approach)
    for pose in found.poses:  # the table axis on the approach's vertical plane through the target
        assert abs(pose[1] - target[1]) < 1e-9
