"""Shared fixtures and design generators for the tests."""

from __future__ import annotations

import functools
import math
import os
import sys
import re

import numpy as np
import pytest
from hypothesis import strategies as st

from mera.design import GRAVITY, ScissorDesign, resolve_design
from mera.statics import solve_statics


@pytest.fixture(scope="session")
def proto() -> ScissorDesign:
    return resolve_design("iros2019")


def make_design(
    lengths,
    *,
    density=2690.0,
    youngs=68.6e9,
    outer=0.021,
    center=0.0,
    tip=0.0,
    clearance=0.0,
    name="test",
) -> ScissorDesign:
    lengths = [float(v) for v in np.atleast_1d(lengths)]
    return resolve_design("iros2019").with_changes(
        idealised=True,  # tests use idealised frames (E = 1e30, weightless) beyond the ranges
        name=name,
        scissor={"segments": len(lengths), "half_link_length": lengths},
        material={"density": density, "youngs_modulus": youngs},
        joints={
            "mass_outer": outer,
            "mass_center": center,
            "mass_tip": tip,
            "clearance": clearance,
        },
    )


@st.composite
def designs(draw, max_segments: int = 9) -> ScissorDesign:
    """Random valid designs: 1..9 segments, uniform or not, random masses."""
    n = draw(st.integers(1, max_segments))
    length = st.floats(0.03, 0.4)
    lengths = draw(
        st.one_of(st.lists(length, min_size=n, max_size=n), length.map(lambda v: [v] * n))
    )
    mass = st.floats(0.0, 0.1)
    return make_design(
        lengths,
        density=draw(st.floats(500.0, 8000.0)),
        outer=draw(mass),
        center=draw(mass),
        tip=draw(mass),
    )


@st.composite
def postures(draw, min_gap: float = 0.05):
    """(q1, q2), rad, with 0 < q1 < q2 < pi and the base angle away from 0 and 180 deg."""
    q1 = draw(st.floats(0.01, np.pi - 2 * min_gap - 0.02))
    q2 = draw(st.floats(q1 + min_gap, min(np.pi - 0.01, q1 + np.pi - min_gap)))
    return q1, q2


loads = st.tuples(st.floats(-50, 50), st.floats(-50, 50))


@functools.lru_cache(maxsize=None)
def opensees_missing() -> str | None:
    """Why OpenSeesPy (the FEM oracle) cannot be imported here, or None. Its Linux build
    raises a RuntimeError or OSError, not an ImportError, when Debian's libblas3/liblapack3
    are missing: every exception counts (``pytest.importorskip`` would let those through)."""
    try:
        import openseespy.opensees  # noqa: F401
    except Exception as err:
        return f"openseespy is not importable ({type(err).__name__}: {err})"
    return None


def require_opensees(module: bool = False) -> None:
    """Skip the calling test (``module``: its whole module) where OpenSeesPy is missing, or
    fail it under ``MERA_REQUIRE_FEM=1`` (CI, where the FEM comparisons must run)."""
    reason = opensees_missing()
    if reason is None:
        return
    if os.environ.get("MERA_REQUIRE_FEM") == "1":
        pytest.fail(f"MERA_REQUIRE_FEM=1 but {reason}", pytrace=False)
    pytest.skip(reason, allow_module_level=module)


def requires_fem_mark():
    """A ``skipif`` mark for tests of a module that needs OpenSeesPy (failing the module at
    once under ``MERA_REQUIRE_FEM=1``)."""
    reason = opensees_missing()
    if reason is not None and os.environ.get("MERA_REQUIRE_FEM") == "1":
        pytest.fail(f"MERA_REQUIRE_FEM=1 but {reason}", pytrace=False)
    return pytest.mark.skipif(reason is not None, reason=str(reason))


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


#: A progress line of the work done before a mistake was found (mera.compute.progress; not a
#: terminal: one line per stage, "[task i/n] stage ..."), which `--quiet` turns off.
PROGRESS_LINE = re.compile(r"^\[[a-z][a-z ()]*( \d+/\d+)?\] ")


def without_progress(err: str) -> str:
    """Standard error without the progress lines of the work (:data:`PROGRESS_LINE`)."""
    return "".join(line for line in err.splitlines(keepends=True) if not PROGRESS_LINE.match(line))


def assert_user_error(code: int, out: str, err: str) -> str:
    """A user mistake: exit status 2 and one ``error:`` line, no traceback; returns the line.
    Progress lines of the work before it (:data:`PROGRESS_LINE`) are not the error's."""
    assert code == 2, (code, err)
    lines = [line for line in err.splitlines() if line.strip() and not PROGRESS_LINE.match(line)]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in err and "Traceback" not in out
    return lines[0]


def rigid_linked(lengths):
    """Near-rigid links (E = 1e30) with joint parts everywhere: every pin loaded, the linear
    regime of the unit-load theorem for small clearances."""
    return make_design(lengths, youngs=1e30, outer=0.02, center=0.01, tip=0.05)


def assert_paper_clearance_obeys_unit_load(design, q1d, q2d, gaps):
    """The paper model's tip displacement with the clearances ``gaps`` (one value or per
    joint) equals the unit-load theorem's, at (q1d, q2d) deg under a (1.5, -9.8) N load."""
    from mera.deformation import deform_paper

    q1, q2 = math.radians(q1d), math.radians(q2d)
    W = np.array([1.5, -9.8])
    moved = deform_paper(design, q1, q2, W, clearance=gaps)
    assert moved.closed
    expected = unit_load_clearance_displacement(design, q1, q2, W, gaps)
    for axis in (0, 1):
        assert moved.tip_displacement[axis] == pytest.approx(expected[axis], rel=1e-5, abs=1e-15)


def weightless(design):
    """The same frame without any weight: the design for unit-load (virtual) force systems."""
    return design.with_changes(
        idealised=True,
        material={"density": 1e-30},
        joints={"mass_outer": 0.0, "mass_center": 0.0, "mass_tip": 0.0},
    )


def unit_load_clearance_displacement(
    design, q1, q2, load, gaps, require_loaded=False, shared_pins=False
):
    """Tip displacement from the clearances alone in the linear regime, by the unit-load
    theorem: e . d_tip = -sum_j F_unit_j . g_j over every pin (D_k, E_k, C_k and the shaft at
    O), with g_j = -gap_j unit(F_real_j) the forward link's hole relative to the back link's
    pin (statics sign conventions). ``gaps``: one clearance (m) or per joint
    {"O": (2,), "D": (n,), "E": (n,), "C": (n,)}. Returns (dx, dy), m.

    The tip is the tip pin's centre, midway between a_n's pin and b_n's hole
    (docs/conventions.md): the unit load e applied there is e/2 on each link, so the probe's
    force on b_n from a_n at C_n is the statics' (all of e on a_n) less e/2. With
    ``shared_pins`` (mera's nonlinear frame) the real loads at every crossing and tip pin are
    shared the same way, so each real C_k force is the statics' less half the pin's load."""
    if not isinstance(gaps, dict):
        gaps = {"O": gaps, "D": gaps, "E": gaps, "C": gaps}
    real = solve_statics(design, q1, q2, load)
    real_C = real.force_C.copy()
    if shared_pins:
        j, n = design.joints, design.n
        for k in range(n):
            part = np.array([0.0, -(j.mass_center if k + 1 < n else j.mass_tip) * GRAVITY])
            real_C[..., k, :] -= 0.5 * (part + (np.asarray(load) if k + 1 == n else 0.0))
    out = []
    for e in np.eye(2):
        probe = solve_statics(weightless(design), q1, q2, e)
        probe_C = probe.force_C.copy()
        probe_C[-1] = probe_C[-1] - 0.5 * e  # the half of e that b_n takes directly
        work = 0.0
        for key, F_unit, F_real in (
            ("D", probe.force_D, real.force_D),
            ("E", probe.force_E, real.force_E),
            ("C", probe_C, real_C),
            ("O", probe.reaction_O, real.reaction_O),
        ):
            size = np.linalg.norm(F_real, axis=-1, keepdims=True)
            if require_loaded:
                assert size.min() > 1e-3, "a pin carries (almost) no load: its contact is undefined"
            gap = np.reshape(np.asarray(gaps[key], dtype=float), (-1, 1))
            work -= np.sum(F_unit * (-gap * F_real / size))
        out.append(work)
    return np.array(out)


@pytest.fixture(autouse=True)
def _no_figure_left_open():
    """Every pyplot figure a test opens is closed after it (issue 23: the suite left more
    than 20 open, and pyplot warned); a test's figures are still there while it runs."""
    yield
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close("all")


_SESSION: dict[str, int] = {}


def pytest_sessionfinish(session, exitstatus):
    _SESSION["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """OpenSeesPy's library says "Process 0 Terminating" on standard error as the
    interpreter tears it down, after pytest's summary, through a descriptor of its own (issue
    23: a stray line under every run). With every pytest hook done (this one runs last), the
    run ends here with pytest's status, before that teardown."""
    if "openseespylinux.opensees" in sys.modules and "status" in _SESSION:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_SESSION["status"])
