"""The world: names of docs/interfaces.md, ISO 1207 screws, and MuJoCo/pinocchio kinematics agreeing."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from research.sim import world
from research.sim.config import SceneConfig


@pytest.fixture(scope="module")
def nominal():
    return world.build(SceneConfig())


def test_names_of_the_interface(nominal):
    m = nominal.model
    assert [m.joint(i).name for i in range(m.njnt)] == list(world.ROBOT_JOINTS)
    assert [m.actuator(i).name for i in range(m.nu)] == list(world.ROBOT_JOINTS)
    for site in (world.EE_SITE, world.TIP_SITE, world.HEAD_CAM_SITE, *map(world.slot_site, (4, 6, 8))):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site) >= 0, site  # -1 if the model lacks it
    assert {m.camera(i).name for i in range(m.ncam)} == set(world.CAMERAS)
    assert world.slot_site(4) == "slot_M4"


@pytest.mark.parametrize("size", [4, 6, 8])
def test_screw_dimensions_are_iso1207(nominal, size):
    m, iso = nominal.model, world.ISO1207[size]
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    top = d.site(world.slot_site(size)).xpos[2]
    halves = [m.geom(f"half_head_M{size}_{s}") for s in "ab"]
    verts = [m.mesh_vert[m.mesh_vertadr[h.dataid[0]]:][:m.mesh_vertnum[h.dataid[0]]] for h in halves]
    pos = [d.geom(h.id).xpos for h in halves]
    mats = [d.geom(h.id).xmat.reshape(3, 3) for h in halves]
    world_verts = [p + v @ r.T for p, v, r in zip(pos, verts, mats)]
    slot = d.site(world.slot_site(size)).xmat.reshape(3, 3)
    local = [(w - d.site(world.slot_site(size)).xpos) @ slot for w in world_verts]  # slot frame
    both = np.concatenate(local)
    disc = m.geom(f"head_M{size}")
    bottom = d.geom(disc.id).xpos[2] - disc.size[1]
    assert np.isclose(2 * np.hypot(both[:, 0], both[:, 1]).max(), iso.dk, atol=1e-7)  # head diameter
    assert np.isclose(2 * disc.size[0], iso.dk, atol=1e-9)
    assert np.isclose(top - bottom, iso.k, atol=1e-9)  # head height
    assert np.isclose(-both[:, 2].min(), iso.t, atol=1e-9)  # slot depth
    assert np.isclose(local[0][:, 1].min() - local[1][:, 1].max(), iso.n, atol=1e-9)  # slot width (across y)
    assert np.isclose(both[:, 2].max(), 0.0, atol=1e-9)  # the site is on the top surface


def test_mujoco_and_pinocchio_forward_kinematics_agree(nominal, tmp_path):
    path = tmp_path / "robot.xml"
    path.write_text(nominal.kinematics_xml)
    pm = pin.buildModelFromMJCF(str(path))
    pd = pm.createData()
    m = nominal.model
    d = mujoco.MjData(m)
    assert [pm.names[i] for i in range(1, pm.njoints)] == list(world.ROBOT_JOINTS)
    np.testing.assert_allclose(pm.lowerPositionLimit, m.jnt_range[:, 0])
    np.testing.assert_allclose(pm.upperPositionLimit, m.jnt_range[:, 1])
    frames = {s: pm.getFrameId(s) for s in (world.TIP_SITE, world.HEAD_CAM_SITE, world.EE_SITE)}
    rng = np.random.default_rng(0)
    worst = 0.0
    for q in rng.uniform(m.jnt_range[:, 0], m.jnt_range[:, 1], size=(1000, m.nq)):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(pm, pd, q)
        for site, fid in frames.items():
            worst = max(worst, np.abs(pd.oMf[fid].translation - d.site(site).xpos).max(),
                        np.abs(pd.oMf[fid].rotation - d.site(site).xmat.reshape(3, 3)).max())
    print(f"max FK disagreement over 1000 configurations: {worst:.2e} (m and rotation-matrix units)")
    assert worst < 1e-9


def test_head_camera_site_is_the_camera(nominal):
    m = nominal.model
    d = mujoco.MjData(m)
    d.qpos[:] = 0.3
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.cam("head").xpos, d.site(world.HEAD_CAM_SITE).xpos, atol=1e-12)
    np.testing.assert_allclose(d.cam("head").xmat, d.site(world.HEAD_CAM_SITE).xmat, atol=1e-12)
