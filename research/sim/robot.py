"""The true robot versus the controller's view of it: zero-point offsets, encoders, commands.

The simulator's joint angles (MuJoCo qpos) are the TRUE angles q_true. Each robot instance has joint
zero-point calibration offsets (`randomize.RobotInstance.joint_offsets`, rad): its encoders read zero
where the true angle is `offset`, so the controller sees

    q_read = quantise(q_true - offsets)   (encoders of `bits` bits per turn)

and evaluates the NOMINAL kinematics (the world model, or pinocchio on `kinematics_xml`) at q_read.
A command q_command in the controller's frame becomes the actuator target q_true_target =
q_command + offsets; position actuators of finite stiffness track it with an error under gravity.

Functions take numpy or jax arrays (only arithmetic and `.round()` are used).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from research.sim import world


def encoder_step(bits: int) -> float:
    """Angle of one encoder count, rad (one turn = 2**bits counts)."""
    if not 1 <= bits <= 32:
        raise ValueError(f"encoder bits must be in [1, 32], got {bits}")
    return 2 * math.pi / 2**bits


def read_encoders(q_true, offsets, bits: int):
    """What the controller reads for true joint angles `q_true` (rad): offset, then quantised."""
    step = encoder_step(bits)
    return ((q_true - offsets) / step).round() * step


def true_targets(q_command, offsets):
    """Actuator targets (true joint angles, rad) for a command in the controller's frame."""
    return q_command + offsets


def robot_qpos_addresses(model: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of `world.ROBOT_JOINTS`, in that order (the order of the offsets)."""
    return model.jnt_qposadr[[model.joint(j).id for j in world.ROBOT_JOINTS]]


def command(model: mujoco.MjModel, data: mujoco.MjData, q_command: np.ndarray, offsets: np.ndarray) -> None:
    """Set the position actuators of all robot joints (`world.ROBOT_JOINTS` order) to a command given
    in the controller's frame (rad); the actuators are named after their joints."""
    ids = [model.actuator(j).id for j in world.ROBOT_JOINTS]
    lo, hi = model.actuator_ctrlrange[ids].T
    data.ctrl[ids] = np.clip(true_targets(np.asarray(q_command), np.asarray(offsets)), lo, hi)


def settle(model: mujoco.MjModel, data: mujoco.MjData, seconds: float) -> None:
    """Simulate `seconds` of dynamics (the arm moves toward its actuator targets and sags under gravity)."""
    for _ in range(max(1, round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
