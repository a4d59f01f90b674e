"""Robot models: loading, MuJoCo/pinocchio agreement, L-Exos D-H, bad input; the construct
corpus (tests/robots/), published arms (tests/robots/published/) and URDF."""

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest

from exoctl import ModelError, _core, cli, models
from exoctl.models import robot as robot_module

ROBOTS = ["exo-ul7", "l-exos"]
CORPUS_DIR = Path(__file__).parent / "robots"
#: Every file that loads: the construct corpus, the published arms and the URDF.
CORPUS = (
    sorted(CORPUS_DIR.glob("*.xml"))
    + sorted((CORPUS_DIR / "published").glob("*.xml"))
    + [CORPUS_DIR / "two-link.urdf"]
)


def random_configurations(robot, count, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.joint_lower, robot.joint_upper, size=(count, robot.nq))


def test_exo_ul7_structure():
    robot = models.load("exo-ul7")
    assert [j.name for j in robot.joints] == [
        "shoulder_abduction",
        "shoulder_flexion",
        "shoulder_rotation",
        "elbow_flexion",
        "forearm_pronation",
        "wrist_flexion",
        "wrist_deviation",
    ]
    assert all(j.actuated for j in robot.joints)
    assert [(s.name, s.axes, s.body) for s in robot.sensors] == [
        ("upper_arm_sensor", 6, "upper_arm_cuff"),
        ("forearm_sensor", 6, "forearm_cuff"),
        ("handle_sensor", 6, "handle"),
    ]
    # Sensor bodies hang after J3, J5 and J7 respectively.
    m = robot.mj_model
    parent_joint = {}
    for s in robot.sensors:
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, s.body)
        while m.body_jntnum[body] == 0:
            body = m.body_parentid[body]
        parent_joint[s.name] = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.body_jntadr[body])
    assert parent_joint == {
        "upper_arm_sensor": "shoulder_rotation",
        "forearm_sensor": "forearm_pronation",
        "handle_sensor": "wrist_deviation",
    }
    assert robot.total_mass == pytest.approx(3.9, abs=1e-12)


def test_exo_ul7_axes_intersect_at_shoulder_and_wrist():
    robot = models.load("exo-ul7")
    m = robot.mj_model
    data = mujoco.MjData(m)
    data.qpos[:] = random_configurations(robot, 1, seed=3)[0]
    mujoco.mj_forward(m, data)

    def axis_distance(j, point):
        anchor, axis = data.xanchor[j], data.xaxis[j]
        return np.linalg.norm(np.cross(point - anchor, axis))

    shoulder = data.xanchor[0]
    wrist = data.xanchor[5]
    for j in (0, 1, 2):
        assert axis_distance(j, shoulder) < 1e-12
    for j in (4, 5, 6):  # pronation axis runs along the forearm through the wrist centre
        assert axis_distance(j, wrist) < 1e-12


def test_l_exos_structure():
    robot = models.load("l-exos")
    assert [j.name for j in robot.joints] == ["q1", "q2", "q3", "q4", "q5"]
    assert [j.actuated for j in robot.joints] == [True, True, True, True, False]
    assert [(s.name, s.axes) for s in robot.sensors] == [("handle_sensor", 3)]
    assert robot.total_mass == pytest.approx(11.0, abs=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_pinocchio_and_mujoco_agree(name):
    """Frame positions, rotations and site Jacobians at 100 random configurations, to 1e-9."""
    robot = models.load(name)
    m = robot.mj_model
    data = mujoco.MjData(m)
    kinematics = robot.kinematics(list(robot.sites))
    state = _core.KinematicsState(kinematics)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for q in random_configurations(robot, 100, seed=11):
        data.qpos[:] = q
        mujoco.mj_forward(m, data)
        kinematics.update(q, state)
        for i, site in enumerate(robot.sites):
            s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
            mujoco.mj_jacSite(m, data, jacp, jacr, s)
            np.testing.assert_allclose(state.position(i), data.site_xpos[s], rtol=0, atol=1e-9)
            np.testing.assert_allclose(
                state.rotation(i), data.site_xmat[s].reshape(3, 3), rtol=0, atol=1e-9
            )
            np.testing.assert_allclose(
                state.jacobian(i), np.vstack([jacp, jacr]), rtol=0, atol=1e-9
            )


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def test_l_exos_forward_kinematics_is_the_dh_product_of_table_i():
    """Eq. (20): T_b^5 = A_0 A_1 ... A_5 with Table I as read in l-exos.xml."""
    alpha0, d1, d3, d5 = np.radians(45.0), 0.66, 0.29, 0.27
    robot = models.load("l-exos")
    kinematics = robot.kinematics(["end_effector"])
    state = _core.KinematicsState(kinematics)
    for q in random_configurations(robot, 100, seed=5):
        rows = [
            (0.0, 0.0, 0.0, -alpha0),
            (q[0] - np.pi / 2, d1, 0.0, -np.pi / 2),
            (q[1] + np.pi / 2, 0.0, 0.0, -np.pi / 2),
            (q[2], d3, 0.0, -np.pi / 2),
            (q[3], 0.0, 0.0, np.pi / 2),
            (q[4], d5, 0.0, 0.0),
        ]
        T = np.eye(4)
        for row in rows:
            T = T @ _dh(*row)
        kinematics.update(q, state)
        np.testing.assert_allclose(state.position(0), T[:3, 3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(state.rotation(0), T[:3, :3], rtol=0, atol=1e-12)


def test_l_exos_reaches_the_sec_vi_line():
    """Every point of the reaching line X(t0) -> X(T) has an IK solution inside the joint limits."""
    import pinocchio as pin

    robot = models.load("l-exos")
    pm = robot.pinocchio_model()
    pd = pm.createData()
    frame = pm.getFrameId("end_effector", pin.FrameType.OP_FRAME)
    x0, x1 = np.array([0.225, 0.663, 0.117]), np.array([0.188, 0.882, 0.219])
    q = 0.5 * (robot.joint_lower + robot.joint_upper)
    for s in np.linspace(0.0, 1.0, 21):
        target = x0 + s * (x1 - x0)
        for _ in range(100):
            pin.framesForwardKinematics(pm, pd, q)
            error = target - pd.oMf[frame].translation
            J = pin.computeFrameJacobian(pm, pd, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3, :4]
            q = q.copy()
            q[:4] += J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(3), error)
        assert np.linalg.norm(error) < 1e-9
        assert np.all(q >= robot.joint_lower) and np.all(q <= robot.joint_upper)


def test_unknown_name():
    with pytest.raises(ModelError, match="unknown model 'exo-ul8'.*exo-ul7, l-exos"):
        models.load("exo-ul8")


def test_malformed_file_names_the_file(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelError, match="cannot load robot file '.*broken.xml'"):
        models.load(path)


def test_ball_joint_is_rejected(tmp_path):
    path = tmp_path / "ball.xml"
    path.write_text(
        '<mujoco><worldbody><body><joint name="shoulder" type="ball"/>'
        '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>'
    )
    with pytest.raises(ModelError, match="joint 'shoulder' is a ball joint"):
        models.load(path)


TWO_LINK = """
<mujoco model="two-link">
  <compiler angle="radian"/>
  <worldbody>
    <body name="link1" {placement}>
      <joint name="j1" axis="0 1 0" range="-1 1"/>
      <inertial pos="0.2 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="link2" pos="0.4 0 0">
        <joint name="j2" axis="0 1 0" range="-2 2"/>
        <inertial pos="0.15 0 0" mass="0.5" diaginertia="0.01 0.01 0.01"/>
        <site name="tip" pos="0.3 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="j1" ctrlrange="-3 3" gear="2"/></actuator>
</mujoco>
"""


def test_user_robot_loads_without_any_wiring(tmp_path):
    path = tmp_path / "two_link.xml"
    path.write_text(TWO_LINK.format(placement='pos="0 0 1"'))
    robot = models.load(path)
    assert robot.name == "two-link"
    assert [(j.name, j.actuated, j.torque_limit) for j in robot.joints] == [
        ("j1", True, 6.0),
        ("j2", False, 0.0),
    ]
    assert robot.sites == ("tip",)
    assert robot.sensors == ()
    kinematics = robot.kinematics(["tip"])
    state = _core.KinematicsState(kinematics)
    kinematics.update(np.array([0.0, np.pi / 2]), state)
    # j2 about +y turns link2 from +x to -z.
    np.testing.assert_allclose(state.position(0), [0.4, 0.0, 0.7], atol=1e-15)


def test_jointless_tilted_mount_loads(tmp_path):
    """A jointless parent with a rotation (pinocchio's MJCF reader drops it): the tip is where
    the rotation puts it."""
    path = tmp_path / "tilted.xml"
    path.write_text(
        '<mujoco><worldbody><body name="mount" pos="0 0 0.5" quat="0.9238795325112867 '
        '0.3826834323650898 0 0">'
        '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
        + TWO_LINK.split("<worldbody>")[1].split("</worldbody>")[0].format(placement="")
        + "</body></worldbody></mujoco>"
    )
    robot = models.load(path)
    kinematics = robot.kinematics(["tip"])
    state = _core.KinematicsState(kinematics)
    kinematics.update(np.array([0.0, np.pi / 2]), state)
    # In the mount: 0.4 along x, then 0.3 along -z; the mount turns -z by 45 deg about x.
    np.testing.assert_allclose(
        state.position(0), [0.4, 0.3 * np.sqrt(0.5), 0.5 - 0.3 * np.sqrt(0.5)], rtol=0, atol=1e-15
    )


def random_configurations_within(robot, count, seed):
    """Inside the limits; unlimited joints in [-pi, pi]."""
    lower = np.where(np.isfinite(robot.joint_lower), robot.joint_lower, -np.pi)
    upper = np.where(np.isfinite(robot.joint_upper), robot.joint_upper, np.pi)
    return np.random.default_rng(seed).uniform(lower, upper, size=(count, robot.nq))


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.name)
def test_corpus_model_equals_mujoco(path):
    """The controllers' C++ kinematics of every body and site (poses, site Jacobians) and the
    pinocchio model's mass matrix and gravity torques equal MuJoCo's at 20 random
    configurations, to 1e-9."""
    import pinocchio as pin

    robot = models.load(path)
    m = robot.mj_model
    data = mujoco.MjData(m)
    kinematics = robot.kinematics(list(robot.sites), list(robot.bodies))
    state = _core.KinematicsState(kinematics)
    pm = robot.pinocchio_model()
    pd = pm.createData()
    jacp, jacr, mass = np.zeros((3, m.nv)), np.zeros((3, m.nv)), np.zeros((m.nv, m.nv))
    for q in random_configurations_within(robot, 20, seed=5):
        data.qpos[:] = q
        mujoco.mj_forward(m, data)
        kinematics.update(q, state)
        for i in range(len(robot.sites)):
            mujoco.mj_jacSite(m, data, jacp, jacr, i)
            np.testing.assert_allclose(state.position(i), data.site_xpos[i], rtol=0, atol=1e-9)
            np.testing.assert_allclose(
                state.rotation(i), data.site_xmat[i].reshape(3, 3), rtol=0, atol=1e-9
            )
            np.testing.assert_allclose(
                state.jacobian(i), np.vstack([jacp, jacr]), rtol=0, atol=1e-9
            )
        for k in range(len(robot.bodies)):
            i, b = len(robot.sites) + k, k + 1
            np.testing.assert_allclose(state.position(i), data.xpos[b], rtol=0, atol=1e-9)
            np.testing.assert_allclose(
                state.rotation(i), data.xmat[b].reshape(3, 3), rtol=0, atol=1e-9
            )
        mujoco.mj_fullM(m, data, mass)
        pin_mass = pin.crba(pm, pd, q)
        np.testing.assert_allclose(
            np.triu(pin_mass) + np.triu(pin_mass, 1).T, mass, rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(pm, pd, q), data.qfrc_bias, rtol=0, atol=1e-9
        )
    assert pm.nq == m.nq and pm.nv == m.nv
    assert [pm.names[i] for i in range(1, pm.njoints)] == [j.name for j in robot.joints]


def test_corpus_covers_every_euler_sequence():
    sequences = {a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c}
    found = set()
    for path in CORPUS_DIR.glob("orient-euler-*.xml"):
        spec = mujoco.MjSpec.from_file(str(path))
        found.add("".join(spec.compiler.eulerseq))
    assert found == sequences | {s.upper() for s in sequences}


def test_pinocchio_misreading_is_caught():
    """The load-time check refuses pinocchio's own MJCF reading of a mounted arm (it drops the
    mount's placement)."""
    import pinocchio as pin

    robot = models.load(CORPUS_DIR / "mount-offsets.xml")
    misread = pin.buildModelFromMJCF(str(robot.mjcf_path)).saveToString()
    with pytest.raises(
        ModelError,
        match="pinocchio model of '.*mount-offsets.xml' differs from MuJoCo's in the pose of",
    ):
        robot_module._check_pinocchio_agrees(dataclasses.replace(robot, pinocchio_archive=misread))


@pytest.mark.parametrize("armature_error, caught", [(0.5e-9, False), (2e-9, True)])
def test_dynamics_check_threshold(armature_error, caught):
    """An armature error moves the mass matrix's diagonal by exactly that much: 0.5e-9 passes
    the 1e-9 check, 2e-9 does not."""
    robot = models.load(CORPUS_DIR / "joint-offsets.xml")
    pm = robot.pinocchio_model()
    pm.armature[1] += armature_error
    tampered = dataclasses.replace(robot, pinocchio_archive=pm.saveToString())
    if caught:
        with pytest.raises(ModelError, match="differs from MuJoCo's in the mass matrix by 2e-09"):
            robot_module._check_pinocchio_agrees(tampered)
    else:
        robot_module._check_pinocchio_agrees(tampered)


@pytest.mark.parametrize(
    "file, joint, kind", [("ball.xml", "wrist_ball", "ball"), ("free.xml", "root", "free")]
)
def test_ball_and_free_joints_are_refused_by_name(file, joint, kind):
    with pytest.raises(
        ModelError, match=f"joint '{joint}' is a {kind} joint; exoctl supports hinge and slide"
    ):
        models.load(CORPUS_DIR / "refused" / file)


def test_urdf_equals_pinocchio_urdf_reader():
    """Every link's pose (fixed-joint children included), the mass matrix and gravity equal
    pinocchio's own URDF reading at 20 random configurations (its continuous joint takes
    (cos q, sin q))."""
    import pinocchio as pin

    robot = models.load(CORPUS_DIR / "two-link.urdf")
    links = ["base_link", "link1", "bracket", "link2", "link3", "tool_link"]
    assert robot.bodies == tuple(links)
    # Effort limits make URDF joints actuated; the continuous joint is unlimited.
    assert [(j.name, j.actuated, j.torque_limit, j.range) for j in robot.joints] == [
        ("shoulder_yaw", True, 20.0, (-2.0, 2.0)),
        ("shoulder_pitch", True, 20.0, (-1.5, 1.5)),
        ("elbow", True, 10.0, (-np.inf, np.inf)),
    ]
    reference = pin.buildModelFromUrdf(str(robot.mjcf_path))
    reference_data = reference.createData()
    kinematics = robot.kinematics(["tool_link"], links[:-1])
    state = _core.KinematicsState(kinematics)
    pm = robot.pinocchio_model()
    pd = pm.createData()
    for q in random_configurations_within(robot, 20, seed=9):
        q_reference = np.concatenate([q[:2], [np.cos(q[2]), np.sin(q[2])]])
        pin.framesForwardKinematics(reference, reference_data, q_reference)
        kinematics.update(q, state)
        for i, link in enumerate(["tool_link", *links[:-1]]):
            placement = reference_data.oMf[reference.getFrameId(link, pin.FrameType.BODY)]
            np.testing.assert_allclose(state.position(i), placement.translation, rtol=0, atol=1e-9)
            np.testing.assert_allclose(state.rotation(i), placement.rotation, rtol=0, atol=1e-9)
        tool = reference.getFrameId("tool_link", pin.FrameType.BODY)
        reference_jacobian = pin.computeFrameJacobian(
            reference, reference_data, q_reference, tool, pin.LOCAL_WORLD_ALIGNED
        )
        np.testing.assert_allclose(state.jacobian(0), reference_jacobian, rtol=0, atol=1e-9)
        reference_mass = pin.crba(reference, reference_data, q_reference)
        mass = pin.crba(pm, pd, q)
        np.testing.assert_allclose(
            np.triu(mass) + np.triu(mass, 1).T,
            np.triu(reference_mass) + np.triu(reference_mass, 1).T,
            rtol=0,
            atol=1e-9,
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(pm, pd, q),
            pin.computeGeneralizedGravity(reference, reference_data, q_reference),
            rtol=0,
            atol=1e-9,
        )


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.name)
def test_models_show_and_theorem1_succeed_on_the_corpus(path, capsys):
    assert cli.main(["models", "show", str(path)]) == 0
    assert "joints" in capsys.readouterr().out
    assert (
        cli.main(
            [
                "design",
                "theorem1",
                "--robot",
                str(path),
                "--samples",
                "2000",
                "--no-refine",
                "--threads",
                "1",
                "--json",
            ]
        )
        == 0
    )
    assert '"Kp"' in capsys.readouterr().out


def test_kinematics_rejects_bad_input():
    robot = models.load("exo-ul7")
    with pytest.raises(ValueError, match="unknown frame 'elbow_sensor'"):
        robot.kinematics(["elbow_sensor"])
    kinematics = robot.kinematics(["end_effector"])
    state = _core.KinematicsState(kinematics)
    with pytest.raises(ValueError, match="q must have 7 entries, got 6"):
        kinematics.update(np.zeros(6), state)
    other = _core.KinematicsState(models.load("l-exos").kinematics(["end_effector"]))
    with pytest.raises(ValueError, match="another Kinematics"):
        kinematics.update(np.zeros(7), other)
    with pytest.raises(IndexError):
        state.position(1)


@pytest.mark.parametrize("configurations, status", [(1, 0), (0, 2)])
def test_models_check_prints_the_largest_difference(configurations, status, capsys):
    assert (
        cli.main(["models", "check", "l-exos", "--configurations", str(configurations)]) == status
    )
    captured = capsys.readouterr()
    if status == 0:
        line = captured.out.strip()
        assert line.startswith("l-exos: largest difference ") and line.endswith(
            " over 1 configurations"
        )
        assert float(line.split()[3]) < 1e-12
    else:
        assert captured.err.strip() == "exoctl: error: --configurations must be >= 1, got 0"


def test_published_servo_torque_limits_come_from_forcerange():
    """Position servos: the torque limit is the published forcerange (87 / 12 N m on the
    Panda, 150 / 28 N m on the UR5e), not the position ctrlrange."""
    panda = models.load(CORPUS_DIR / "published" / "franka-panda.xml")
    assert panda.torque_limits.tolist() == [87.0] * 4 + [12.0] * 3
    ur5e = models.load(CORPUS_DIR / "published" / "ur5e.xml")
    assert ur5e.torque_limits.tolist() == [150.0] * 3 + [28.0] * 3


def test_motor_torque_limit_is_gain_times_ctrlrange_times_gear(tmp_path):
    path = tmp_path / "geared.xml"
    path.write_text(
        TWO_LINK.format(placement="").replace(
            '<motor joint="j1" ctrlrange="-3 3" gear="2"/>',
            '<general joint="j1" ctrlrange="-3 3" gainprm="1.5" gear="2"/><motor joint="j2" '
            'ctrlrange="-4 4" '
            'forcerange="-2.5 2.5" gear="3"/>',
        )
    )
    robot = models.load(path)
    assert robot.torque_limits.tolist() == [3 * 1.5 * 2, 2.5 * 3]
