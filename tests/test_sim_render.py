"""Renderers: preprocessed uint8 views; the tool tip on the same pixel in the classic and Warp renderers."""

import mujoco
import numpy as np

from research.sim import randomize, render, world
from research.sim.config import SceneConfig


TIP_GEOMS = ("bit", "blade")


def _tip_centroid(segmentation, model):
    """Centroid (u, v) of the pixels showing the bit and blade, continuous pixel coordinates."""
    ys, xs = np.nonzero(np.isin(segmentation, [model.geom(g).id for g in TIP_GEOMS]))
    assert len(xs) >= 10, f"tool tip not visible ({len(xs)} pixels)"
    return np.array([xs.mean() + 0.5, ys.mean() + 0.5])


def _qpos(model, groups):
    qs = np.tile(world.READY_POSE, (len(groups), 1))
    qs[:, [world.ROBOT_JOINTS.index(j) for j in world.HEAD_JOINTS]] = [g.head_angles for g in groups]
    return qs


def test_classic_views_are_preprocessed_uint8():
    cfg = SceneConfig()
    model = world.build(cfg).model
    data = mujoco.MjData(model)
    data.qpos[:] = world.READY_POSE
    with render.ClassicRenderer(model) as renderer:
        views = renderer.views(data)
    assert set(views) == set(world.CAMERAS)
    for image in views.values():
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        assert image.std() > 5  # not blank


def test_sensor_effects_are_deterministic_per_rng():
    image = np.full((4, 5, 3), 100, np.uint8)
    a = render.sensor_effects(image, np.random.default_rng(1), 3.0, 1.1)
    b = render.sensor_effects(image, np.random.default_rng(1), 3.0, 1.1)
    np.testing.assert_array_equal(a, b)
    assert abs(a.mean() - 110) < 2 and a.std() > 1


def test_sensor_effects_equal_the_plain_formula_in_numpy_and_jax():
    """clip(rint(image * gain + noise)) in float32, the noise one of the 2^16 quantiles per pixel value drawn
    from the same rng as `sensor_effects` draws it; `exposed` gives the same bytes on jax arrays (the device
    executor's path)."""
    import jax.numpy as jnp

    image = np.random.default_rng(0).integers(0, 256, (60, 80, 3), dtype=np.uint8)
    noise = render.gaussian_quantiles()[np.random.default_rng(5).integers(0, 1 << 16, size=image.shape,
                                                                          dtype=np.uint16)] * np.float32(3.0)
    plain = np.clip(np.rint(image.astype(np.float32) * 1.13 + noise), 0, 255).astype(np.uint8)
    np.testing.assert_array_equal(render.sensor_effects(image, np.random.default_rng(5), 3.0, 1.13), plain)
    on_device = render.exposed(jnp.asarray(image), jnp.float32(1.13), jnp.asarray(noise))
    assert on_device.dtype == jnp.uint8
    np.testing.assert_array_equal(np.asarray(on_device), plain)


def test_quantile_noise_has_the_normal_distribution():
    """The camera noise has the normal distribution of its std (mean, std, tails to 4 sigma), and the same rng
    gives the same noise."""
    image = np.full((200, 300, 3), 100, np.uint8)
    noise = render.sensor_effects(image, np.random.default_rng(1), 10.0, 1.0).astype(float) - 100
    assert abs(noise.mean()) < 0.1 and abs(noise.std() - 10.0) < 0.1
    assert 0.0015 < np.mean(np.abs(noise) > 30.5) < 0.0035  # P(|z| > 3.05) = 0.0023
    assert np.abs(noise).max() <= 44
    again = render.sensor_effects(image, np.random.default_rng(1), 10.0, 1.0).astype(float) - 100
    np.testing.assert_array_equal(noise, again)


def test_tool_tip_on_the_same_pixel_in_classic_and_warp():
    cfg = SceneConfig()
    model = world.build(cfg).model
    rng = np.random.default_rng(2)
    groups = [randomize.sample_group(cfg, rng, size) for size in (4, 8)]
    fields = randomize.batch_fields(model, groups)
    qpos = _qpos(model, groups)
    warp = render.WarpRenderer(model, len(groups), segmentation=True)
    warp_seg = warp.segment(qpos, fields)
    warp_rgb = warp.render(qpos, fields)
    worst = 0.0
    for i, group in enumerate(groups):
        m = randomize.apply(model, group)
        data = mujoco.MjData(m)
        data.qpos[:] = qpos[i]
        with render.ClassicRenderer(m) as renderer:
            classic = {camera: renderer.segment(data, camera) for camera in world.CAMERAS}
            classic_rgb = renderer.views(data)
        for camera in world.CAMERAS:
            a, b = _tip_centroid(classic[camera], m), _tip_centroid(warp_seg[camera][i], m)
            worst = max(worst, np.abs(a - b).max())
            assert np.abs(a - b).max() < 1.0, (camera, a, b)
            assert warp_rgb[camera][i].shape == classic_rgb[camera].shape
            assert np.abs(warp_rgb[camera][i].astype(float) - classic_rgb[camera]).mean() < 40  # same scene
    print(f"tool tip (bit + blade pixels) classic vs Warp: max {worst:.3f} px")


def test_frustum_culling_changes_no_pixel():
    """Views drawn with only the geoms `in_frustum` equal MuJoCo's own render of every geom, over randomised
    worlds and joint angles; the culling keeps every geom the camera sees, and does leave geoms out."""
    cfg = SceneConfig()
    nominal = world.build(cfg).model
    rng = np.random.default_rng(3)
    head = [world.ROBOT_JOINTS.index(j) for j in world.HEAD_JOINTS]
    culled = 0
    for size in (4, 6, 8):
        model = randomize.apply(nominal, randomize.sample_group(cfg, rng, size))
        data = mujoco.MjData(model)
        plain = mujoco.Renderer(model, 120, 160)
        plain.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        plain.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        with render.ClassicRenderer(model) as renderer:
            for _ in range(3):
                data.qpos[:] = world.READY_POSE + rng.normal(0, 0.1, model.nq)
                data.qpos[head] = rng.uniform(model.jnt_range[head, 0], model.jnt_range[head, 1]) / 2
                for camera in world.CAMERAS:
                    view = renderer.render(data, camera)
                    plain.update_scene(data, camera)
                    np.testing.assert_array_equal(view, plain.render())
                    keep = render.in_frustum(model, data, model.camera(camera).id)
                    seen = np.unique(renderer.segment(data, camera))
                    assert keep[seen[seen >= 0]].all()
                    culled += int((~keep).sum())
        plain.close()
    assert culled > 0


def test_mjx_batch_vmaps_over_models():
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    cfg = SceneConfig()
    nominal = world.build(cfg).model
    rng = np.random.default_rng(5)
    groups = [randomize.sample_group(cfg, rng, s) for s in (4, 8)]
    batched, in_axes = render.mjx_batch(mjx.put_model(nominal), randomize.batch_fields(nominal, groups))
    qpos = jnp.asarray(world.READY_POSE, jnp.float32)
    kinematics = jax.vmap(lambda mx: mjx.kinematics(mx, mjx.make_data(nominal).replace(qpos=qpos)),
                          in_axes=(in_axes,))
    sites = np.asarray(jax.jit(kinematics)(batched).site_xpos)
    for i, group in enumerate(groups):
        model = randomize.apply(nominal, group)
        data = mujoco.MjData(model)
        data.qpos[:] = world.READY_POSE
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(sites[i], data.site_xpos, atol=1e-6)  # float32
