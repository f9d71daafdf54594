"""Controller: pinocchio FK agrees with MuJoCo, SLSQP IK reaches targets, the servo converges safely.

Runs on a small 7-DOF arm built here with mujoco.MjSpec (independent of the simulated humanoid);
`test_kinematics_match_the_simulated_world` checks the real world's model when it is available.
"""

import mujoco
import numpy as np
import pytest

from research.control import safety
from research.control.config import ControlConfig
from research.control.ik import IKSolver
from research.control.kinematics import Kinematics
from research.control.servo import CONVERGED, PINNED, RUNNING, STOPPED, Servo

JOINTS = [f"j{i}" for i in range(7)]
Q0 = np.array([0.3, 0.5, -0.2, 1.0, 0.1, 0.4, -0.3])


def arm_xml() -> str:
    """A 7-DOF arm (yaw, pitch, roll, pitch, yaw, pitch, roll) in an anchor body, site 'ee' at the flange."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    parent = spec.worldbody.add_body(name="anchor")
    axes = [(0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 1, 0), (1, 0, 0)]
    lengths = [0.3, 0.05, 0.1, 0.2, 0.1, 0.1, 0.05]
    for i, (axis, length) in enumerate(zip(axes, lengths)):
        body = parent.add_body(name=f"l{i}", pos=[0, 0, length])
        body.add_joint(name=f"j{i}", axis=axis, range=[-2.5, 2.5])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.02, 0, 0], fromto=[0, 0, 0, 0, 0, 0.05])
        parent = body
    parent.add_site(name="ee", pos=[0, 0, 0.05])
    spec.compile()
    return spec.to_xml()


@pytest.fixture(scope="module")
def kin() -> Kinematics:
    return Kinematics(arm_xml(), JOINTS, "ee")


def test_forward_kinematics_matches_mujoco(kin):
    model = mujoco.MjModel.from_xml_string(arm_xml())
    data = mujoco.MjData(model)
    for q in np.random.default_rng(0).uniform(-2, 2, (5, 7)):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        p, rot = kin.pose(q)
        np.testing.assert_allclose(p, data.site("ee").xpos, atol=1e-12)
        np.testing.assert_allclose(rot.ravel(), data.site("ee").xmat, atol=1e-12)


def test_unknown_joint_or_frame_is_named(kin):
    with pytest.raises(ValueError, match="elbow"):
        Kinematics(arm_xml(), JOINTS[:6] + ["elbow"], "ee")
    with pytest.raises(ValueError, match="tool_tip"):
        Kinematics(arm_xml(), JOINTS, "tool_tip")


def test_ik_reaches_reachable_targets_within_a_micrometre(kin):
    ik = IKSolver(kin, tolerance=1e-6)
    rng = np.random.default_rng(1)
    for _ in range(30):
        target, rotation = kin.pose(Q0 + rng.normal(0, 0.05, 7))  # reachable by construction
        result = ik.solve(target, rotation, Q0)
        assert result.success and result.position_error < 1e-6, result
        assert result.rotation_error < 1e-5
        assert np.all(result.q >= kin.lower) and np.all(result.q <= kin.upper)


def test_ik_respects_joint_limits_for_an_unreachable_target(kin):
    ik = IKSolver(kin, restarts=1)
    result = ik.solve(np.array([2.0, 0.0, 0.5]), np.eye(3), Q0)  # 2 m away: out of reach
    assert not result.success and result.attempts == 2
    assert np.all(result.q >= kin.lower) and np.all(result.q <= kin.upper)


def run_kinematic_loop(kin, cfg, goal, seconds=10.0, center=None, estimate=None):
    """The servo on a perfect position-controlled arm (q = command), fed the true offset (or `estimate(true
    offset)`); `goal` is where the ee should go, `center` the workspace box centre (default: the goal)."""
    center = goal if center is None else center
    servo = Servo(cfg, IKSolver(kin, tolerance=cfg.ik_tolerance), Q0, workspace_center=center)
    per_tick = round(cfg.control_hz / cfg.estimator_hz)
    trace = [servo.command.copy()]
    q = Q0.copy()
    for step in range(int(seconds * cfg.control_hz)):
        if step % per_tick == 0:
            ee = kin.pose(q)[0]
            servo.on_estimate(ee - goal if estimate is None else estimate(ee - goal), servo.reference(q))
        if not servo.active:
            break
        q_new = servo.step()
        assert np.all(np.abs(q_new - q) <= cfg.max_joint_speed / cfg.control_hz + 1e-12)
        q = q_new
        trace.append(servo.command.copy())
    return servo, q, np.array(trace)


def test_servo_converges_within_limits(kin):
    cfg = ControlConfig(converge_threshold=2e-4, workspace_floor=0.2)  # the start lies below this goal
    p0, _ = kin.pose(Q0)
    goal = p0 + np.array([0.03, -0.04, 0.02])
    servo, q, trace = run_kinematic_loop(kin, cfg, goal)
    assert servo.log.status == CONVERGED, servo.log
    assert np.linalg.norm(kin.pose(q)[0] - goal) < 2e-4
    speeds = np.linalg.norm(np.diff(trace, axis=0), axis=1) * cfg.control_hz
    assert speeds.max() <= cfg.max_speed + 1e-12
    assert np.allclose(kin.pose(q)[1], kin.pose(Q0)[1], atol=1e-5)  # orientation held
    assert servo.log.ik_failures == 0


def test_servo_stops_on_nan_or_out_of_range_estimates(kin):
    cfg = ControlConfig()
    p0, _ = kin.pose(Q0)
    for bad, reason in [(np.array([np.nan, 0, 0]), "estimate_nan"), (np.array([0.5, 0, 0]), "estimate_out_of_range")]:
        servo = Servo(cfg, IKSolver(kin), Q0, workspace_center=p0)
        servo.on_estimate(bad, servo.reference(Q0))
        assert servo.log.status == STOPPED and servo.log.reason == reason
        np.testing.assert_array_equal(servo.step(), Q0)  # holds still


def test_workspace_box_is_never_left(kin):
    cfg = ControlConfig(workspace_half_size=0.01, workspace_floor=0.002)
    p0, _ = kin.pose(Q0)
    goal = p0 + np.array([0.05, 0.0, -0.05])  # outside the 1 cm box around p0, and below its 2 mm floor
    servo, q, trace = run_kinematic_loop(kin, cfg, goal, seconds=3.0, center=p0)
    assert np.all(np.abs(trace - p0)[:, :2] <= 0.01 + 1e-12)
    assert np.all(trace[:, 2] >= p0[2] - 0.002 - 1e-12)
    assert trace[-1, 2] == pytest.approx(p0[2] - 0.002, abs=1e-4)  # it went down to the floor, not past it


def test_a_constant_wrong_estimate_stops_at_the_box_edge_instead_of_timing_out(kin):
    """Each target is taken from the command, so an estimate stuck at 2 cm walks the tool to the box's side and
    holds it there: the servo stops with a reason that says so. Pushed down onto the floor it keeps going
    (that is how the tool presses onto the slot)."""
    cfg = ControlConfig(workspace_half_size=0.01, workspace_floor=0.002)
    p0, _ = kin.pose(Q0)

    def stuck(offset):
        return lambda truth: np.array(offset)

    servo, _, trace = run_kinematic_loop(kin, cfg, p0, seconds=5.0, estimate=stuck([0.02, 0.0, 0.0]))
    assert servo.log.status == STOPPED and servo.log.reason == PINNED, servo.log
    assert trace[-1, 0] == pytest.approx(p0[0] - 0.01, abs=1e-3) and servo.log.estimates < 50
    servo, _, trace = run_kinematic_loop(kin, cfg, p0, seconds=5.0, estimate=stuck([0.0, 0.0, 0.02]))
    assert servo.log.status == RUNNING and trace[-1, 2] == pytest.approx(p0[2] - 0.002, abs=1e-4)


def test_safety_helpers():
    assert safety.estimate_problem(np.zeros(3), 0.1) == ""
    assert safety.estimate_problem(np.array([np.inf, 0, 0]), 0.1) == "estimate_nan"
    np.testing.assert_allclose(np.linalg.norm(safety.limit_norm(np.array([3.0, 4.0]), 1.0)), 1.0)
    step = safety.limit_joint_step(np.array([1.0, -1.0]), np.zeros(2), 0.1, -np.ones(2) * 0.05, np.ones(2))
    np.testing.assert_allclose(step, [0.1, -0.05])


@pytest.mark.parametrize("override, key", [("control.control_hz=33", "control.control_hz"),
                                           ("control.reference=vision", "control.reference"),
                                           ("control.physics_dt=0.003", "control.physics_dt"),
                                           ("control.converge_threshold=0.2", "control.converge_threshold"),
                                           ("control.converge_ticks=150", "control.converge_ticks")])
def test_bad_control_config_names_the_key(override, key):
    from research.config import ConfigError, load_config

    with pytest.raises(ConfigError, match=f"'{key}'"):
        load_config(overrides=[override])


def test_ik_on_the_simulated_humanoid_arm():
    """The controller's kinematics of the real world's right arm agree with MuJoCo, and IK from trial-like
    poses reaches 1 cm targets at the held orientation within a micrometre."""
    from research.config import load_config
    from research.sim import world

    scene = world.build(load_config().scene)
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    data = mujoco.MjData(scene.model)
    q0 = np.array([-0.52, 0.23, 0.28, -1.88, 0.08, 0.87, -0.29])  # tool above the M6 screw
    data.qpos[[scene.model.joint(j).qposadr[0] for j in world.ARM_JOINTS]] = q0
    mujoco.mj_kinematics(scene.model, data)
    np.testing.assert_allclose(kin.pose(q0)[0], data.site(world.EE_SITE).xpos, atol=1e-9)
    ik = IKSolver(kin)
    p0, r0 = kin.pose(q0)
    for step in np.random.default_rng(2).normal(size=(20, 3)):
        result = ik.solve(p0 + 0.01 * step / np.linalg.norm(step), r0, q0)
        assert result.position_error < 1e-6 and result.rotation_error < 1e-5, result
