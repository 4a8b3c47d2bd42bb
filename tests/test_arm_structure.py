"""The whole arm as one deformable structure (issue 24, item 1; mera.arm.structure) against an
independent whole-arm frame in OpenSees (tests/_arm_frame_oracle.py: both layers, the bracket
held on the tip links' bisector by a kite linkage, the tool, Ga = 0), and the compensated IK
checked on that frame."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import require_opensees
from mera.arm.design import arm_from_dict, resolve_arm
from mera.arm.kinematics import plane_frame, planar_fk
from mera.arm.structure import arm_equilibrium
from mera.design import resolve_design

STOWED = np.radians([0.0, 7.5, 172.5, 5.0, 175.0])
#: the pipe scene's rigid goal (mera arm plan --scene src/mera/examples/pipe_inspection.toml)
PIPE_GOAL = np.radians([0.0, 23.1789612, 80.9248069, 7.74711093, 158.149121])
LEANING = np.radians([0.0, 40.0, 120.0, 30.0, 120.0])
#: the compensated IK's promise on the independent frame, m
FRAME_PROMISE = 0.05e-3


def without_clearance(arm):
    """The arm with both layers' clearance 0 (the independent frame has none)."""
    data = arm.to_dict()
    for key in ("layer1", "layer2"):
        spec = data[key]["design"]
        design = (
            resolve_design(spec)
            if isinstance(spec, str)
            else resolve_design("iros2019").with_changes(**spec)
        )
        data[key]["design"] = design.with_changes(joints={"clearance": 0.0})
    return arm_from_dict(data)


@pytest.fixture(scope="module")
def frame_oracle():
    require_opensees()  # (importorskip misses its RuntimeError without libblas3/liblapack3)
    import _arm_frame_oracle

    return _arm_frame_oracle


@pytest.fixture(scope="module")
def arm0():
    return without_clearance(resolve_arm("mera"))


@pytest.mark.fem
@pytest.mark.parametrize("joints", [STOWED, PIPE_GOAL, LEANING], ids=["stowed", "goal", "lean"])
def test_deformed_arm_agrees_with_the_whole_arm_frame(frame_oracle, arm0, joints):
    """The tool point within 0.04 mm of OpenSees' (it sags 6-24 mm), layer 1's tip pin within
    0.04 mm, the bracket's turn (the differential's carrier) within 2 % and the tool's approach
    within 1e-4 rad."""
    theirs = frame_oracle.solve_arm_frame(arm0, joints)
    ours = arm_equilibrium(arm0, joints)
    rigid = planar_fk(arm0, joints)
    assert ours.closed[0]
    sag = np.linalg.norm(theirs["tool"] - rigid.tool)
    assert sag > 5e-3
    np.testing.assert_allclose(ours.tool[0], theirs["tool"], atol=4e-5)
    np.testing.assert_allclose(ours.tip1[0], theirs["tip1"], atol=4e-5)
    turn = theirs["bracket"] - rigid.phi1
    assert ours.bracket_turn[0] == pytest.approx(turn, rel=0.02)
    assert ours.approach[0] == pytest.approx(theirs["approach"], abs=1e-4)


@pytest.mark.fem
def test_compensated_ik_lands_on_the_whole_arm_frame(frame_oracle, arm0):
    """The pipe scene's target from above: the rigid IK solutions' tools miss by millimetres on
    the independent frame; mera's compensated joints land within 0.05 mm of the target there."""
    from mera.arm.compensation import compensate_joints
    from mera.arm.ik import solve_arm_ik

    target = np.array([1.2, 0.0, 1.81])
    sol = solve_arm_ik(arm0, target, "down", count=3)
    comp = compensate_joints(arm0, sol.joints)
    assert list(comp.status) == ["ok"] * 3
    before, after = [], []
    for rigid, fixed in zip(sol.joints, comp.joints, strict=True):
        for joints, out in ((rigid, before), (fixed, after)):
            tool = frame_oracle.solve_arm_frame(arm0, joints)["tool"]
            out.append(np.linalg.norm(plane_frame(arm0, joints).to_world(tool) - target))
    print(f"on the independent frame: rigid {np.array(before) * 1e3} mm, "
          f"compensated {np.array(after) * 1e3} mm")  # fmt: skip
    assert min(before) > 5e-3
    assert max(after) < FRAME_PROMISE


def test_the_fixed_point_settles_and_batches(arm0):
    """A few rounds; a batch equals its postures one at a time; a locked layer 1 leaves layer
    2 placed on the rigid bracket with its own margin."""
    arm = resolve_arm("mera")
    q = np.stack([STOWED, PIPE_GOAL, LEANING])
    batch = arm_equilibrium(arm, q)
    assert batch.rounds <= 6 and batch.closed.all()
    for i in range(3):
        one = arm_equilibrium(arm, q[i])
        np.testing.assert_allclose(one.tool[0], batch.tool[i], atol=1e-9)
        np.testing.assert_allclose(one.margin[0], batch.margin[i], atol=1e-9)
    locked = arm_equilibrium(arm, np.radians([0.0, 5.0, 175.0, 5.0, 175.0]))
    assert not locked.closed[0] and locked.margin[0, 0] == 0.0
    assert locked.margin[0, 1] == pytest.approx(batch.margin[0, 1], abs=np.radians(0.5))
