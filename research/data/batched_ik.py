"""Batched inverse kinematics in JAX on MJX kinematics: place thousands of arms at once.

Damped least squares on the pose of one site (position and orientation), over a chosen set of hinge
joints; the other joints stay where the seed puts them. Runs jitted and vmapped over targets, on the
CPU or a GPU. Used by the data generator to put the true robot's tool where a measurement group wants it.

The residual's Jacobian is either the geometric one built from the joints' world axes and anchors that the
kinematics already computes ('analytic', as `mj_jacSite` does) or JAX's forward-mode derivative of the
kinematics ('autodiff'): the same matrix up to float32 rounding, the analytic one at one kinematics pass per
iteration instead of one per joint, so ~3x faster to run and ~2x faster to trace.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from mujoco import mjx
from mujoco.mjx.warp import types as mjxw_types

from research.data.config import JACOBIANS


def kinematics_only(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` without contacts (MJX's JAX backend lacks some collision pairs; IK needs none)."""
    copy = model.__copy__()
    copy.geom_contype[:] = 0
    copy.geom_conaffinity[:] = 0
    return copy


def put_kinematics_model(model: mujoco.MjModel) -> mjx.Model:
    """`kinematics_only(model)` on the default device, for batched forward kinematics.

    Under MJX's Warp backend (the default on a GPU) each kinematics call runs without CUDA graph capture: Warp's
    capture is global to the process, so a capture taken while another thread (the trainer, with generation ahead)
    launches or copies on the card fails both. IK calls of a few thousand rows lose nothing by it."""
    no_capture = getattr(mjxw_types.GraphMode, "NONE", None)  # GraphMode is a plain int without warp installed
    return mjx.put_model(kinematics_only(model), graph_mode=no_capture)


@dataclass(frozen=True)
class IKResult:
    qpos: np.ndarray  # (B, nq) full joint vector, rad
    position_error: np.ndarray  # (B,) |site position - target|, m
    rotation_error: np.ndarray  # (B,) angle between site frame and target frame, rad


class BatchedIK:
    """Solve `site pose == target` for many targets at once by damped least squares.

    The batch is split over `devices` (default: all local devices) along a 1-D mesh 'data', so that each
    device solves its share of the targets; a batch must then be a multiple of the device count
    (`multiple`). `jacobian` is one of `JACOBIANS`: their solutions agree to float32 rounding (~1e-6 rad)."""

    def __init__(self, model: mujoco.MjModel, site: str, joints: Sequence[str], iterations: int = 60,
                 damping: float = 1e-3, rotation_weight: float = 0.1, max_step: float = 0.2,
                 devices: Sequence[jax.Device] | None = None, jacobian: str = "analytic"):
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise ValueError(f"site {site!r} not in the model")
        joint_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
        if min(joint_ids) < 0:
            raise ValueError(f"joints {[j for j, i in zip(joints, joint_ids) if i < 0]} not in the model")
        if jacobian not in JACOBIANS:
            raise ValueError(f"jacobian must be one of {JACOBIANS}, got {jacobian!r}")
        if jacobian == "analytic" and any(model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in joint_ids):
            raise ValueError("the analytic Jacobian needs hinge joints only; use jacobian='autodiff'")
        self.joint_ids = jnp.array(joint_ids)
        self.jacobian = jacobian
        self.qpos_index = jnp.array([model.jnt_qposadr[j] for j in joint_ids])
        self.lower = jnp.array([model.jnt_range[j, 0] for j in joint_ids])
        self.upper = jnp.array([model.jnt_range[j, 1] for j in joint_ids])
        self.mjx_model = put_kinematics_model(model)
        self.iterations, self.damping = iterations, damping
        self.rotation_weight, self.max_step = rotation_weight, max_step
        devices = jax.local_devices() if devices is None else list(devices)
        self.rows = NamedSharding(Mesh(np.asarray(devices), ("data",)), PartitionSpec("data"))
        self.multiple = len(devices)
        self._solve = jax.jit(jax.vmap(self.solve_one))

    def _kinematics(self, qpos: jnp.ndarray) -> mjx.Data:
        return mjx.kinematics(self.mjx_model, mjx.make_data(self.mjx_model).replace(qpos=qpos))

    def _site_pose(self, qpos: jnp.ndarray) -> tuple[jnp.ndarray, jnp.ndarray]:
        data = self._kinematics(qpos)
        return data.site_xpos[self.site_id], data.site_xmat[self.site_id].reshape(3, 3)

    def _pose_residual(self, pos: jnp.ndarray, mat: jnp.ndarray, target_pos, target_mat) -> jnp.ndarray:
        """(6,): position error (m) and weighted small-angle rotation error (rad) of site pose (pos, mat)."""
        rot = 0.5 * jnp.sum(jnp.cross(mat.T, target_mat.T), axis=0)
        return jnp.concatenate([target_pos - pos, self.rotation_weight * rot])

    def _residual(self, q_arm: jnp.ndarray, qpos: jnp.ndarray, target_pos, target_mat) -> jnp.ndarray:
        return self._pose_residual(*self._site_pose(qpos.at[self.qpos_index].set(q_arm)), target_pos, target_mat)

    def residual_and_jacobian(self, q_arm: jnp.ndarray, qpos: jnp.ndarray, target_pos: jnp.ndarray,
                              target_mat: jnp.ndarray) -> tuple[jnp.ndarray, jnp.ndarray]:
        """The residual (6,) at arm joints `q_arm` (rad; the rest of `qpos` fixed) and minus its Jacobian
        (6, n_joints), by `self.jacobian`. Analytic: a hinge with world axis a and anchor c moves the site
        position p by a x (p - c) and each axis m_k of the site frame by a x m_k per radian."""
        if self.jacobian == "autodiff":
            return (self._residual(q_arm, qpos, target_pos, target_mat),
                    -jax.jacfwd(self._residual)(q_arm, qpos, target_pos, target_mat))
        data = self._kinematics(qpos.at[self.qpos_index].set(q_arm))
        pos, mat = data.site_xpos[self.site_id], data.site_xmat[self.site_id].reshape(3, 3)
        axis, anchor = data.xaxis[self.joint_ids], data.xanchor[self.joint_ids]  # (n, 3) world frame
        d_pos = jnp.cross(axis, pos - anchor)  # (n, 3)
        d_axes = jnp.cross(axis[:, None, :], mat.T[None, :, :])  # (n, 3 axes k, 3)
        d_rot = 0.5 * jnp.sum(jnp.cross(d_axes, target_mat.T[None]), axis=1)  # (n, 3)
        jac = jnp.concatenate([d_pos, -self.rotation_weight * d_rot], axis=1).T
        return self._pose_residual(pos, mat, target_pos, target_mat), jac

    def solve_one(self, qpos: jnp.ndarray, target_pos: jnp.ndarray, target_mat: jnp.ndarray):
        """One target, traceable (vmap and jit it inside another function): seed (nq,), position (3,) m,
        rotation (3, 3), world frame -> (qpos (nq,), position error m, rotation error rad)."""
        def step(_, q_arm):
            err, jac = self.residual_and_jacobian(q_arm, qpos, target_pos, target_mat)
            lhs = jac @ jac.T + self.damping**2 * jnp.eye(6)
            dq = jac.T @ jnp.linalg.solve(lhs, err)
            dq = dq * jnp.minimum(1.0, self.max_step / (jnp.linalg.norm(dq) + 1e-12))
            return jnp.clip(q_arm + dq, self.lower, self.upper)

        q_arm = jax.lax.fori_loop(0, self.iterations, step, qpos[self.qpos_index])
        full = qpos.at[self.qpos_index].set(q_arm)
        pos, mat = self._site_pose(full)
        skew = mat.T @ target_mat - target_mat.T @ mat  # 2 sin(angle) [axis]x: exact near zero in float32
        sin = 0.5 * jnp.linalg.norm(jnp.array([skew[2, 1], skew[0, 2], skew[1, 0]]))
        cos = 0.5 * (jnp.trace(mat.T @ target_mat) - 1)
        return full, jnp.linalg.norm(pos - target_pos), jnp.arctan2(sin, cos)

    def solve(self, seed_qpos: np.ndarray, target_pos: np.ndarray, target_mat: np.ndarray) -> IKResult:
        """Seeds (B, nq), target positions (B, 3) m and rotation matrices (B, 3, 3), world frame."""
        if len(seed_qpos) % self.multiple:
            raise ValueError(f"IK batch of {len(seed_qpos)} is not a multiple of the {self.multiple} devices")
        rows = lambda a: jax.device_put(jnp.asarray(a), self.rows)  # noqa: E731
        q, pos_err, rot_err = self._solve(rows(seed_qpos), rows(target_pos), rows(target_mat))
        return IKResult(np.asarray(q, np.float64), np.asarray(pos_err), np.asarray(rot_err))
