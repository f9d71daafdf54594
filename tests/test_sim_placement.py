"""Placement: DLS IK puts the tool tip on the slot with the blade along it; the head aims at a point."""

import mujoco
import numpy as np
import pytest

from research.sim import cameras, placement, randomize, robot, world
from research.sim.config import SceneConfig


@pytest.mark.parametrize("size", [4, 6, 8])
def test_tool_tip_reaches_the_slot_with_misalignment(size):
    cfg = SceneConfig()
    group = randomize.sample_group(cfg, np.random.default_rng(size), size)
    model = randomize.apply(world.build(cfg).model, group)
    data = mujoco.MjData(model)
    data.qpos[robot.robot_qpos_addresses(model)] = world.READY_POSE
    pos, mat = placement.tool_target(model, data, size, offset=(0.0, 0.0, 0.01), misalignment=group.misalignment)
    result = placement.solve_ik(model, data, world.TIP_SITE, pos, mat)
    assert result.converged(), result
    tip = data.site(world.TIP_SITE)
    slot_pos, slot_mat = placement.slot_frame(model, data, size)
    np.testing.assert_allclose(tip.xpos - slot_pos, [0, 0, 0.01], atol=1e-5)
    blade, slot = tip.xmat.reshape(3, 3)[:, 0], slot_mat[:, 0]
    angle = np.arccos(np.clip(abs(blade @ slot), 0, 1))
    assert angle <= cfg.misalignment + 1e-4  # the blade lies along the slot up to the misalignment
    lo, hi = model.jnt_range[:7].T
    assert np.all(result.q >= lo) and np.all(result.q <= hi)


def test_aim_head_centres_the_point_in_the_head_view():
    cfg = SceneConfig()
    model = world.build(cfg).model
    data = mujoco.MjData(model)
    data.qpos[:] = world.READY_POSE
    point = np.array([0.45, -0.02, 0.08])
    placement.aim_head(model, data, point)
    mujoco.mj_forward(model, data)
    k = cameras.crop_intrinsics("head", cfg.image_scale)
    uv = cameras.project(k, data.cam("head").xpos, data.cam("head").xmat.reshape(3, 3), point)
    np.testing.assert_allclose(uv, [k.cx, k.cy], atol=0.05)
