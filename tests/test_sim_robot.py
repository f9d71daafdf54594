"""The controller's view of the robot: mm-level absolute error from calibration, sub-0.3 mm differences."""

import mujoco
import numpy as np

from research.sim import placement, randomize, robot, world
from research.sim.config import SceneConfig


def _ee(model, data, q):
    """ee position (m) and orientation of the nominal kinematics at robot joint angles q."""
    data.qpos[robot.robot_qpos_addresses(model)] = q
    mujoco.mj_kinematics(model, data)
    return data.site(world.EE_SITE).xpos.copy(), data.site(world.EE_SITE).xmat.reshape(3, 3).copy()


def _tip(model, data, q):
    data.qpos[robot.robot_qpos_addresses(model)] = q
    mujoco.mj_kinematics(model, data)
    return data.site(world.TIP_SITE).xpos.copy()


def test_encoders_quantise_after_the_offset():
    step = robot.encoder_step(14)
    q = np.array([0.1, -0.2])
    read = robot.read_encoders(q, np.array([0.01, 0.0]), 14)
    assert np.all(np.abs(read - (q - [0.01, 0.0])) <= step / 2 + 1e-15)
    np.testing.assert_allclose(read / step, np.round(read / step))
    np.testing.assert_allclose(robot.true_targets(read, np.array([0.01, 0.0])), read + [0.01, 0.0])


def test_labels_cancel_calibration_error():
    """Absolute ee error of the controller's model ~ mm; the label of a few-cm move ~ 0.1 mm."""
    cfg = SceneConfig()
    nominal = world.build(cfg).model
    rng = np.random.default_rng(7)
    absolute, difference = [], []
    arm = [world.ROBOT_JOINTS.index(j) for j in world.ARM_JOINTS]
    for _ in range(12):
        offsets = randomize.sample_robot(cfg, rng).joint_offsets
        group = randomize.sample_group(cfg, rng, 6)
        true_model = randomize.apply(nominal, group)  # the true grasp; kinematics at true angles
        data, ctrl = mujoco.MjData(true_model), mujoco.MjData(nominal)
        data.qpos[robot.robot_qpos_addresses(true_model)] = world.READY_POSE
        pos, mat = placement.tool_target(true_model, data, 6, misalignment=group.misalignment)
        placement.solve_ik(true_model, data, world.TIP_SITE, pos, mat)  # teleoperated benchmark
        q_a = data.qpos[robot.robot_qpos_addresses(true_model)].copy()
        read_a = robot.read_encoders(q_a, offsets, cfg.encoder_bits)
        ee_a, rot_a = _ee(nominal, ctrl, read_a)
        absolute.append(np.linalg.norm(ee_a - _ee(nominal, ctrl, q_a)[0]))
        # The controller moves its ee by a few cm at fixed orientation (in its own model).
        move = rng.uniform(-0.03, 0.03, size=3)
        ctrl.qpos[robot.robot_qpos_addresses(nominal)] = read_a
        placement.solve_ik(nominal, ctrl, world.EE_SITE, ee_a + move, rot_a)
        q_cmd = ctrl.qpos[robot.robot_qpos_addresses(nominal)].copy()
        q_b = q_a.copy()
        q_b[arm] = robot.true_targets(q_cmd, offsets)[arm]
        read_b = robot.read_encoders(q_b, offsets, cfg.encoder_bits)
        label = _ee(nominal, ctrl, read_b)[0] - ee_a
        truth = _tip(true_model, data, q_b) - _tip(true_model, data, q_a)
        difference.append(np.linalg.norm(label - truth))
    absolute, difference = np.array(absolute) * 1e3, np.array(difference) * 1e3
    print(f"controller ee absolute error: median {np.median(absolute):.2f} mm, max {absolute.max():.2f} mm; "
          f"label (few-cm difference) error: median {np.median(difference):.3f} mm, max {difference.max():.3f} mm")
    assert 1.0 < np.median(absolute) < 10.0
    assert np.max(difference) < 0.3


def test_position_actuators_track_with_an_error_under_gravity():
    model = world.build(SceneConfig()).model
    data = mujoco.MjData(model)
    data.qpos[robot.robot_qpos_addresses(model)] = world.READY_POSE
    mujoco.mj_kinematics(model, data)
    tip_commanded = data.site(world.TIP_SITE).xpos.copy()
    offsets = np.zeros(len(world.ROBOT_JOINTS))
    robot.command(model, data, world.READY_POSE, offsets)
    robot.settle(model, data, 1.5)
    q = data.qpos[robot.robot_qpos_addresses(model)]
    sag = np.abs(q - world.READY_POSE)[:7]
    print(f"gravity sag: max joint {sag.max():.4f} rad, tool tip "
          f"{np.linalg.norm(data.site(world.TIP_SITE).xpos - tip_commanded) * 1e3:.1f} mm")
    assert 1e-3 < sag.max() < 0.05  # rad: a real but bounded tracking error
    assert np.abs(data.qvel).max() < 1e-2  # settled
