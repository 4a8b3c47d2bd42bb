"""``mera arm ...``: JSON contracts, ik -> fk round trip, URDF against fk, plan, errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from _arm_reference import tool_and_approach
from conftest import run_cli
from mera.arm.design import resolve_arm
from mera.examples import example_path

EXAMPLE = str(example_path("pipe_inspection.toml"))


run = run_cli  # (exit status, stdout, stderr) of an in-process mera run


def run_json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_ik_joints_feed_fk_as_printed(capsys):
    data = run_json(capsys, "arm", "ik", "--target", "1.0", "0.4", "1.5", "--approach", "down")
    assert data["solutions"]
    for s in data["solutions"]:
        assert set(s) >= {
            "joints",
            "tip",
            "approach",
            "collision_free",
            "torque_margin",
            "singularity_margin_deg",
            "clearance_m",
        }
        np.testing.assert_allclose(s["tip"], [1.0, 0.4, 1.5], atol=1e-6)
        np.testing.assert_allclose(s["approach"], [0, 0, -1], atol=1e-6)
        for form in (json.dumps(s["joints"]), s["joints_text"]):
            fk = run_json(capsys, "arm", "fk", "--joints", form)
            np.testing.assert_allclose(fk["tip"], [1.0, 0.4, 1.5], atol=1e-6)
            assert fk["within_limits"]
        # the independent geometry agrees with the printed joints
        q = np.radians([s["joints"][k] for k in ("yaw", "l1q1", "l1q2", "l2q1", "l2q2")])
        tool, _ = tool_and_approach(resolve_arm("mera"), q)
        np.testing.assert_allclose(tool, [1.0, 0.4, 1.5], atol=1e-6)


def test_fk_tilt_length_form_and_statics(capsys):
    a = run_json(capsys, "arm", "fk", "--joints", "yaw=10 l1tilt=80 l1length=1.2 l2q1=30 l2q2=130")
    b = run_json(capsys, "arm", "fk", "--joints", json.dumps(a["joints"]))
    np.testing.assert_allclose(a["tip"], b["tip"], atol=1e-9)
    assert a["layer1"]["length"] == pytest.approx(1.2)
    assert a["layer1"]["tilt_deg"] == pytest.approx(80)
    assert len(a["layer1"]["joints"]) == 2 * 8 + 1 + 8 and len(a["vehicle"]["corners"]) == 8
    st = run_json(capsys, "arm", "statics", "--joints", json.dumps(a["joints"]))
    assert set(st["motors"]) == {"table", "l1m1", "l1m2", "l2m1", "l2m2"}


def test_urdf_matches_fk(capsys, tmp_path):
    yourdfpy = pytest.importorskip("yourdfpy")
    out = tmp_path / "mera.urdf"
    code, _, err = run(capsys, "arm", "urdf", "--out", str(out))
    assert code == 0, err
    robot = yourdfpy.URDF.load(str(out), build_scene_graph=True, load_meshes=False)
    for joints in (
        "yaw=30 l1q1=40 l1q2=100 l2q1=20 l2q2=120",
        "yaw=-120 l1q1=60 l1q2=150 l2q1=70 l2q2=100",
    ):
        fk = run_json(capsys, "arm", "fk", "--joints", joints)
        robot.update_cfg(fk["urdf_joints"])
        T = robot.get_transform("tool", "vehicle")
        np.testing.assert_allclose(T[:3, 3], fk["tip"], atol=1e-9)
        np.testing.assert_allclose(T[:3, 0], fk["approach"], atol=1e-9)
        np.testing.assert_allclose(
            robot.get_transform("bracket", "vehicle")[:3, 3], fk["bracket"]["layer1_tip"], atol=1e-9
        )
        np.testing.assert_allclose(
            robot.get_transform("l2_frame", "vehicle")[:3, 3],
            fk["bracket"]["layer2_base"],
            atol=1e-9,
        )


def test_plan_pipe_example_with_animation(capsys, tmp_path):
    gif = tmp_path / "pipe.gif"
    data = run_json(capsys, "arm", "plan", "--scene", EXAMPLE, "--animate", str(gif))
    assert data["collision_free"] is True
    assert data["duration_s"] > 0
    assert len(data["waypoints"]) >= 2
    np.testing.assert_allclose(data["goal"]["tip"], [1.2, 0.0, 1.81], atol=1e-6)
    np.testing.assert_allclose(data["goal"]["approach"], [0, 0, -1], atol=1e-6)
    assert data["check_resolution_m"] < 0.012
    assert np.all(
        np.array(data["peak_motor_speed"]) <= np.array(data["motor_speed_limit"]) * (1 + 1e-9)
    )
    assert np.all(np.array(data["peak_holding_torque"]) <= np.array(data["motor_torque_limit"]))
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_show_writes_a_figure(capsys, tmp_path):
    out = tmp_path / "arm.png"
    code, _, err = run(capsys, "arm", "show", "--scene", EXAMPLE, "--out", str(out))
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "argv, match",
    [
        (["arm", "fk", "--joints", "yaw=1 l1q1=10"], "l1q2"),
        (["arm", "fk", "--joints", "elbow=3"], "unknown joint"),
        (["arm", "fk", "--joints", "{bad"], "JSON"),
        (["arm", "ik", "--target", "5", "0", "1", "--approach", "down"], "out of reach"),
        (["arm", "ik", "--target", "1", "0", "1", "--approach", "sideways"], "approach"),
        (["arm", "plan", "--scene", "/nonexistent/scene.toml"], "cannot read scene"),
        (
            ["arm", "fk", "--arm", "nosuch", "--joints", "l1q1=5 l1q2=175 l2q1=5 l2q2=175"],
            "unknown arm",
        ),
    ],
)
def test_user_errors_exit_2_with_one_line(capsys, argv, match):
    code, out, err = run(capsys, *argv)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and match in lines[0]


def test_error_in_a_real_process(tmp_path):
    bad = tmp_path / "scene.toml"
    bad.write_text('name = "x"\n[[cylinders]]\npoint = [0, 0, 1]\naxis = [0, 0, 0]\nradius = 0.1\n')
    proc = subprocess.run(
        [sys.executable, "-m", "mera", "arm", "ik", "--scene", str(bad), "--target", "1", "0", "1"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr
