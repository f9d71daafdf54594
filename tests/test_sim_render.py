"""Renderers: preprocessed uint8 views; the tool tip on the same pixel in the classic and Warp renderers."""

import mujoco
import numpy as np
import pytest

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


@pytest.mark.parametrize("sampler", render.NOISE_SAMPLERS)
def test_sensor_effects_equal_the_plain_formula(sampler):
    """clip(rint(image * gain + noise)), computed in float32 with the noise drawn from the same rng as
    `sensor_effects` draws it: the in-place arithmetic must not move a grey level."""
    image = np.random.default_rng(0).integers(0, 256, (60, 80, 3), dtype=np.uint8)
    rng = np.random.default_rng(5)
    if sampler == "normal":
        noise = rng.normal(0.0, 3.0, size=image.shape).astype(np.float32)
    else:
        noise = render.gaussian_quantiles()[rng.integers(0, 1 << 16, size=image.shape, dtype=np.uint16)] * np.float32(3.0)
    plain = np.clip(np.rint(image.astype(np.float32) * 1.13 + noise), 0, 255).astype(np.uint8)
    np.testing.assert_array_equal(render.sensor_effects(image, np.random.default_rng(5), 3.0, 1.13, sampler), plain)


def test_quantile_noise_has_the_normal_distribution():
    """The 'quantile' sampler draws the same distribution as 'normal' (mean, std, tails to 4 sigma), and the
    same rng gives the same noise; an unknown sampler is an error naming it."""
    image = np.full((200, 300, 3), 100, np.uint8)
    noise = render.sensor_effects(image, np.random.default_rng(1), 10.0, 1.0, "quantile").astype(float) - 100
    assert abs(noise.mean()) < 0.1 and abs(noise.std() - 10.0) < 0.1
    assert 0.0015 < np.mean(np.abs(noise) > 30.5) < 0.0035  # P(|z| > 3.05) = 0.0023
    assert np.abs(noise).max() <= 44
    again = render.sensor_effects(image, np.random.default_rng(1), 10.0, 1.0, "quantile").astype(float) - 100
    np.testing.assert_array_equal(noise, again)
    with pytest.raises(ValueError, match="uniform"):
        render.sensor_effects(image, np.random.default_rng(1), 10.0, 1.0, "uniform")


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
