"""The human-in-the-loop plant: physical sensor readings, human models, sensors, repeatability."""

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from exoctl import _core, ik, models, sim
from exoctl.errors import ExoctlError
from exoctl.params import make

EXO_SENSORS = ["upper_arm_sensor", "forearm_sensor", "handle_sensor"]
Q0 = (0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0)


def exo_hold(robot, gravity=True, Kp=2000.0, Ki=2000.0):
    """Position hold of the EXO-UL7 task frame (fixed reference), task-space PID + g(q)."""
    params = make(
        _core.TaskSpacePipelineParams,
        task_frame="end_effector",
        sensor_frames=EXO_SENSORS,
        fusion=make(
            _core.WrenchFusionParams,
            force_weights=np.ones(3),
            torque_weights=np.ones(3),
            moment_arm=[True, True, False],
        ),
        reference=_core.ReferenceKind.fixed,
        controller=make(
            _core.TaskSpacePidParams,
            dt=1e-3,
            Kp=np.array([Kp] * 3 + [60.0] * 3 + [30.0]),
            Ki=np.array([Ki] * 3 + [60.0] * 3 + [30.0]),
            Kd=np.array([60.0] * 3 + [1.5] * 3 + [0.5]),
            torque_limit=robot.torque_limits,
            integral_limit=np.full(7, 30.0),
            gravity_compensation=gravity,
            augmentation=make(_core.AugmentedTaskSpaceParams, b=np.eye(7)[6]),
        ),
    )
    pipeline = _core.TaskSpacePipeline(str(robot.mjcf_path), params)
    return _core.PipelineController(pipeline)


def test_static_cuff_wrench_equals_the_coupling_force():
    """At rest, each cuff sensor reads the spring-damper force of its coupling plus the cuff's
    own weight, computed here from the bodies' poses alone."""
    ideal = sim.SensorConfig(
        noise=False, adc_bits=0, tare=False, counts_per_revolution=0, velocity_cutoff_hz=0
    )
    config = sim.PlantConfig(robot="exo-ul7", q0=Q0, sensors=ideal)
    plant = sim.Plant(config)
    m, d = plant.model, plant.data
    couplings = plant.couplings
    start = {}
    for c in couplings:
        r, h = plant._body(c.robot_body), plant._body("human_" + c.human_body)
        R_h = d.xmat[h].reshape(3, 3).copy()
        start[c.robot_body] = (
            r,
            h,
            R_h.T @ (d.xpos[r] - d.xpos[h]),
            d.xmat[r].reshape(3, 3).T @ R_h,
        )
    plant.run(exo_hold(plant.robot), 4.0)
    assert np.abs(d.qvel).max() < 1e-3  # at rest
    sensor_of = {
        "upper_arm_cuff": "upper_arm_sensor",
        "forearm_cuff": "forearm_sensor",
        "handle": "handle_sensor",
    }
    for c in couplings:
        r, h, human_point, R0 = start[c.robot_body]
        R_r, R_h = d.xmat[r].reshape(3, 3), d.xmat[h].reshape(3, 3)
        stretch = d.xpos[h] + R_h @ human_point - d.xpos[r]
        force = c.stiffness * stretch
        twist = Rotation.from_matrix(R_h @ R0.T @ R_r.T).as_rotvec()
        torque = c.rotational_stiffness * twist
        mass = m.body_mass[r]
        weight = mass * m.opt.gravity
        com = d.xipos[r]
        site = plant._site(sensor_of[c.robot_body])
        R_s, p_s = d.site_xmat[site].reshape(3, 3), d.site_xpos[site]
        expected_force = R_s.T @ (force + weight)
        expected_torque = R_s.T @ (torque + np.cross(com - p_s, weight))
        reading = plant.cuff_wrench(sensor_of[c.robot_body])
        assert np.linalg.norm(force) > 0.5  # the arm's weight loads every cuff
        np.testing.assert_allclose(reading[:3], expected_force, rtol=0, atol=2e-3)
        np.testing.assert_allclose(reading[3:], expected_torque, rtol=0, atol=2e-4)


def test_passive_arm_held_by_gravity_compensated_exoskeleton_stays_put():
    plant = sim.Plant(sim.PlantConfig(robot="exo-ul7", q0=Q0))
    start = plant.site_position("end_effector")
    hand_start = plant.site_position("human_hand_grip")
    log = plant.run(exo_hold(plant.robot), 5.0)
    drift = np.linalg.norm(log["task/position"] - start, axis=1)
    assert drift[-1] < 2e-4  # integral action took the arm's weight
    # While the integral builds up the sag stays below the arm's weight over K_p (2000 N/m).
    arm_weight = (0.0271 + 0.0162 + 0.0061) * 75.0 * 9.81
    assert drift.max() < arm_weight / 2000.0
    # The arm itself settles on the compliant cuffs: its hand moves less than the arm's weight
    # stretches one cuff.
    grip = plant._site("human_hand_grip")
    assert np.linalg.norm(plant.data.site_xpos[grip] - hand_start) < arm_weight / 2000.0


def test_voluntary_human_alone_reaches_its_target_along_minimum_jerk():
    """No couplings, exoskeleton holding itself away: the arm moves under its own muscles."""
    config = sim.PlantConfig(
        robot="exo-ul7",
        q0=Q0,
        couplings=(),
        human=sim.HumanConfig(mode="voluntary", joint_stiffness=0.0, joint_damping=1.0),
    )
    plant = sim.Plant(config)
    grip = plant._site("human_hand_grip")
    start = plant.data.site_xpos[grip].copy()
    goal = start + np.array([0.10, 0.05, 0.08])
    duration, dt = 1.5, 1e-3
    t = np.arange(int(3.0 / dt)) * dt
    target, _ = sim.minimum_jerk(start, goal, duration, t)
    plant.set_human_target(target)
    log = plant.run(exo_hold(plant.robot), 3.0)
    assert "human/muscle_force" in log
    hand = np.array(log["human/target"])  # logged target equals the one given
    np.testing.assert_allclose(hand, target, atol=1e-15)
    final = plant.data.site_xpos[grip]
    assert np.linalg.norm(final - goal) < 2e-3
    # Along the way the hand follows the profile with the lag of the human impedance.
    lag = np.linalg.norm(log["human/hand_position"] - target, axis=1)
    assert lag.max() < 0.03
    assert np.linalg.norm(log["human/muscle_force"][-1]) < 0.5


def test_sensor_noise_and_quantization_have_the_specified_statistics():
    sensors = sim.SensorConfig(
        noise=True,
        bias=(0.2, -0.1, 0.05, 0.0, 0.0, 0.0),
        tare=False,
        adc_bits=14,
        counts_per_revolution=2048,
        gear_ratio=20,
    )
    plant = sim.Plant(sim.PlantConfig(robot="exo-ul7", q0=Q0, sensors=sensors, seed=3))
    log = plant.run(exo_hold(plant.robot), 8.0)
    residual = (
        log["sensors/handle_sensor/wrench_measured"] - log["sensors/handle_sensor/wrench_true"]
    )[1000:]
    lsb = np.array(sim.plant.MINI40_FULL_SCALE) / 2**13
    expected_std = np.sqrt(np.array(sim.plant.MINI40_NOISE_STD) ** 2 + lsb**2 / 12)
    np.testing.assert_allclose(residual.std(axis=0), expected_std, rtol=0.05)
    standard_error = expected_std / np.sqrt(len(residual))
    assert np.all(np.abs(residual.mean(axis=0) - np.array(sensors.bias)) < 5 * standard_error)
    measured = log["sensors/handle_sensor/wrench_measured"]
    np.testing.assert_allclose(measured / lsb, np.round(measured / lsb), atol=1e-9)
    counts = log["q_measured"] * 2048 * 20 / (2 * math.pi)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.abs(log["q_measured"] - log["q"]).max() <= math.pi / (2048 * 20) + 1e-12


@pytest.mark.parametrize("order", [1, 2, 3])
def test_encoder_velocity_is_the_filtered_backward_difference(order):
    """dq_measured = `order` identical first-order low-passes of (q_k - q_k-1) / T, by scipy, while
    the L-Exos follows a joint ramp."""
    from scipy.signal import lfilter

    robot = models.load("l-exos")
    x0, normal, offset = lexos_plane()
    q0 = ik.solve_path(robot, "end_effector", [x0])[0]
    T, steps = 3e-4, 1500
    sensors = sim.SensorConfig(
        noise=False,
        counts_per_revolution=2048,
        gear_ratio=20,
        velocity_cutoff_hz=40.0,
        velocity_filter_order=order,
    )
    plant = sim.Plant(
        sim.PlantConfig(
            robot="l-exos",
            control_period=T,
            timestep=1e-4,
            q0=tuple(q0),
            human=None,
            sensors=sensors,
        )
    )
    ramp = np.linspace(0.0, 0.1, steps)
    reference = q0[:4, None] + ramp[None, :]
    controller = position_only_lexos(
        robot,
        T,
        np.full(4, 10.0),
        np.full(4, 25.0),
        np.full(4, 0.5),
        normal,
        offset,
        reference,
        np.full_like(reference, 0.1 / (steps * T)),
    )
    log = plant.run(controller, steps * T)
    q = log["q_measured"]
    raw = np.vstack([np.zeros((1, q.shape[1])), np.diff(q, axis=0) / T])
    a = 1 - math.exp(-2 * math.pi * 40.0 * T)
    expected = raw
    for _ in range(order):
        expected = lfilter([a], [1, a - 1], expected, axis=0)
    assert np.abs(raw).max() > 0.1  # the joints move: a non-trivial check
    np.testing.assert_allclose(log["dq_measured"], expected, rtol=0, atol=1e-9)


def position_only_lexos(robot, dt, Kd, alpha1, gamma1, normal, offset, q_desired, dq_desired):
    """Seed 003's law on the L-Exos's 4 actuated joints, position-only (Sec. VI-A), holding
    q_desired (4, steps) with dq_desired, built by the factory."""
    law = make(
        _core.SlidingModeParams,
        dt=dt,
        Kd=Kd,
        alpha1=alpha1,
        gamma1=gamma1,
        alpha2=4.0,
        gamma2=0.0,
        rho_position=200.0,
        rho_force=200.0,
        eta=3.1,
        beta=0.8,
        mu=10.0,
        force_control=False,
        torque_limit=robot.torque_limits[:4],
    )
    setup = make(
        _core.SlidingModeSetup,
        law=law,
        actuated=[0, 1, 2, 3],
        plane_normal=normal,
        plane_offset=offset,
        q_desired=q_desired,
        dq_desired=dq_desired,
        lambda_desired=np.zeros(q_desired.shape[1]),
    )
    return _core.SlidingModeController(str(robot.mjcf_path), setup)


def test_velocity_filter_order_out_of_range_is_refused():
    with pytest.raises(Exception, match="velocity_filter_order must be 1..4, got 5"):
        sim.Plant(
            sim.PlantConfig(
                robot="exo-ul7",
                q0=Q0,
                human=None,
                sensors=sim.SensorConfig(velocity_filter_order=5),
            )
        )


def lexos_plane():
    x0, x1 = np.array([0.225, 0.663, 0.117]), np.array([0.188, 0.882, 0.219])
    direction = (x1 - x0) / np.linalg.norm(x1 - x0)
    up = np.array([0.0, 0.0, 1.0])
    normal = up - (up @ direction) * direction
    normal /= np.linalg.norm(normal)
    return x0, normal, float(normal @ x0)


def test_handle_sensor_reads_the_constraint_force_of_a_static_balance():
    """L-Exos held 5 mm into a frictionless plane: the joint torques balance gravity and the
    contact force, so lambda = -(J_p^T n)^+ (tau - g(q)) predicts the handle sensor's reading."""
    robot = models.load("l-exos")
    x0, normal, offset = lexos_plane()
    q_line = ik.solve_path(robot, "end_effector", [x0])[0]
    dt = 3e-4
    plant = sim.Plant(
        sim.PlantConfig(
            robot="l-exos",
            control_period=dt,
            timestep=1e-4,
            q0=tuple(q_line),
            human=None,
            sensors=sim.SensorConfig(
                noise=False, adc_bits=0, tare=False, counts_per_revolution=0, velocity_cutoff_hz=0
            ),
            plane=sim.PlaneConfig(tuple(normal), offset),
        )
    )
    q_in = ik.solve_path(robot, "end_effector", [x0 - 0.003 * normal], q0=q_line)[0]
    steps = int(3.0 / dt)
    reference = np.repeat(q_in[:4, None], steps, axis=1)
    controller = position_only_lexos(
        robot,
        dt,
        np.full(4, 3.0),
        np.full(4, 10.0),
        np.zeros(4),
        normal,
        offset,
        reference,
        np.zeros_like(reference),
    )
    log = plant.run(controller, 3.0)
    assert np.abs(plant.data.qvel).max() < 1e-3
    pm = robot.pinocchio_model()
    pd = pm.createData()
    q = plant.exo_joint_angles()
    gravity = pin.computeGeneralizedGravity(pm, pd, q)[:4]
    frame = pm.getFrameId("end_effector", pin.FrameType.OP_FRAME)
    J = pin.computeFrameJacobian(pm, pd, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3, :4]
    tau = log["tau_applied"][-1]
    # tau + J^T n lambda - g = 0 (the contact pushes the handle along +n).
    j_phi = J.T @ normal
    predicted = -j_phi @ (tau - gravity) / (j_phi @ j_phi)
    R = plant.data.site_xmat[plant._site("handle_sensor")].reshape(3, 3)
    measured = normal @ (R @ plant.cuff_wrench("handle_sensor")[:3])
    handle_weight = normal @ (
        plant.model.body_mass[plant._body("handle")] * plant.model.opt.gravity
    )
    assert predicted > 1.0
    assert measured == pytest.approx(predicted + handle_weight, rel=1e-5)


def test_same_seed_gives_identical_logs():
    def run(seed):
        config = sim.PlantConfig(
            robot="exo-ul7", q0=Q0, seed=seed, human=sim.HumanConfig(tremor=sim.TremorConfig())
        )
        plant = sim.Plant(config)
        return plant.run(exo_hold(plant.robot), 0.5)

    a, b, c = run(7), run(7), run(8)
    for name in a.channels:
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(
        a["sensors/handle_sensor/wrench_measured"], c["sensors/handle_sensor/wrench_measured"]
    )


def test_consecutive_runs_continue_the_voluntary_human_target():
    """Two runs of 0.3 s and 0.5 s log exactly what one run of 0.8 s logs: the human's intended
    path goes on where the previous run stopped (scenarios run in chunks for the progress bar)."""

    def plant():
        p = sim.Plant(
            sim.PlantConfig(robot="exo-ul7", q0=Q0, seed=4, human=sim.HumanConfig(mode="voluntary"))
        )
        hand = p.site_position("human_hand_grip")
        target, _ = sim.minimum_jerk(
            hand, hand + np.array([0.08, 0.04, 0.06]), 0.8, np.arange(800) * 1e-3
        )
        p.set_human_target(target)
        return p, target

    p1, target = plant()
    whole = p1.run(exo_hold(p1.robot), 0.8)
    p2, _ = plant()
    controller = exo_hold(p2.robot)
    split = sim.Log.joined([p2.run(controller, 0.3), p2.run(controller, 0.5)])
    np.testing.assert_allclose(whole["human/target"], target, atol=1e-15)
    for name in whole.channels:
        np.testing.assert_array_equal(split[name], whole[name])


def test_tremor_shows_at_its_frequency():
    config = sim.PlantConfig(
        robot="exo-ul7",
        q0=Q0,
        human=sim.HumanConfig(
            tremor=sim.TremorConfig(frequency_hz=8.0, amplitude_nm=0.5, wander_hz=0.0)
        ),
    )
    plant = sim.Plant(config)
    log = plant.run(exo_hold(plant.robot), 4.0)
    force = log["sensors/handle_sensor/wrench_true"][1000:, :3]
    spectrum = np.abs(np.fft.rfft(force - force.mean(axis=0), axis=0)).sum(axis=1)
    frequencies = np.fft.rfftfreq(len(force), 1e-3)
    assert frequencies[np.argmax(spectrum[1:]) + 1] == pytest.approx(8.0, abs=0.3)


def test_divergence_stops_with_the_simulated_time():
    """A cuff far too stiff for the timestep (explicit spring): the state blows up."""
    stiff = tuple(
        sim.CouplingConfig(c.robot_body, c.human_body, stiffness=1e8)
        for c in sim.plant.DEFAULT_COUPLINGS["exo-ul7"]
    )
    plant = sim.Plant(sim.PlantConfig(robot="exo-ul7", q0=Q0, couplings=stiff))
    with pytest.raises(sim.SimulationDiverged, match=r"simulation diverged at t = \d+\.\d{4} s"):
        plant.run(exo_hold(plant.robot), 2.0)


def test_log_round_trips_through_hdf5(tmp_path):
    plant = sim.Plant(sim.PlantConfig(robot="exo-ul7", q0=Q0))
    log = plant.run(exo_hold(plant.robot), 0.2)
    path = log.save(tmp_path / "log.h5", robot="exo-ul7")
    loaded = sim.Log.load(path)
    assert set(loaded.channels) == set(log.channels)
    np.testing.assert_array_equal(loaded["q"], log["q"])
    assert loaded.channels["sensors/handle_sensor/wrench_measured"].unit == "N, N m"
    assert loaded.channels["sensors/handle_sensor/wrench_measured"].frame == "sensor"
    assert loaded.attributes["robot"] == "exo-ul7"
    assert not list(tmp_path.glob(".*tmp"))


def test_trajectories():
    t = np.linspace(0, 5, 11)
    x, v = sim.minimum_jerk([0.0], [1.0], 5.0, t)
    assert x[5, 0] == pytest.approx(0.5) and x[-1, 0] == 1.0 and v[0, 0] == 0.0
    assert v[5, 0] == pytest.approx(30 * 0.25 * 0.25 / 5.0)
    t, x, v = sim.back_and_forth([0.0], [1.0], 1.0, 4, 0.01)
    assert (
        len(t) == 400
        and x[99, 0] == pytest.approx(1.0, abs=1e-3)
        and x[-1, 0] == pytest.approx(0.0, abs=1e-3)
    )
    f = sim.sinusoidal_force(2.5, 0.23, 6.0, np.array([0.0, 1.5]))
    np.testing.assert_allclose(f, [2.5, 2.73])


def test_a_user_fitted_in_another_pose_first_keeps_that_pose_s_shoulder_rest_and_hand_rotation():
    # PlantConfig.human_fit_q0: the L-Exos started 30 mm above q0 holds the user of a run started in
    # q0 (its rest posture, shoulder and hand rotation on the handle), with the hand on the handle.
    robot = models.load("l-exos")
    point = np.array([0.225, 0.663, 0.117])
    q0 = ik.solve_path(robot, "end_effector", [point])[0]
    q_above = ik.solve_path(robot, "end_effector", [point + [0.0, 0.0, 0.03]], q0=q0)[0]
    human = sim.HumanConfig(mode="compliant")

    def hand_on_handle(plant):
        m, d = plant.model, plant.data
        handle = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "handle")
        hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "human_hand")
        grip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "human_hand_grip")
        rotation = d.xmat[handle].reshape(3, 3).T @ d.xmat[hand].reshape(3, 3)
        return rotation, np.linalg.norm(d.site_xpos[grip] - d.xpos[handle])

    def turn(a, b):
        return np.linalg.norm(Rotation.from_matrix(a.T @ b).as_rotvec())

    reference = sim.Plant(sim.PlantConfig(robot="l-exos", q0=tuple(q0), human=human))
    above = sim.Plant(
        sim.PlantConfig(robot="l-exos", q0=tuple(q_above), human=human, human_fit_q0=tuple(q0))
    )
    plain = sim.Plant(sim.PlantConfig(robot="l-exos", q0=tuple(q_above), human=human))
    rotation, _ = hand_on_handle(reference)
    rotation_above, gap_above = hand_on_handle(above)
    rotation_plain, _ = hand_on_handle(plain)
    np.testing.assert_allclose(above.human_rest, reference.human_rest, rtol=0, atol=1e-9)
    assert gap_above < 1e-4  # the fit's tolerance
    assert turn(rotation, rotation_above) < 0.005  # measured 0.0027 rad
    assert (
        0.01 < np.abs(above.human_joint_angles() - above.human_rest).max() < 0.3
    )  # moved 30 mm with the hand
    # Without it the fit from the bent arm lands elsewhere: 0.37 rad of hand rotation, 0.23 rad of
    # rest posture.
    assert turn(rotation, rotation_plain) > 0.1
    assert np.abs(plain.human_rest - reference.human_rest).max() > 0.1
    with pytest.raises(ExoctlError, match="human_fit_q0 must have 5 entries, got 4"):
        sim.Plant(
            sim.PlantConfig(
                robot="l-exos", q0=tuple(q_above), human=human, human_fit_q0=tuple(q0[:4])
            )
        )
