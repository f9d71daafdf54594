"""Randomisation: deterministic per seed, applied to a copy, identical on one model and in a batch."""

import dataclasses

import mujoco
import numpy as np
import pytest

from research._validate import ConfigError
from research.evaluate import conditions
from research.sim import randomize, render, world
from research.sim.config import LightingConfig, SceneConfig


@pytest.fixture(scope="module")
def nominal():
    return world.build(SceneConfig()).model


def _draw(seed):
    cfg = SceneConfig()
    rng = np.random.default_rng(seed)
    return randomize.sample_robot(cfg, rng), randomize.sample_group(cfg, rng, 4)


def _equal(a, b):
    return all(np.array_equal(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))


def test_same_seed_same_randomisation(nominal):
    robot_a, group_a = _draw(3)
    robot_b, group_b = _draw(3)
    assert _equal(robot_a, robot_b) and _equal(group_a, group_b)
    assert not _equal(group_a, _draw(4)[1])
    model_a, model_b = randomize.apply(nominal, group_a), randomize.apply(nominal, group_b)
    for name in randomize.FIELDS:
        np.testing.assert_array_equal(getattr(model_a, name), getattr(model_b, name))


def test_apply_changes_a_copy_within_bounds(nominal):
    cfg = SceneConfig()
    before = {name: np.array(getattr(nominal, name)) for name in randomize.FIELDS}
    group = randomize.sample_group(cfg, np.random.default_rng(0), 8)
    model = randomize.apply(nominal, group)
    for name in randomize.FIELDS:
        np.testing.assert_array_equal(getattr(nominal, name), before[name])  # the nominal is untouched
    tool = model.body(world.TOOL_BODY).id
    assert np.abs(model.body_pos[tool] - world.TOOL_GRASP_POS).max() <= cfg.grasp_offset
    assert 0 < np.linalg.norm(group.misalignment) <= cfg.misalignment
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    slot = data.site(world.slot_site(8)).xpos
    assert np.abs(slot[:2] - world.WORK_POINT).max() < cfg.fixture_range + 0.01  # the target stays near


def test_knobs_off_give_the_nominal_world(nominal):
    cfg = SceneConfig(grasp_offset=0, grasp_tilt=0, fixture_range=0, fixture_yaw_range=0, slot_angle_range=0,
                      randomize_lighting=False, randomize_materials=False, screws=[4, 6, 8], other_screws=True)
    group = randomize.sample_group(cfg, np.random.default_rng(0), 4)
    model = randomize.apply(nominal, group)
    for name in ("light_dir", "light_diffuse", "light_ambient"):
        np.testing.assert_allclose(getattr(model, name), getattr(nominal, name), atol=1e-6)
    np.testing.assert_allclose(model.body_quat, nominal.body_quat, atol=1e-6)
    rest = [i for i in range(nominal.nbody) if not nominal.body(i).name.startswith(("clutter", world.FIXTURE_BODY))]
    np.testing.assert_allclose(model.body_pos[rest], nominal.body_pos[rest], atol=1e-6)


@pytest.mark.parametrize("other_screws", [False, True])
def test_fixture_shows_the_target_and_the_others_only_if_asked(nominal, other_screws):
    """Off: only the target screw is in view of either camera (the others sink into the bench); on: all."""
    cfg = SceneConfig(other_screws=other_screws)
    group = randomize.sample_group(cfg, np.random.default_rng(3), 6)
    model = randomize.apply(nominal, group)
    data = mujoco.MjData(model)
    data.qpos[:] = world.READY_POSE
    mujoco.mj_kinematics(model, data)
    with render.ClassicRenderer(model) as renderer:
        seen = set(np.unique(np.concatenate([renderer.segment(data, cam).ravel() for cam in world.CAMERAS])))
    for size in (4, 6, 8):
        shown = other_screws or size == 6
        slot_height = data.site(world.slot_site(size)).xpos[2]
        assert (slot_height > world.BENCH_TOP) == shown
        assert (model.geom(f"head_M{size}").id in seen) == shown, f"M{size} head visible: {not shown}"


def test_batch_fields_equal_apply(nominal):
    cfg = SceneConfig()
    rng = np.random.default_rng(1)
    groups = [randomize.sample_group(cfg, rng, s) for s in (4, 6, 8)]
    fields = randomize.batch_fields(nominal, groups)
    for i, group in enumerate(groups):
        model = randomize.apply(nominal, group)
        for name in randomize.FIELDS:
            np.testing.assert_array_equal(fields[name][i], getattr(model, name))


def test_unknown_screw_is_a_clear_error():
    with pytest.raises(ValueError, match="M5"):
        randomize.sample_group(SceneConfig(), np.random.default_rng(0), 5)



def _light_draws(lighting: LightingConfig, count: int = 400):
    """The (key light) gains on the diffuse colour and turn angles (deg) of `count` groups' drawn lights."""
    cfg = SceneConfig(lighting=lighting)
    rng = np.random.default_rng(0)
    nominal = np.asarray(world.LIGHTS["key"]["dir"], float)
    nominal /= np.linalg.norm(nominal)
    gains, turns = [], []
    for _ in range(count):
        group = randomize.sample_group(cfg, rng, 4)
        gains.append(group.light_diffuse[0].mean() / np.mean(world.LIGHTS["key"]["diffuse"]))
        turns.append(np.degrees(np.arccos(np.clip(group.light_dir[0] @ nominal, -1, 1))))
    return np.array(gains), np.array(turns)


def test_lighting_ranges_widen_the_drawn_lights():
    """The default ranges keep the drawn lights where every committed network saw them (gain 0.6-1.3 times a
    tint of 1 +- 0.1, turns up to 37 deg); wide ones reach the robustness suite's x0.25 and 60 deg, and no
    further than their bounds."""
    gains, turns = _light_draws(LightingConfig())
    assert gains.min() >= 0.6 * 0.9 - 1e-9 and gains.max() <= 1.3 * 1.1 + 1e-9
    assert turns.max() <= np.degrees(conditions.training_light_turn()) + 1e-6
    wide = LightingConfig(gain=[0.15, 4.0], gain_draw="log_uniform", direction_jitter=1.2)
    gains, turns = _light_draws(wide)
    assert gains.min() < 0.25 and (gains >= 1.0 / 0.7 - 1e-9).any()  # darker than any default draw; saturated
    assert abs(np.median(np.log(np.minimum(gains, 1 / 0.7)))) < 0.5  # log-uniform: as often darker as brighter
    assert turns.max() > 50 and turns.max() <= np.degrees(conditions.training_light_turn(1.2)) + 1e-6


@pytest.mark.parametrize("override, message", [
    (dict(gain=[1.3, 0.6]), "0 < low <= high"), (dict(gain=[0.0, 1.0]), "0 < low <= high"),
    (dict(gain_draw="gaussian"), "log_uniform"), (dict(direction_jitter=-0.1), ">= 0"), (dict(tint=1.0), r"\[0, 1\)"),
])
def test_bad_lighting_ranges_are_named(override, message):
    with pytest.raises(ConfigError, match=f"scene.lighting.*{message}"):
        SceneConfig(lighting=LightingConfig(**override))
