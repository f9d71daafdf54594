"""Batched IK: the analytic Jacobian is the autodiff one, and both reach the same poses."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from research.config import load_config
from research.data.batched_ik import BatchedIK
from research.sim import world


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return world.build(load_config().scene).model


def _reachable_targets(model: mujoco.MjModel, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seeds (count, nq) at the ready pose and ee poses of the arm turned from it by ~0.15 rad per joint."""
    rng = np.random.default_rng(seed)
    arm = [model.joint(j).qposadr[0] for j in world.ARM_JOINTS]
    data = mujoco.MjData(model)
    pos, mat = [], []
    for _ in range(count):
        data.qpos[:] = world.READY_POSE
        data.qpos[arm] += rng.normal(0, 0.15, len(arm))
        mujoco.mj_kinematics(model, data)
        pos.append(data.site(world.EE_SITE).xpos.copy())
        mat.append(data.site(world.EE_SITE).xmat.reshape(3, 3).copy())
    return np.repeat(world.READY_POSE[None], count, 0), np.array(pos), np.array(mat)


def test_analytic_jacobian_equals_the_derivative_of_the_residual(model):
    """At random arm poses and targets the geometric Jacobian is jax.jacfwd's to float32 rounding; a wrong
    sign or a missing cross product would be off by the Jacobian's own size (~0.1-1)."""
    autodiff, analytic = (BatchedIK(model, world.EE_SITE, world.ARM_JOINTS, jacobian=j) for j in ("autodiff", "analytic"))
    seeds, pos, mat = _reachable_targets(model, 8, seed=1)
    q_arm = seeds[:, np.asarray(autodiff.qpos_index)] + np.random.default_rng(2).normal(0, 0.3, (8, 7))
    args = [jnp.asarray(a, jnp.float32) for a in (q_arm, seeds, pos, mat)]
    err_a, jac_a = jax.jit(jax.vmap(autodiff.residual_and_jacobian))(*args)
    err_b, jac_b = jax.jit(jax.vmap(analytic.residual_and_jacobian))(*args)
    np.testing.assert_allclose(err_b, err_a, rtol=0, atol=1e-6)
    assert np.abs(jac_a).max() > 0.1
    np.testing.assert_allclose(jac_b, jac_a, rtol=0, atol=2e-6)


def test_both_jacobians_reach_the_same_poses(model):
    seeds, pos, mat = _reachable_targets(model, 16, seed=3)
    results = [BatchedIK(model, world.EE_SITE, world.ARM_JOINTS, iterations=25, jacobian=j).solve(seeds, pos, mat)
               for j in ("autodiff", "analytic")]
    for result in results:
        assert result.position_error.max() < 2e-6 and result.rotation_error.max() < 2e-5
    assert np.abs(results[0].qpos - results[1].qpos).max() < 1e-5


def test_unknown_jacobian_is_refused(model):
    with pytest.raises(ValueError, match="jacobian must be one of"):
        BatchedIK(model, world.EE_SITE, world.ARM_JOINTS, jacobian="numeric")
