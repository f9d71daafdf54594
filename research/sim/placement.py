"""Placing the robot on CPU MuJoCo: damped-least-squares IK of a site, aiming the head, and checking
that points (tool tip, slot centre) are in both cameras' network views.

Frames: world = torso frame, metres, radians. All functions read and write `data.qpos` of the
given joints only, and leave `data` with its kinematics updated (`mj_kinematics`, `mj_comPos`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from research.sim import cameras, world

VIEW_MARGIN = 0.04  # a point "in view" lies this fraction of the image size inside every border


@dataclass(frozen=True)
class IKResult:
    """Joint angles found (rad, in `joints` order) and the remaining errors (m, rad)."""

    q: np.ndarray
    position_error: float
    rotation_error: float
    iterations: int

    def converged(self, pos_tol: float = 1e-5, rot_tol: float = 1e-4) -> bool:
        return self.position_error <= pos_tol and self.rotation_error <= rot_tol


def _ids(model: mujoco.MjModel, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(qpos addresses, dof addresses) of hinge `joints`."""
    ids = [model.joint(j).id for j in joints]
    return model.jnt_qposadr[ids], model.jnt_dofadr[ids]


def _kinematics(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Frames and the quantities site Jacobians need (mj_jacSite reads cdof from mj_comPos)."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)


def rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Rotation vector (rad, world frame) that takes orientation `current` to `target` (3x3 each)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (target @ current.T).ravel())
    vel = np.zeros(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


def solve_ik(model: mujoco.MjModel, data: mujoco.MjData, site: str, target_pos: np.ndarray,
             target_mat: np.ndarray | None = None, joints: tuple[str, ...] = world.ARM_JOINTS,
             iterations: int = 200, damping: float = 1e-2, rot_weight: float = 0.3,
             max_step: float = 0.1) -> IKResult:
    """Move `joints` (seeded with `data.qpos`) so that site `site` reaches `target_pos` (m, world) and,
    if given, orientation `target_mat` (3x3, site axes as columns). Joint limits are respected by
    clipping each step (at most `max_step` rad per joint). `rot_weight` (m/rad) weighs orientation
    against position."""
    qadr, dadr = _ids(model, joints)
    lo, hi = model.jnt_range[[model.joint(j).id for j in joints]].T
    sid = model.site(site).id
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    pos_err, rot_err = np.inf, 0.0
    for it in range(iterations):
        _kinematics(model, data)
        err_p = target_pos - data.site_xpos[sid]
        mujoco.mj_jacSite(model, data, jacp, jacr, sid)
        if target_mat is None:
            err, jac = err_p, jacp[:, dadr]
            err_r = np.zeros(3)
        else:
            err_r = rotation_error(target_mat, data.site_xmat[sid].reshape(3, 3))
            err = np.concatenate([err_p, rot_weight * err_r])
            jac = np.vstack([jacp[:, dadr], rot_weight * jacr[:, dadr]])
        pos_err, rot_err = float(np.linalg.norm(err_p)), float(np.linalg.norm(err_r))
        if pos_err < 1e-9 and rot_err < 1e-8:
            break
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(len(err)), err)
        step *= min(1.0, max_step / np.abs(step).max())
        data.qpos[qadr] = np.clip(data.qpos[qadr] + step, lo, hi)
    mujoco.mj_kinematics(model, data)
    return IKResult(data.qpos[qadr].copy(), pos_err, rot_err, it + 1)


def slot_frame(model: mujoco.MjModel, data: mujoco.MjData, size: int) -> tuple[np.ndarray, np.ndarray]:
    """(position, 3x3 orientation) of the slot-centre site of screw M`size`: x along the slot, z up."""
    sid = model.site(world.slot_site(size)).id
    mujoco.mj_kinematics(model, data)
    return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()


def tool_target(model: mujoco.MjModel, data: mujoco.MjData, size: int, offset=(0.0, 0.0, 0.0),
                misalignment=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Target pose of the tool-tip site: the slot centre plus `offset` (m, world), the blade along the
    slot and the tool axis along the screw axis, turned by rotation vector `misalignment` (rad, world).
    Of the two blade directions that fit the slot, the one nearer the tool's current one is taken."""
    pos, mat = slot_frame(model, data, size)
    tip_x = data.site(world.TIP_SITE).xmat.reshape(3, 3)[:, 0]
    if tip_x @ mat[:, 0] < 0:
        mat = mat @ np.diag([-1.0, -1.0, 1.0])  # the slot turned by pi about its axis
    turn = np.zeros(9)
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, _unit(misalignment), float(np.linalg.norm(misalignment)))
    mujoco.mju_quat2Mat(turn, quat)
    return pos + np.asarray(offset, float), turn.reshape(3, 3) @ mat


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.array([1.0, 0.0, 0.0])


def aim_head(model: mujoco.MjModel, data: mujoco.MjData, point: np.ndarray, iterations: int = 50) -> np.ndarray:
    """Set the head joints so the head camera's optical axis passes through `point` (m, world);
    returns (yaw, pitch) in rad."""
    qadr, dadr = _ids(model, world.HEAD_JOINTS)
    lo, hi = model.jnt_range[[model.joint(j).id for j in world.HEAD_JOINTS]].T
    sid = model.site(world.HEAD_CAM_SITE).id
    jacr = np.zeros((3, model.nv))
    for _ in range(iterations):
        _kinematics(model, data)
        view = -data.site_xmat[sid].reshape(3, 3)[:, 2]
        want = _unit(point - data.site_xpos[sid])
        err = np.cross(view, want)  # rotation (small-angle) taking the view axis onto the point
        if np.linalg.norm(err) < 1e-10:
            break
        mujoco.mj_jacSite(model, data, None, jacr, sid)
        jac = jacr[:, dadr]
        data.qpos[qadr] = np.clip(data.qpos[qadr] + np.linalg.lstsq(jac, err, rcond=None)[0], lo, hi)
    mujoco.mj_kinematics(model, data)
    return data.qpos[qadr].copy()


def in_views(model: mujoco.MjModel, data: mujoco.MjData, points, image_scale: float,
             margin: float = VIEW_MARGIN) -> bool:
    """True if every point (world frame, m) projects inside both preprocessed network views, `margin` (a
    fraction of the image size) clear of every border (`cameras.in_view`). Reads the cameras' poses from
    `data` (call `mj_kinematics` and `mj_camlight` first)."""
    points = np.asarray(points, float).reshape(-1, 3)
    for cam in world.CAMERAS:
        i = model.camera(cam).id
        if not cameras.in_view(cameras.crop_intrinsics(cam, image_scale), data.cam_xpos[i],
                               data.cam_xmat[i].reshape(3, 3), points, margin):
            return False
    return True
