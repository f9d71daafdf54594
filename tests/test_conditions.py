"""Evaluation conditions: each changes what it says in the trial's world, and nothing else.

A level's trial is compared with the nominal trial of the same seed: the same group, the same start, the same
camera noise; only what the condition names may differ (model fields, the true robot, the views' pixels)."""

import math

import mujoco
import numpy as np
import pytest

from research._validate import ConfigError
from research.config import load_config, replace
from research.control.kinematics import Kinematics
from research.evaluate import conditions
from research.evaluate.conditions import CONDITIONS, NOMINAL, levels
from research.evaluate.plant import place_start, setup_trial, trial_world
from research.evaluate.trial import TrialSpec
from research.sim import cameras, randomize, render, world

SPEC = TrialSpec(6, 1_000_000)


def tiny(scale=0.1, *overrides):
    return load_config(overrides=[f"scene.image_scale={scale}", "eval.workers=1", "eval.gif_trials=0", *overrides])


def trial(config, level, spec=SPEC):
    """(the level's config, its trial world, the trial set up) for the level's trial of `spec`."""
    config = replace(config, list(level.overrides))
    scene = trial_world(config, level.transform)
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    return config, scene, setup_trial(scene, config, spec, kin, level.transform)


def model_differences(a: mujoco.MjModel, b: mujoco.MjModel) -> set[str]:
    """Names of the model arrays that differ between `a` and `b` (in shape or in any value)."""
    out = set()
    for name in dir(a):
        value = getattr(a, name) if not name.startswith("_") else None
        if isinstance(value, np.ndarray):
            other = getattr(b, name)
            if value.shape != other.shape or not np.array_equal(value, other, equal_nan=True):
                out.add(name)
    return out


def level(name, value):
    return CONDITIONS[name].level(value)


@pytest.fixture(scope="module")
def nominal():
    config = tiny()
    _, scene, t = trial(config, NOMINAL)
    yield config, scene, t
    t.plant.close()


def test_the_nominal_level_is_the_trial_without_a_condition(nominal):
    config, scene, t = nominal
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    plain = setup_trial(trial_world(config), config, SPEC, kin)
    assert model_differences(plain.plant.model, t.plant.model) == set()
    np.testing.assert_array_equal(plain.plant.data.qpos, t.plant.data.qpos)
    group = place_start(scene, config, SPEC)[2]
    fields = randomize.batch_fields(scene.model, [group])  # what a batch renderer gets for the trial's world
    assert set(t.plant.fields) == set(fields)
    for name in fields:
        np.testing.assert_array_equal(t.plant.fields[name], fields[name])


def test_a_suite_names_known_conditions_and_levels_they_can_take():
    suite = {"light_intensity": [0.25, 3], "screw_size": [3, 5], "start_distance": [[100, 125]]}
    assert [(lv.condition, lv.label) for lv in levels(suite)] == [
        ("nominal", "nominal"), ("light_intensity", "x0.25"), ("light_intensity", "x3"), ("screw_size", "M3"),
        ("screw_size", "M5"), ("start_distance", "100-125 mm")]
    assert [lv.label for lv in levels(suite, ["screw_size"])] == ["nominal", "M3", "M5"]
    for bad, key in (({"lighting": [1]}, "robustness.lighting"), ({"screw_size": [7]}, "robustness.screw_size"),
                     ({"start_distance": [100]}, "robustness.start_distance"),
                     ({"encoder_bits": [12.5]}, "robustness.encoder_bits"), ({"clutter": []}, "robustness.clutter")):
        with pytest.raises(ConfigError, match=key):
            levels(bad)
    with pytest.raises(ConfigError, match="not in the robustness config"):
        levels(suite, ["occluder"])


def views(t):
    """The trial's clean head and torso views (no exposure or noise) and their geom-id masks."""
    with render.ClassicRenderer(t.plant.model) as r:
        return ({c: r.render(t.plant.data, c) for c in world.CAMERAS},
                {c: r.segment(t.plant.data, c) for c in world.CAMERAS})


@pytest.mark.parametrize("factor", [0.25, 3.0])
def test_light_intensity_scales_the_drawn_lights_and_nothing_else(nominal, factor):
    config, _, base = nominal
    _, _, t = trial(config, level("light_intensity", factor))
    assert model_differences(base.plant.model, t.plant.model) == {"light_diffuse", "light_ambient"}
    for name in ("light_diffuse", "light_ambient"):  # clipped to 1, where the renderer saturates
        np.testing.assert_allclose(getattr(t.plant.model, name), np.minimum(factor * getattr(base.plant.model, name), 1))
    if factor > 1:  # the key light's ambient beyond the brightest training draws (nominal 0.25, gain up to 1.3)
        assert t.plant.model.light_ambient.max() > 1.3 * world.LIGHTS["key"]["ambient"][0]
    np.testing.assert_array_equal(t.plant.data.qpos, base.plant.data.qpos)
    before, after = (sum(v.mean() for v in views(x)[0].values()) for x in (base, t))
    assert (after < 0.5 * before) if factor < 1 else (after > 1.15 * before)
    for name in ("light_diffuse", "light_ambient"):  # a batch renderer gets them too
        np.testing.assert_array_equal(t.plant.fields[name][0], getattr(t.plant.model, name))


@pytest.mark.parametrize("degrees", [45, 60])
def test_light_direction_turns_every_light_beyond_the_training_range_and_nothing_else(nominal, degrees):
    config, _, base = nominal
    assert degrees > math.degrees(conditions.training_light_turn())  # beyond every direction training drew
    _, _, t = trial(config, level("light_direction", degrees))
    assert model_differences(base.plant.model, t.plant.model) == {"light_dir"}
    for name, light in world.LIGHTS.items():
        nominal_dir = np.asarray(light["dir"]) / np.linalg.norm(light["dir"])
        turned = t.plant.model.light_dir[t.plant.model.light(name).id]
        assert np.linalg.norm(turned) == pytest.approx(1.0)
        assert math.degrees(math.acos(np.clip(turned @ nominal_dir, -1, 1))) == pytest.approx(degrees)
    other = trial(config, level("light_direction", degrees), TrialSpec(6, 1_000_001))[2].plant.model
    assert not np.allclose(other.light_dir, t.plant.model.light_dir)  # a random axis per trial
    np.testing.assert_array_equal(t.plant.fields["light_dir"][0], t.plant.model.light_dir)


def screw_centroid(t, camera):
    """Pixel (u, v) of the centre of the target screw's head as the view shows it (mean over its mask), and
    the mask's area in pixels."""
    _, masks = views(t)
    model, size = t.plant.model, t.plant.screw
    ids = [model.geom(f"head_M{size}").id, *(model.geom(f"half_head_M{size}_{s}").id for s in "ab")]
    rows, cols = np.nonzero(np.isin(masks[camera], ids))
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5]), len(rows)


def slot_pixel(t, camera, scale):
    """Pixel (u, v) where the pinhole model of the view (`cameras.crop_intrinsics`) puts the slot centre."""
    model, data = t.plant.model, t.plant.data
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    cam = model.camera(camera).id
    return cameras.project(cameras.crop_intrinsics(camera, scale), data.cam_xpos[cam], data.cam_xmat[cam],
                           data.site_xpos[t.plant.slot])


@pytest.mark.parametrize("name, value, camera, scale", [("head_camera_shift", 3, "head", 0.25),
                                                        ("head_camera_tilt", 1.0, "head", 0.25),
                                                        ("torso_camera_shift", 10, "torso", 0.5)])
def test_a_camera_mount_shift_moves_the_slot_in_its_view_as_the_pinhole_model_predicts(name, value, camera, scale):
    """The camera moves by the level (and nothing else changes: the other camera, the robot, the start); the
    screw's image moves by what projecting the slot centre through the moved camera predicts (the torso view at
    scale 0.5, where the screw covers ~160 pixels)."""
    config = tiny(scale)
    _, _, base = trial(config, NOMINAL)
    _, _, t = trial(config, level(name, value))
    assert model_differences(base.plant.model, t.plant.model) == {"cam_pos" if name.endswith("shift") else "cam_quat"}
    moved = [i for i in range(t.plant.model.ncam) if not np.array_equal(t.plant.model.cam_pos[i], base.plant.model.cam_pos[i])
             or not np.array_equal(t.plant.model.cam_quat[i], base.plant.model.cam_quat[i])]
    assert moved == [t.plant.model.camera(camera).id]
    np.testing.assert_array_equal(t.plant.data.qpos, base.plant.data.qpos)
    cam = moved[0]
    shift = np.linalg.norm(t.plant.model.cam_pos[cam] - base.plant.model.cam_pos[cam])
    turn = 2 * math.acos(min(1.0, abs(float(t.plant.model.cam_quat[cam] @ base.plant.model.cam_quat[cam]))))
    if name.endswith("shift"):
        assert shift == pytest.approx(value / 1e3) and turn == pytest.approx(0, abs=1e-7)
    else:
        assert shift == 0 and math.degrees(turn) == pytest.approx(value)
    predicted = slot_pixel(t, camera, scale) - slot_pixel(base, camera, scale)
    (before, area_before), (after, area_after) = screw_centroid(base, camera), screw_centroid(t, camera)
    assert np.linalg.norm(predicted) > 1.5  # pixels: a shift the views can show
    assert abs(area_after - area_before) < 0.1 * area_before  # the screw is seen whole in both
    np.testing.assert_allclose(after - before, predicted, atol=0.3)
    other = "torso" if camera == "head" else "head"  # the other camera's view does not change
    np.testing.assert_array_equal(views(t)[0][other], views(base)[0][other])
    for field in ("cam_pos", "cam_quat"):  # a batch renderer renders the moved camera
        np.testing.assert_array_equal(t.plant.fields[field][0], getattr(t.plant.model, field))


def test_the_warp_renderer_shows_the_moved_camera():
    """A batch renderer renders each plant's world from its fields: the moved head camera's view changes,
    the torso view does not."""
    from research.evaluate.views import WarpViews

    config = tiny(0.1, "scene.camera_noise_std=0")
    base, moved = trial(config, NOMINAL)[2].plant, trial(config, level("head_camera_tilt", 1.0))[2].plant
    (head, torso, _), = WarpViews(base.model, 1)([base])  # no fovea
    (moved_head, moved_torso, _), = WarpViews(base.model, 1)([moved])
    assert np.array_equal(torso, moved_torso) and not np.array_equal(head, moved_head)


@pytest.mark.parametrize("mrad", [5, 10])
def test_calibration_drift_changes_the_true_robot_and_not_the_controllers_model(nominal, mrad):
    """The true robot's zero offsets are the data's robot's, scaled to the level's std; the world, the start
    and the controller's model (the kinematics the servo's IK uses) are the nominal ones."""
    config, scene, base = nominal
    drifted_config, drifted_scene, t = trial(config, level("calibration_drift", mrad))
    assert config.scene.calibration_std == pytest.approx(0.003)
    np.testing.assert_allclose(t.plant.offsets, base.plant.offsets * mrad / 3, rtol=1e-12)
    assert np.std(t.plant.offsets) > np.std(base.plant.offsets)
    assert model_differences(base.plant.model, t.plant.model) == set()
    np.testing.assert_array_equal(t.plant.data.qpos, base.plant.data.qpos)
    assert drifted_scene.kinematics_xml == scene.kinematics_xml  # the controller's (nominal) model
    np.testing.assert_allclose(t.servo.q_command, base.servo.q_command - (t.plant.offsets - base.plant.offsets)[
        t.plant.arm], atol=1e-12)  # the controller reads the same true pose through other offsets
    assert t.plant.bits == base.plant.bits


def test_coarser_encoders_quantise_to_their_step_and_change_nothing_else(nominal):
    config, _, base = nominal
    _, _, t = trial(config, level("encoder_bits", 12))
    step = 2 * math.pi / 4096
    for read, fine in ((t.plant.arm_encoders(), base.plant.arm_encoders()),
                       (t.plant.head_encoders(), base.plant.head_encoders())):
        np.testing.assert_allclose(read / step, np.round(read / step), atol=1e-9)  # whole 12-bit counts
        assert np.abs(read - fine).max() <= step / 2 + 2 * math.pi / 2**14 / 2 + 1e-12
        assert not np.array_equal(read, fine)  # coarser than the training's 14 bits
    assert model_differences(base.plant.model, t.plant.model) == set()
    np.testing.assert_array_equal(t.plant.offsets, base.plant.offsets)
    np.testing.assert_array_equal(t.plant.data.qpos, base.plant.data.qpos)


def only_where(t, base, names):
    """Per camera: the number of pixels showing geoms `names` in `t`'s view; asserts that `t`'s and `base`'s
    views are equal everywhere else."""
    (images, masks), (base_images, _) = views(t), views(base)
    ids = [t.plant.model.geom(n).id for n in names]
    seen = {}
    for camera in world.CAMERAS:
        new = np.isin(masks[camera], ids)
        np.testing.assert_array_equal(images[camera][~new], base_images[camera][~new])
        seen[camera] = int(new.sum())
    return seen


def test_more_clutter_adds_objects_placed_as_the_training_places_them_and_changes_nothing_else(nominal):
    config, scene, base = nominal
    _, clutter_scene, t = trial(config, level("clutter", 8))
    names = [conditions.EXTRA_CLUTTER.format(i) for i in range(8)]
    model, n_body, n_geom = t.plant.model, scene.model.nbody, scene.model.ngeom
    assert (model.nbody, model.ngeom) == (n_body + 8, n_geom + 8)  # after every body of the nominal world
    for field in ("body_pos", "body_quat"):
        np.testing.assert_array_equal(getattr(model, field)[:n_body], getattr(base.plant.model, field)[:n_body])
    for field in ("geom_rgba", "geom_size", "geom_matid"):
        np.testing.assert_array_equal(getattr(model, field)[:n_geom], getattr(base.plant.model, field)[:n_geom])
    placed = np.array([model.body(n).pos for n in names])
    assert np.all(placed[:, 2] == world.BENCH_TOP)
    assert np.all(np.linalg.norm(placed[:, :2] - world.WORK_POINT, axis=1) >= randomize.CLUTTER_CLEARANCE)
    (x0, x1), (y0, y1) = randomize.CLUTTER_AREA
    assert np.all((x0 <= placed[:, 0]) & (placed[:, 0] <= x1) & (y0 <= placed[:, 1]) & (placed[:, 1] <= y1))
    np.testing.assert_array_equal(t.plant.data.qpos[:base.plant.data.qpos.size], base.plant.data.qpos)
    seen = only_where(t, base, [f"{n}_geom" for n in names])
    assert sum(seen.values()) > 0  # the objects show in the views, and change nothing else there


def test_the_occluder_hides_part_of_the_shaft_in_the_torso_view_only():
    """The ball stands before the torso camera: the head view is unchanged; in the torso view, with the tip on
    the slot, it hides part of the bit (the shaft) but none of the screw head, and changes nothing else."""
    from research.sim import placement

    config = tiny()
    base, t = trial(config, NOMINAL)[2], trial(config, level("occluder", 15))[2]
    model = t.plant.model
    assert model.geom(conditions.OCCLUDER).contype == 0 and model.geom(conditions.OCCLUDER).conaffinity == 0
    for p in (base.plant, t.plant):  # the tip 1 mm above the slot centre, where the servo brings it
        target = placement.tool_target(p.model, p.data, p.screw, (0, 0, 0.001), np.zeros(3))
        assert placement.solve_ik(p.model, p.data, world.TIP_SITE, *target).converged()
    np.testing.assert_array_equal(t.plant.data.qpos, base.plant.data.qpos)
    seen = only_where(t, base, [conditions.OCCLUDER])
    assert seen["head"] == 0 and seen["torso"] > 0
    (_, masks), (_, base_masks) = views(t), views(base)
    count = (lambda mask, name: int((mask == model.geom(name).id).sum()))
    assert count(masks["torso"], "bit") < 0.8 * count(base_masks["torso"], "bit")  # part of the shaft hidden ...
    assert count(masks["torso"], "bit") > 0
    for name in ("blade", f"head_M{t.plant.screw}"):  # ... but not the blade at the tip, nor the screw
        assert count(masks["torso"], name) == count(base_masks["torso"], name) > 0


TOP_VIEW_HEIGHT = 0.3  # the slot-measuring camera looks straight down from this far above the slot, m
TOP_VIEW_FOVY = 1.5  # its vertical field of view, deg: 0.033 mm per pixel at the slot, 10.5 mm across at 320x240


def slot_mask(config, size):
    """A geom-id mask of screw M`size` seen straight down (by `ClassicRenderer.segment`), image rows across the
    slot, and the size of one pixel at the head's top (m)."""
    width, height = cameras.crop_size(config.scene.image_scale)
    top = 2 * world.PLATE_HALF[2] + world.ISO1207[size].k

    def add_top_camera(spec):
        cam = spec.body(world.screw_body(size)).add_camera(name="top", pos=[0, 0, top + TOP_VIEW_HEIGHT])
        cam.fovy, cam.resolution = TOP_VIEW_FOVY, [width, height]

    scene = world.build(config.scene, additions=add_top_camera)
    data = mujoco.MjData(scene.model)
    with render.ClassicRenderer(scene.model) as r:
        mask = r.segment(data, "top")
    return scene.model, mask, 2 * TOP_VIEW_HEIGHT * math.tan(math.radians(TOP_VIEW_FOVY) / 2) / height


@pytest.mark.parametrize("size", [3, 5])
def test_untrained_screw_sizes_have_their_iso_1207_slot_in_the_rendered_mask(size):
    """Seen straight down, the slot of the level's screw is n wide (between the two half heads, along the centre
    column) and its head dk across (the slot bottom along the centre row, t further down), to a pixel."""
    config, _, t = trial(tiny(0.5), level("screw_size", size), TrialSpec(size, 1_000_000))
    assert config.scene.screws == [size] and t.plant.screw == size
    model, mask, pixel = slot_mask(config, size)
    iso = world.ISO1207[size]
    half = [model.geom(f"half_head_M{size}_{s}").id for s in "ab"]
    column = mask[:, mask.shape[1] // 2]
    rows_a, rows_b = (np.nonzero(column == h)[0] for h in half)
    width = (rows_b.min() - rows_a.max() - 1) * pixel  # rows between the two half heads
    row = mask[mask.shape[0] // 2]
    diameter = np.count_nonzero(row == model.geom(f"head_M{size}").id) * pixel * (1 + iso.t / TOP_VIEW_HEIGHT)
    assert width == pytest.approx(iso.n, abs=1.5 * pixel)
    assert diameter == pytest.approx(iso.dk, abs=1.5 * pixel)
    assert {3: 0.0008, 5: 0.0012}[size] == iso.n and {3: 0.0055, 5: 0.0085}[size] == iso.dk  # ISO 1207 M3, M5
    slot = t.plant.data.site_xpos[t.plant.slot]  # the trial's target, where the fixture puts the level's screw
    assert np.linalg.norm(slot[:2] - world.WORK_POINT) < config.scene.fixture_range * 2 ** 0.5 + 1e-9


@pytest.mark.parametrize("name, in_view", [("start_distance", True), ("start_distance_unseen", False)])
def test_start_distances_beyond_the_trained_range_move_only_the_start(nominal, name, in_view):
    """The tool starts 100-125 mm from the slot (the nominal 30-100), in the nominal trial's world; with
    start_distance the tip and slot are in both views at the start, as nominally."""
    from research.evaluate.plant import start_in_view

    config, scene, base = nominal
    far_config = replace(config, list(level(name, [100, 125]).overrides))
    assert (far_config.eval.start_min, far_config.eval.start_max, far_config.eval.start_in_view) == (0.1, 0.125, in_view)
    for seed in range(1_000_000, 1_000_004):
        spec = TrialSpec(6, seed)
        model, data, group, _ = place_start(scene, far_config, spec)
        start = np.linalg.norm(data.site(world.TIP_SITE).xpos - data.site(world.slot_site(6)).xpos)
        assert 0.1 <= start <= 0.125
        nominal_model, _, nominal_group, _ = place_start(scene, config, spec)
        assert model_differences(nominal_model, model) == set()  # the same world ...
        np.testing.assert_array_equal(group.head_angles, nominal_group.head_angles)  # ... and the same group
        if in_view:
            assert start_in_view(model, data, 6, far_config)


def test_starts_beyond_125_mm_are_placed_out_of_view_where_no_start_in_view_exists(nominal):
    """125-150 mm away the tip and slot fit in both views only in a few directions (in some worlds in none):
    start_distance_unseen places every start and leaves some of them out of a view."""
    from research.evaluate.plant import start_in_view

    config, scene, _ = nominal
    far = replace(config, list(level("start_distance_unseen", [125, 150]).overrides))
    seen = [start_in_view(*place_start(scene, far, TrialSpec(6, seed))[:2], 6, far) for seed in range(1_000_000, 1_000_006)]
    assert not all(seen)


def test_a_start_the_arm_cannot_reach_is_named_with_its_config_keys(nominal, monkeypatch):
    from research.evaluate import plant

    monkeypatch.setattr(plant, "PLACEMENT_TRIES", 3)
    config, scene, _ = nominal
    far = replace(config, ["eval.start_min=2.0", "eval.start_max=2.5"])
    with pytest.raises(plant.UnreachableStart, match=r"trial 1000000 \(M6\): no start the arm can reach in both "
                                                     r"views in 3 draws of eval.start_min..start_max = 2.0..2.5 m"):
        place_start(scene, far, SPEC)
