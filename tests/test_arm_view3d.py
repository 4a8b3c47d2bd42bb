"""The 3D view (``mera arm show --3d``): every scissor link drawn where the reference geometry
puts it, the scene, the tool's body; the HTML page and the figure files."""

from __future__ import annotations


import numpy as np
import pytest

from _arm_reference import planar, world
from conftest import run_cli
from mera.arm.scene import load_scene
from mera.arm.view3d import arm_view3d
from mera.examples import example_path

EXAMPLE = example_path("pipe_inspection.toml")
JOINTS = "yaw=30 l1q1=23.1789612 l1q2=80.9248069 l2q1=7.74711093 l2q2=158.149121"


def _segments(trace):
    """The polylines of a lines trace (None-separated), each (P, 3)."""
    out, cur = [], []
    for x, y, z in zip(trace["x"], trace["y"], trace["z"], strict=True):
        if x is None:
            out.append(np.array(cur))
            cur = []
        else:
            cur.append((x, y, z))
    return out


def test_every_link_is_drawn_where_the_reference_puts_it():
    plotly = pytest.importorskip("plotly.graph_objects")
    scene, arm = load_scene(EXAMPLE)
    q = np.radians([30, 23.1789612, 80.9248069, 7.74711093, 158.149121])
    fig = arm_view3d(arm, q, scene, scene.target.point)
    plotly.Figure(fig)  # plotly's own validation of every trace and the layout
    traces = {t["name"]: t for t in fig["data"]}
    p1, p2, *_ = planar(arm, q)
    for k, pts in ((1, p1), (2, p2)):
        (trace,) = [t for name, t in traces.items() if name.startswith(f"layer {k} ")]
        segs = _segments(trace)
        n = arm.layers[k - 1].scissor.n
        assert len(segs) == 2 * (n + 1)  # every link, base and tip links included
        drawn = np.concatenate(segs)
        ref = np.array([world(arm, q, p, scene.vehicle.array) for p in sum(pts, [])])
        # every joint of the layer is an end or the middle pin of a drawn link, and back
        d = np.linalg.norm(drawn[:, None] - ref[None], axis=-1)
        assert d.min(axis=1).max() < 1e-9 and d.min(axis=0).max() < 1e-9
    for name in (
        "pipe",
        "conduit",
        "floor",
        "ceiling",
        "vehicle",
        "table",
        "bracket",
        "tool (capsule)",
        "tool point",
        "target",
    ):
        assert name in traces
    _, _, _, tip2, tool, _ = planar(arm, q)
    hull = np.c_[
        traces["tool (capsule)"]["x"], traces["tool (capsule)"]["y"], traces["tool (capsule)"]["z"]
    ]
    a, b = world(arm, q, tip2, scene.vehicle.array), world(arm, q, tool, scene.vehicle.array)
    # the tool's drawn body: within its 20 mm radius of its axis, and reaching the tool point
    u = (b - a) / np.linalg.norm(b - a)
    s = np.clip((hull - a) @ u, 0, np.linalg.norm(b - a) - 0.02)
    assert np.linalg.norm(hull - (a + s[:, None] * u), axis=1).max() <= 0.02 + 1e-9
    assert ((hull - a) @ u).max() == pytest.approx(np.linalg.norm(b - a), abs=1e-9)


def test_show_3d_writes_a_page_and_a_figure(capsys, tmp_path):
    page = tmp_path / "arm.html"
    code, out, err = run_cli(
        capsys,
        "arm",
        "show",
        "--3d",
        "--scene",
        str(EXAMPLE),
        "--joints",
        JOINTS,
        "--out",
        str(page),
    )
    assert code == 0, err
    text = page.read_text()
    assert "plotly" in text and "layer 1 (iros2019-stopper165): every link" in text
    png = tmp_path / "arm3d.png"
    code, out, err = run_cli(
        capsys, "arm", "show", "--3d", "--scene", str(EXAMPLE), "--out", str(png)
    )
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    code, out, err = run_cli(capsys, "arm", "show", "--out", str(tmp_path / "side.html"))
    assert code == 2 and err.strip().startswith("error:") and "--3d" in err
    assert not (tmp_path / "side.html").exists()
