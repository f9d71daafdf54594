"""Camera geometry: raw FOVs as in the paper, and the direct crop render equal to render-then-preprocess."""

import math

import cv2
import mujoco
import numpy as np
import pytest

from research.sim import cameras, world
from research.sim.config import SceneConfig

SCALE = 0.5
# Marker directions in the camera frame, as fractions of the crop's half-width/half-height.
FRACTIONS = [(0.0123, 0.0371), (0.8137, 0.6571), (-0.7919, 0.7033), (0.8311, -0.6877), (-0.8029, -0.7213),
             (0.4173, -0.2239)]  # irregular, so no blob sits symmetric on the pixel grid
DISTANCE = 0.4  # m along the optical axis
MARKER_GROUP = 5  # geom group of the markers: only it is rendered


def _camera_pose(model, camera):
    data = mujoco.MjData(model)
    data.joint("head_yaw").qpos, data.joint("head_pitch").qpos = SceneConfig().head_yaw, SceneConfig().head_pitch
    mujoco.mj_forward(model, data)
    return data, data.cam(camera).xpos.copy(), data.cam(camera).xmat.reshape(3, 3).copy()


def _model_with_markers(camera, spread):
    """The world plus small red spheres in view of `camera`, placed at `spread` (x/z, y/z) offsets."""
    cfg = SceneConfig(image_scale=SCALE)
    _, pos, mat = _camera_pose(world.build(cfg).model, camera)
    spec = world.build_spec(cfg)
    points = []
    for fx, fy in spread:
        p = pos + mat @ np.array([fx * DISTANCE, fy * DISTANCE, -DISTANCE])
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.0015, 0, 0], pos=p,
                                rgba=[1, 0, 0, 1], contype=0, conaffinity=0, group=MARKER_GROUP)
        points.append(p)
    spec.visual.headlight.ambient = [1, 1, 1]  # flat red markers whatever the lights
    return world.compile_spec(spec), np.array(points)


def _render(model, camera, k):
    cameras.set_intrinsics(model, camera, k)
    data, _, _ = _camera_pose(model, camera)
    r = mujoco.Renderer(model, k.height, k.width)
    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    option = mujoco.MjvOption()
    option.geomgroup[:] = 0
    option.geomgroup[MARKER_GROUP] = 1
    r.update_scene(data, camera, option)
    image = r.render().copy()
    r.close()
    return image


def _marker_centroids(image, expected):
    """Centroids (u, v) of the red blobs (continuous pixel coordinates), matched to `expected` (N, 2)."""
    red = ((image[..., 0] > 140) & (image[..., 1] < 90) & (image[..., 2] < 90)).astype(np.uint8)
    n, _, stats, cents = cv2.connectedComponentsWithStats(red)
    keep = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= 2]
    found = np.array([cents[i] + 0.5 for i in keep])
    assert len(found) == len(expected), f"found {len(found)} markers, expected {len(expected)}"
    return found[[int(np.argmin(np.linalg.norm(found - e, axis=1))) for e in expected]]


def _projections(k, model, camera, points):
    _, pos, mat = _camera_pose(model, camera)
    return np.array([cameras.project(k, pos, mat, p) for p in points])


@pytest.mark.parametrize("camera", world.CAMERAS)
def test_raw_diagonal_fov_matches_the_paper(camera):
    raw = cameras.raw_intrinsics(camera)
    half_w, half_h = raw.width / 2 / raw.fx, raw.height / 2 / raw.fy  # tangent of the half-angles
    spread = [(fx * half_w, fy * half_h) for fx, fy in FRACTIONS]
    model, points = _model_with_markers(camera, spread)
    found = _marker_centroids(_render(model, camera, raw), _projections(raw, model, camera, points))
    # Fit u = cx + fx * x/(-z), v = cy - fy * y/(-z) to the rendered markers (a measurement of the renderer).
    _, pos, mat = _camera_pose(model, camera)
    local = np.array([(p - pos) @ mat for p in points])
    a, b = local[:, 0] / -local[:, 2], local[:, 1] / -local[:, 2]
    fx, cx = np.polyfit(a, found[:, 0], 1)
    fy, cy = np.polyfit(b, found[:, 1], 1)
    measured = cameras.Intrinsics(fx, -fy, cx, cy, raw.width, raw.height).diagonal_fov_deg()
    print(f"{camera}: measured diagonal FOV {measured:.3f} deg (paper {cameras.SENSORS[camera].diagonal_fov_deg})")
    assert abs(measured - cameras.SENSORS[camera].diagonal_fov_deg) < 0.5


@pytest.mark.parametrize("camera", world.CAMERAS)
def test_direct_crop_render_equals_render_then_preprocess(camera):
    crop = cameras.crop_intrinsics(camera, SCALE)
    spread = [(fx * crop.width / 2 / crop.fx, fy * crop.height / 2 / crop.fy) for fx, fy in FRACTIONS]
    model, points = _model_with_markers(camera, spread)
    projected = _projections(crop, model, camera, points)
    direct = _marker_centroids(_render(model, camera, crop), projected)
    raw = _render(model, camera, cameras.raw_intrinsics(camera))
    processed = cameras.preprocess(raw, SCALE)
    assert processed.shape == (crop.height, crop.width, 3)
    via_raw = _marker_centroids(processed, projected)
    print(f"{camera}: fx={crop.fx:.2f} fy={crop.fy:.2f}; direct vs preprocessed max "
          f"{np.abs(direct - via_raw).max():.4f} px, direct vs projection {np.abs(direct - projected).max():.4f} px")
    np.testing.assert_array_less(np.abs(direct - via_raw), 0.5)
    np.testing.assert_array_less(np.abs(direct - projected), 0.5)


def test_crop_intrinsics_of_the_paper():
    torso = cameras.crop_intrinsics("torso", 1.0)
    assert (torso.width, torso.height) == (640, 480)
    assert torso.fy / torso.fx == pytest.approx((960 / 1080) / (1280 / 1920))  # anisotropic resize
    assert cameras.crop_size(0.25) == (160, 120)
    with pytest.raises(ValueError, match="non-integer"):
        cameras.crop_size(0.33)
    head = cameras.crop_intrinsics("head", 1.0)
    assert 2 * math.degrees(math.atan(320 / head.fx)) == pytest.approx(16.5, abs=0.1)  # horizontal FOV of the crop


def test_m4_slot_spans_several_pixels_in_the_head_view_at_640x480():
    from research.sim import placement

    model = world.build(SceneConfig(image_scale=1.0)).model
    data = mujoco.MjData(model)
    data.qpos[:] = world.READY_POSE
    mujoco.mj_kinematics(model, data)
    slot = data.site(world.slot_site(4)).xpos
    placement.aim_head(model, data, slot)
    distance = np.linalg.norm(data.site(world.HEAD_CAM_SITE).xpos - slot)
    span = cameras.crop_intrinsics("head", 1.0).fx * world.ISO1207[4].n / distance
    print(f"head camera {distance:.3f} m from the M4 slot; slot width {span:.1f} px at 640x480")
    assert 0.4 < distance < 0.6 and span >= 4
