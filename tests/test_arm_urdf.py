"""The URDF with every scissor link: loaded by yourdfpy (and pinocchio and pybullet when they
are installed), every link's pins where mera's FK puts them, the masses, and gravity.

Independent routes: yourdfpy's and pinocchio's forward kinematics of the file; the potential
energy of the file's own inertials (their masses at their centres of mass, placed by yourdfpy)
differentiated by finite differences, against mera.arm.statics's motor torques.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mera.arm.design import arm_from_dict, resolve_arm
from mera.design import GRAVITY
from mera.arm.kinematics import arm_fk, joint_bounds, within_limits
from mera.arm.statics import arm_statics
from mera.arm.urdf import URDF_JOINTS, arm_mass, arm_urdf, link_pins, urdf_joint_values

yourdfpy = pytest.importorskip("yourdfpy")

G = 9.80665  # standard gravity, as docs/conventions.md's 9.8 N per kg to four figures


def _variant():
    """An arm unlike the preset: non-uniform layer 2, a table offset, a box tool with a normal
    offset, masses for the vehicle and the table."""
    data = resolve_arm("mera").to_dict()
    data["vehicle"]["mass"] = 25.0
    data["table"].update(mass=1.5, offset_x=0.08, offset_y=-0.05)
    d2 = data["layer2"]["design"]
    d2["scissor"] = {"segments": 4, "half_link_length": [0.09, 0.08, 0.07, 0.06]}
    data["end_effector"] = {"offset_axial": 0.06, "offset_normal": 0.015, "mass": 0.12}
    data["tool"] = {"shape": "box", "size": [0.03, 0.04]}
    return arm_from_dict(data)


ARMS = {"mera": resolve_arm("mera"), "variant": _variant()}


@pytest.fixture(scope="module", params=list(ARMS))
def loaded(request, tmp_path_factory):
    arm = ARMS[request.param]
    path = tmp_path_factory.mktemp("urdf") / f"{request.param}.urdf"
    path.write_text(arm_urdf(arm))
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    return arm, robot, path


def _postures(arm, count, seed):
    low, high = joint_bounds(arm)
    q = np.random.default_rng(seed).uniform(low, high, size=(30 * count, 5))
    return q[within_limits(arm, q)][:count]


def _mera_pins(arm, q):
    """{URDF link: (its first pin, its last pin)} from mera's FK (world = vehicle frame)."""
    st = arm_fk(arm, q)
    out = {}
    for k in (1, 2):
        jp = st.world(k)
        D, E, C = jp.D, jp.E, jp.C
        n = D.shape[0]
        out[f"l{k}_base1"] = (C[0], D[0])
        out[f"l{k}_base2"] = (C[0], E[0])
        for i in range(1, n + 1):
            out[f"l{k}_a{i}"] = (D[i - 1], E[i] if i < n else C[n])
            out[f"l{k}_b{i}"] = (E[i - 1], D[i] if i < n else C[n])
    return out, st


def _cfg(arm, q):
    return dict(zip(URDF_JOINTS, urdf_joint_values(arm, q), strict=True))


def test_every_scissor_link_is_a_link_with_box_geometry_and_inertia(loaded):
    arm, robot, _ = loaded
    pins = link_pins(arm)
    n1, n2 = arm.layer1.scissor.n, arm.layer2.scissor.n
    assert len(pins) == 2 * (n1 + 1) + 2 * (n2 + 1)
    assert set(robot.actuated_joint_names) == set(URDF_JOINTS)
    for name, (x0, x1) in pins.items():
        link = robot.link_map[name]
        layer = arm.layer1 if name.startswith("l1") else arm.layer2
        sec = layer.scissor.section
        assert link.inertial is not None and link.inertial.mass > 0
        for shapes in (link.visuals, link.collisions):
            (shape,) = shapes
            assert np.allclose(
                shape.geometry.box.size, [x1 - x0, sec.outer_height, sec.outer_width]
            )
    for name in ("vehicle", "table", "bracket", "tool"):
        link = robot.link_map[name]
        assert link.inertial is not None and link.collisions and link.visuals


def test_link_pins_match_mera_fk(loaded):
    arm, robot, _ = loaded
    pins = link_pins(arm)
    for q in _postures(arm, 12, 3):
        robot.update_cfg(_cfg(arm, q))
        want, st = _mera_pins(arm, q)
        for name, (x0, x1) in pins.items():
            T = robot.get_transform(name, "vehicle")
            got = [T[:3, :3] @ [x, 0, 0] + T[:3, 3] for x in (x0, x1)]
            np.testing.assert_allclose(got[0], want[name][0], atol=1e-9, err_msg=name)
            np.testing.assert_allclose(got[1], want[name][1], atol=1e-9, err_msg=name)
        T = robot.get_transform("tool", "vehicle")
        np.testing.assert_allclose(T[:3, 3], st.tool, atol=1e-9)
        np.testing.assert_allclose(T[:3, 0], st.approach, atol=1e-9)


def test_masses_add_up(loaded):
    arm, robot, _ = loaded
    total = sum(link.inertial.mass for link in robot.robot.links if link.inertial is not None)
    by_parts = (
        arm.vehicle.mass
        + arm.table.mass
        + arm.layer1.scissor.total_mass
        + arm.layer2.scissor.total_mass
        + arm.mount.mass
        + arm.end_effector.mass
        + arm.payload.mass
    )
    assert total == pytest.approx(by_parts, rel=1e-12)
    assert arm_mass(arm) == pytest.approx(by_parts, rel=1e-12)
    for k, layer in ((1, arm.layer1), (2, arm.layer2)):
        mine = sum(
            robot.link_map[n].inertial.mass for n in link_pins(arm) if n.startswith(f"l{k}_")
        )
        assert mine == pytest.approx(layer.scissor.total_mass, rel=1e-12)


def _potential(arm, robot, values):
    cfg = dict(zip(URDF_JOINTS, values, strict=True))
    robot.update_cfg(cfg)
    pe = 0.0
    for link in robot.robot.links:
        if link.inertial is None or link.inertial.mass == 0:
            continue
        T = robot.get_transform(link.name, "vehicle") @ link.inertial.origin
        pe += link.inertial.mass * G * T[2, 3]
    return pe


def test_gravity_of_the_file_is_meras_statics(loaded):
    """dPE/d(q1, Delta) of the file's inertials = mera's motor torques: moving q1 with Delta
    held turns both motors of the layer (tau1 + tau2), moving Delta turns motor 2 (tau2)."""
    arm, robot, _ = loaded
    h = 1e-6
    for q in _postures(arm, 4, 11):
        tau = arm_statics(arm, q).motor_torque
        v = urdf_joint_values(arm, q)
        grad = []
        for i in range(5):
            e = np.zeros(5)
            e[i] = h
            grad.append((_potential(arm, robot, v + e) - _potential(arm, robot, v - e)) / (2 * h))
        want = [tau[0], tau[1] + tau[2], tau[2], tau[3] + tau[4], tau[4]]
        np.testing.assert_allclose(grad, want, atol=2e-5)


def test_comments_state_the_coupled_limits():
    text = arm_urdf(ARMS["mera"])
    assert "0 < q1 < q1 + delta < pi" in text
    assert text.count("mimics l1_delta") == 1 and text.count("mimics l2_delta") == 1
    lo, hi = math.radians(20.0), math.radians(165.0)
    assert f"{lo:.12g} <= delta <= {hi:.12g} rad" in text


# ---- optional cross-checks ------------------------------------------------------------------
def test_pinocchio_places_every_link_and_weighs_the_arm(loaded):
    pin = pytest.importorskip("pinocchio")
    arm, _, path = loaded
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    assert model.nq == 5  # the mimics reduce the tree to the actuated joints
    data = model.createData()
    order = [model.names[i] for i in range(1, model.njoints) if model.joints[i].nq > 0]
    assert set(order) == set(URDF_JOINTS)
    # the root link (the vehicle) is fixed to pinocchio's universe, which it does not weigh
    assert pin.computeTotalMass(model) == pytest.approx(arm_mass(arm) - arm.vehicle.mass, rel=1e-12)
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])  # mera's g, not pinocchio's 9.81
    pins = link_pins(arm)
    for q in _postures(arm, 6, 5):
        vals = _cfg(arm, q)
        qv = np.zeros(model.nq)
        for name, value in vals.items():
            qv[model.joints[model.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(model, data, qv)
        want, _ = _mera_pins(arm, q)
        for name, (x0, x1) in pins.items():
            M = data.oMf[model.getFrameId(name)]
            for x, w in zip((x0, x1), want[name], strict=True):
                np.testing.assert_allclose(M.rotation @ [x, 0, 0] + M.translation, w, atol=1e-9)
        # gravity on the actuated joints: the closed chain's motor torques (mimics projected)
        g = pin.computeGeneralizedGravity(model, data, qv)
        tau = arm_statics(arm, q).motor_torque
        want_g = dict(
            zip(
                URDF_JOINTS, [tau[0], tau[1] + tau[2], tau[2], tau[3] + tau[4], tau[4]], strict=True
            )
        )
        for name, value in want_g.items():
            assert g[model.joints[model.getJointId(name)].idx_v] == pytest.approx(value, abs=1e-9)


def test_pybullet_loads_without_inertial_warning(loaded, capfd):
    pybullet = pytest.importorskip("pybullet")
    arm, robot, path = loaded
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        count = pybullet.getNumJoints(body, physicsClientId=client)
    finally:
        pybullet.disconnect(client)
    out, err = capfd.readouterr()
    assert "no inertial data" not in (out + err).lower()
    assert count == len(robot.robot.links) - 1  # every link but the root
