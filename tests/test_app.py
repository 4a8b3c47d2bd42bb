"""``mera app`` without a browser: the form <-> design conversion, the callbacks through Dash's
endpoint, the CLI (address, loopback, Ctrl-C) and a burst of requests."""

from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

pytest.importorskip("dash")

from mera.app.designer import compute  # noqa: E402
from mera.app.designer.form import (
    CUSTOM_AI,
    CUSTOM_TUBE,
    MAX_SEGMENTS,
    design_from_form,  # noqa: E402
    form_values,
    parse_load,
    parse_posture,
)
from mera.app.server import create_app, is_loopback  # noqa: E402
from mera.design import design_from_dict, resolve_design  # noqa: E402
from mera.errors import MeraError, PostureError  # noqa: E402

from test_app_support import callback_body, get, post_json, running_server  # noqa: E402


@pytest.fixture(autouse=True)
def generous_budget(monkeypatch):
    """These tests check the page's answers: a busy test machine must not turn them into
    "too heavy for the page" (the budget itself is tested with its own value)."""
    from mera.app.designer import compute

    monkeypatch.setattr(compute, "BUDGET", 120.0)


@pytest.fixture(scope="module")
def proto():
    return resolve_design("iros2019")


# ---- the form -------------------------------------------------------------------------------
def test_form_round_trip_is_exact(proto):
    values = form_values(proto)
    assert values["section_kind"] == "20x20x2" and values["clearance"] == "10"
    design, errors = design_from_form(proto.to_dict(), values)
    assert errors == {} and design == proto
    odd = proto.with_changes(
        scissor={"segments": 3, "half_link_length": [0.13, 0.12, 0.11]},
        section={
            "outer_width": 0.0213,
            "outer_height": 0.0187,
            "inner_width": 0.0171,
            "inner_height": 0.0149,
        },
        material={"density": 7850.0, "youngs_modulus": 206e9},
        joints={"clearance": 3.3e-6, "mass_outer": 0.0177},
        motors={"continuous_torque": None},
    )
    values = form_values(odd)
    assert values["section_kind"] == CUSTOM_TUBE and values["torque"] == ""
    assert design_from_form(odd.to_dict(), values) == (odd, {})
    ai = design_from_dict(
        proto.to_dict() | {"section": {"area": 1.44e-4, "second_moment": 7.872e-9}}
    )
    values = form_values(ai)
    assert values["section_kind"] == CUSTOM_AI
    assert design_from_form(ai.to_dict(), values) == (ai, {})


@pytest.mark.parametrize(
    ("change", "control", "words"),
    [
        ({"clearance": "-1"}, "clearance", "joints.clearance"),
        ({"clearance": "ten"}, "clearance", "not a number"),
        ({"segments": str(MAX_SEGMENTS + 1)}, "segments", f"at most {MAX_SEGMENTS}"),
        ({"half_link": "125, 125"}, "half_link", "half_link_length has 2 values"),
        ({"section_kind": CUSTOM_TUBE, "inner_width": "25"}, "inner_width", "inner_width"),
        ({"min_angle": "175"}, "min_angle", "min_base_angle_deg"),
        ({"max_angle": "180"}, "max_angle", "limits.max_base_angle_deg"),
        ({"youngs_modulus": "0"}, "youngs_modulus", "material.youngs_modulus"),
    ],
)
def test_form_errors_name_the_key_beside_its_control(proto, change, control, words):
    design, errors = design_from_form(proto.to_dict(), form_values(proto) | change)
    assert design is None
    assert control in errors and words in errors[control], errors


def test_load_and_posture_controls(proto):
    np.testing.assert_array_equal(parse_load("1", "-90"), [0.0, -9.80665])
    np.testing.assert_allclose(parse_load("2", "0"), [2 * 9.80665, 0.0])
    for bad, why in (
        (("x", "-90"), "must be numbers"),
        (("-1", "-90"), "between 0 and 100 kg"),
        (("1", "nan"), "finite"),
    ):
        with pytest.raises(MeraError, match=f"^load: .*{why}"):
            parse_load(*bad)
    q1, q2 = parse_posture(proto, "angles", "5", "175", None, None)
    assert np.isclose(np.degrees(q2 - q1), 170)
    t1, t2 = parse_posture(proto, "tilt", None, None, "90", str(2 * np.cos(np.radians(85))))
    assert np.allclose([t1, t2], [q1, q2])
    with pytest.raises(PostureError, match="q1 must be smaller"):
        parse_posture(proto, "angles", "175", "5", None, None)
    with pytest.raises(MeraError, match="length must be between 0 and L = 2 m"):
        parse_posture(proto, "tilt", None, None, "90", "3")  # a number, too long for L = 2 m
    with pytest.raises(MeraError, match="must be numbers"):
        parse_posture(proto, "tilt", None, None, "90", "long")


def test_work_per_request_is_bounded(proto, monkeypatch):
    """What one request solves, counted (its time belongs to benchmarks/run.py): the path once,
    with the clearance, at the CLI's resolution (the path without clearance is solved only for
    the lost motion, which the page does not show: issue 23), and the contracted posture's
    view taken from that run rather than solved again."""
    from mera.deformation import nonlinear
    from mera.analysis.verdict import DEFAULT_POINTS

    assert compute.path_points(proto) == DEFAULT_POINTS  # the CLI's resolution: one answer
    big = proto.with_changes(scissor={"segments": MAX_SEGMENTS})
    assert compute.path_points(big) * big.n <= compute.POINTS * 8
    solved, solve = [], nonlinear.deform_nonlinear

    def counted(design, q1, q2, *args, **kwargs):
        solved.append(np.broadcast(np.asarray(q1), np.asarray(q2)).size)
        return solve(design, q1, q2, *args, **kwargs)

    monkeypatch.setattr(nonlinear, "deform_nonlinear", counted)
    monkeypatch.setattr(compute, "_extensions", compute._Cache(32))  # not an earlier test's
    ext = compute.extension(proto, (0.0, -9.80665))
    assert ext["verdict"].verdict == "no_equilibrium"  # the paper's lock, as `mera singularity`
    # a lock at the contracted posture leaves no branch whose extremum would be refined
    assert solved == [DEFAULT_POINTS]

    def solved_again(*args, **kwargs):
        raise AssertionError("the contracted posture was solved a second time")

    monkeypatch.setattr(nonlinear, "deform_nonlinear", solved_again)
    q1, q2 = proto.contracted_posture
    r = compute.posture(proto, q1, q2, (0.0, -9.80665), "nonlinear")
    assert not bool(r.closed)
    np.testing.assert_array_equal(r.failed_segment, ext["run"].result.failed_segment[0])


def test_loopback_detection():
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.2")


# ---- the callbacks through Dash's endpoint (Flask's test client, in process) ------------------
@pytest.fixture(scope="module")
def client():
    app = create_app("iros2019")
    c = app.server.test_client()
    deps = c.get("/_dash-dependencies").get_json()
    return c, deps


def _call(client, output_id, values):
    c, deps = client
    r = c.post("/_dash-update-component", json=callback_body(deps, output_id, values))
    assert r.status_code in (200, 204), r.data[:500]
    return r.get_json() if r.status_code == 200 else None


def test_callbacks_give_a_verdict_and_figures(client, proto):
    out = _call(client, "fig-torque", {"design.data": proto.to_dict(), "load.data": [0, -9.80665]})
    verdict = out["response"]["verdict"]
    assert verdict["data-verdict"] == "no_equilibrium"
    fig = out["response"]["fig-torque"]["figure"]
    assert "iros2019" in fig["layout"]["title"]["text"] and "1 kg" in fig["layout"]["title"]["text"]
    assert fig["layout"]["yaxis"]["title"]["text"] == "motor torque (N·m)"
    assert "(deg)" in fig["layout"]["xaxis"]["title"]["text"]


def test_bad_values_never_crash_a_callback(client, proto):
    # a design dict that mera refuses, sent by hand: reported, not raised
    bad = proto.to_dict() | {"joints": {"clearance": -1}}
    out = _call(client, "fig-torque", {"design.data": bad, "load.data": [0, 0]})
    assert out["response"]["verdict"]["data-verdict"] == "error"
    assert "joints" in str(out["response"]["verdict"]["children"])
    out = _call(
        client,
        "fig-mechanism",
        {
            "design.data": proto.to_dict(),
            "load.data": [0, 0],
            "in-posture_mode.value": "angles",
            "in-q1.value": "170",
            "in-q2.value": "10",
            "in-tilt.value": "90",
            "in-length.value": "1",
            "in-model.value": "paper",
            "in-exaggeration.value": "",
        },
    )
    assert "q1 must be smaller" in out["response"]["err-posture"]["children"]
    upload = _call(
        client,
        "upload-status",
        {
            "upload.contents": "data:application/octet-stream;base64,bm90IHRvbWwgWw==",
            "upload.filename": "junk.toml",
            "loaded.data": {"design": proto.to_dict(), "nonce": 0},
        },
    )
    assert "not valid TOML" in upload["response"]["err-upload"]["children"]


# ---- the command and the running server ------------------------------------------------------
def test_mera_app_prints_its_loopback_address_and_stops_on_ctrl_c():
    with running_server() as server:
        status, body = get(server.url)
        assert status == 200 and b"mera" in body
        out = "".join(server.lines)
        assert server.url.startswith("http://127.0.0.1:")
        assert "loopback" in out and "Ctrl-C" in out
        assert server.stop() == 0
    errors = "".join(server.errors)
    assert "Traceback" not in errors, errors
    assert "stopped" in "".join(server.lines)


def test_mera_app_refuses_a_bad_design_with_one_error_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[scissor]\nsegments = 0\n")
    r = subprocess.run(
        [sys.executable, "-m", "mera", "app", "--design", str(bad), "--port", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert "Traceback" not in r.stderr


def test_a_burst_of_requests_is_answered_and_the_server_keeps_answering(proto):
    with running_server() as server:
        deps = json.loads(get(server.url + "_dash-dependencies")[1])
        loads = [[0.0, -w] for w in (0.0, 2.0, 4.0, 6.0, 8.0)]

        def one(i: int):
            if i % 10 == 9:
                return get(server.url)[0], "page"
            body = callback_body(
                deps, "fig-torque", {"design.data": proto.to_dict(), "load.data": loads[i % 5]}
            )
            status, out = post_json(server.url + "_dash-update-component", body)
            return status, out["response"]["verdict"]["data-verdict"]

        with ThreadPoolExecutor(max_workers=10) as pool:
            results = list(pool.map(one, range(50)))  # bounded: 50 requests, 10 at a time
        assert all(status == 200 for status, _ in results), results
        # under the burst each answer is the one a lone evaluation gives for its load, or
        # "error" from a server too busy to evaluate (compute.Busy), never another verdict
        alone = {w: compute.extension(proto, (0.0, w))["verdict"].verdict for _, w in loads}
        # both kinds of answer: under its own weight the prototype's first crossing pin
        # overloads its assumed bearing (mera.strength); heavier, it locks
        assert {"overstressed", "no_equilibrium"} <= set(alone.values())
        answers: dict[float, set[str]] = {w: set() for _, w in loads}
        for i, (_, verdict) in enumerate(results):
            if i % 10 == 9:
                assert verdict == "page"
            else:
                answers[loads[i % 5][1]].add(verdict)
        for w, got in answers.items():
            assert alone[w] in got and got <= {alone[w], "error"}, (w, got)
        assert get(server.url, timeout=10)[0] == 200  # still answering after the burst
        assert server.proc.poll() is None


def test_arm_with_the_designers_layer_1():
    """The arm tab's layer-1 switch: the design dict replaces the scissor, the rest of the arm
    stays; a design the arm cannot use is a MeraError naming the problem."""
    from mera.app.arm.context import arm_with_layer1, stowed
    from mera.arm.design import resolve_arm
    from mera.errors import MeraError

    arm = resolve_arm("mera")
    assert arm_with_layer1(arm, None) is arm
    proto = resolve_design("iros2019")
    mine = arm_with_layer1(arm, proto.to_dict())
    assert mine.layer1.scissor == proto
    assert mine.layer2 == arm.layer2 and mine.mount == arm.mount
    q = stowed(mine)
    assert np.degrees(q[2] - q[1]) == pytest.approx(proto.limits.max_base_angle_deg)
    no_motor = proto.to_dict()
    no_motor.pop("motors")
    with pytest.raises(MeraError, match="continuous_torque"):
        arm_with_layer1(arm, no_motor)
