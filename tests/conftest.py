"""Shared fixtures and design generators for the tests."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import strategies as st

from mera.design import ScissorDesign, resolve_design


@pytest.fixture(scope="session")
def proto() -> ScissorDesign:
    return resolve_design("iros2019")


def make_design(lengths, *, density=2690.0, youngs=68.6e9, outer=0.021, center=0.0, tip=0.0,
                clearance=0.0, name="test") -> ScissorDesign:
    lengths = [float(v) for v in np.atleast_1d(lengths)]
    return resolve_design("iros2019").with_changes(
        name=name,
        scissor={"segments": len(lengths), "half_link_length": lengths},
        material={"density": density, "youngs_modulus": youngs},
        joints={"mass_outer": outer, "mass_center": center, "mass_tip": tip,
                "clearance": clearance},
    )


@st.composite
def designs(draw, max_segments: int = 9) -> ScissorDesign:
    """Random valid designs: 1..9 segments, uniform or not, random masses."""
    n = draw(st.integers(1, max_segments))
    length = st.floats(0.03, 0.4)
    lengths = draw(st.one_of(st.lists(length, min_size=n, max_size=n),
                             length.map(lambda v: [v] * n)))
    mass = st.floats(0.0, 0.1)
    return make_design(lengths, density=draw(st.floats(500.0, 8000.0)), outer=draw(mass),
                       center=draw(mass), tip=draw(mass))


@st.composite
def postures(draw, min_gap: float = 0.05):
    """(q1, q2), rad, with 0 < q1 < q2 < pi and the base angle away from 0 and 180 deg."""
    q1 = draw(st.floats(0.01, np.pi - 2 * min_gap - 0.02))
    q2 = draw(st.floats(q1 + min_gap, min(np.pi - 0.01, q1 + np.pi - min_gap)))
    return q1, q2


loads = st.tuples(st.floats(-50, 50), st.floats(-50, 50))


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """Run ``mera ARGV`` in-process: (exit status, stdout, stderr)."""
    from mera.cli import main

    try:
        main(list(argv))
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    out, err = capsys.readouterr()
    return code, out, err
