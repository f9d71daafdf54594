"""Randomisation: pure functions of (config, rng) and their application to models.

Two kinds of draw:
- `sample_robot` -> `RobotInstance`: what is fixed for one physical robot (joint zero-point offsets).
- `sample_group` -> `GroupParams`: what changes between measurement groups (paper Sec. II-D): fixture
  placement, which screws it carries (`scene.other_screws`) and their slot directions, tool grasp (offset and tilt in the hand), the tool-to-screw
  rotational misalignment, head angles, lighting, materials, clutter and exposure.

`apply(model, group)` returns a modified copy of a CPU model; `batch_fields(model, groups)` gives the
changed model fields stacked over groups (for batched MJX models, `render.mjx_batch`). Frames: world =
torso frame, metres, radians.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from research.sim import world
from research.sim.config import LightingConfig, SceneConfig

# Model fields that `apply` changes (the batched MJX model carries these per group).
FIELDS = ("body_pos", "body_quat", "light_dir", "light_diffuse", "light_ambient", "mat_rgba", "geom_rgba",
          "geom_matid")
MATERIAL_TINT = (0.75, 1.1)  # per-channel material colour factor range
CLUTTER_AREA = ((0.25, 0.75), (-0.45, 0.35))  # (x, y) ranges on the bench, m
CLUTTER_CLEARANCE = 0.13  # clutter stays this far (m, in x-y) from the nominal work point
HIDDEN_SCREW_DEPTH = 0.04  # a screw not on this group's fixture sits this far down, inside the bench, m


@dataclass(frozen=True)
class RobotInstance:
    """One physical robot: true minus nominal joint zero points, rad, in `world.ROBOT_JOINTS` order."""

    joint_offsets: np.ndarray


@dataclass(frozen=True)
class GroupParams:
    """One measurement group's world. Positions in m, angles in rad, quaternions (w, x, y, z)."""

    screw: int  # the target screw size (one of scene.screws)
    other_screws: bool  # the non-target screws show (else they are sunk into the bench, out of view)
    fixture_pos: np.ndarray  # (3,) fixture body position, world
    fixture_yaw: float  # fixture rotation about the vertical
    slot_angles: np.ndarray  # (len(cfg.screws),) each screw's slot direction about its nominal one
    grasp_pos: np.ndarray  # (3,) tool body position in the hand (wrist-roll link) frame
    grasp_quat: np.ndarray  # (4,) tool body orientation in the hand frame
    misalignment: np.ndarray  # (3,) rotation vector the data generator applies to the tool target, world
    head_angles: np.ndarray  # (2,) head yaw, pitch
    light_dir: np.ndarray  # (nlight, 3)
    light_diffuse: np.ndarray  # (nlight, 3)
    light_ambient: np.ndarray  # (nlight, 3)
    bench_material: int  # index into world.BENCH_MATERIALS
    fixture_material: int  # index into world.FIXTURE_MATERIALS
    bench_tint: np.ndarray  # (4,) rgba of the bench material (times its texture)
    fixture_tint: np.ndarray  # (4,) rgba of the fixture material
    clutter_pos: np.ndarray  # (n, 3) clutter body positions, world
    clutter_rgba: np.ndarray  # (n, 4)
    exposure: float  # brightness gain of this group's images


def sample_robot(cfg: SceneConfig, rng: np.random.Generator) -> RobotInstance:
    """Joint zero-point offsets ~ N(0, calibration_std) for every robot joint."""
    return RobotInstance(rng.normal(0.0, cfg.calibration_std, size=len(world.ROBOT_JOINTS)))


def _uniform(rng: np.random.Generator, bound: float, size=None):
    return rng.uniform(-bound, bound, size=size)


def _axis_angle_quat(axis, angle: float) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, float), float(angle))
    return quat


def _rotvec_quat(rotvec: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(rotvec))
    return _axis_angle_quat(rotvec / angle if angle > 0 else [1.0, 0, 0], angle)


def _mul_quat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _random_rotvec(rng: np.random.Generator, bound: float) -> np.ndarray:
    """A rotation vector with a uniformly random axis and an angle uniform in [0, bound]."""
    axis = rng.normal(size=3)
    return axis / np.linalg.norm(axis) * rng.uniform(0.0, bound)


def sample_group(cfg: SceneConfig, rng: np.random.Generator, screw: int) -> GroupParams:
    """Draw one measurement group's world for target screw M`screw`."""
    if screw not in cfg.screws:
        raise ValueError(f"screw M{screw} is not on the fixture (scene.screws = {cfg.screws})")
    fixture_xy = world.nominal_fixture_xy(screw) + _uniform(rng, cfg.fixture_range, 2)
    tilt = _axis_angle_quat([1.0, 0, 0], _uniform(rng, cfg.grasp_tilt))
    tilt = _mul_quat(tilt, _axis_angle_quat([0, 1.0, 0], _uniform(rng, cfg.grasp_tilt)))
    tilt = _mul_quat(tilt, _axis_angle_quat([0, 0, 1.0], _uniform(rng, cfg.grasp_tilt)))
    lights = _sample_lights(cfg, rng)
    materials = _sample_materials(cfg, rng)
    return GroupParams(
        screw=screw,
        other_screws=cfg.other_screws,
        fixture_pos=np.array([*fixture_xy, world.BENCH_TOP]),
        fixture_yaw=float(_uniform(rng, cfg.fixture_yaw_range)),
        slot_angles=_uniform(rng, cfg.slot_angle_range, len(cfg.screws)),
        grasp_pos=world.TOOL_GRASP_POS + _uniform(rng, cfg.grasp_offset, 3),
        grasp_quat=_mul_quat(world.TOOL_GRASP_QUAT, tilt),  # tilt about the tool's own axes
        misalignment=_random_rotvec(rng, cfg.misalignment),
        head_angles=np.array([cfg.head_yaw + _uniform(rng, cfg.head_yaw_range),
                              cfg.head_pitch + _uniform(rng, cfg.head_pitch_range)]),
        **lights, **materials,
        clutter_pos=clutter_positions(cfg.clutter_objects, rng),
        clutter_rgba=np.c_[rng.uniform(0.1, 0.9, size=(cfg.clutter_objects, 3)), np.ones(cfg.clutter_objects)],
        exposure=float(1.0 + _uniform(rng, cfg.exposure_range)),
    )


def _sample_lights(cfg: SceneConfig, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Directions, diffuse and ambient colours of the world's lights (nominal if lighting is off)."""
    nominal = list(world.LIGHTS.values())
    dirs = np.array([light["dir"] for light in nominal], float)
    diffuse = np.array([light["diffuse"] for light in nominal], float)
    ambient = np.array([light["ambient"] for light in nominal], float)
    if cfg.randomize_lighting:
        ranges = cfg.lighting
        dirs[:, :2] += _uniform(rng, ranges.direction_jitter, (len(nominal), 2))
        gain = _light_gain(ranges, rng, (len(nominal), 1))
        tint = 1.0 + _uniform(rng, ranges.tint, (len(nominal), 3))
        diffuse = np.clip(diffuse * gain * tint, 0.0, 1.0)
        ambient = np.clip(ambient * _light_gain(ranges, rng, (len(nominal), 1)), 0.0, 1.0)
    return dict(light_dir=dirs / np.linalg.norm(dirs, axis=1, keepdims=True), light_diffuse=diffuse,
                light_ambient=ambient)


def _light_gain(ranges: LightingConfig, rng: np.random.Generator, size: tuple[int, ...]) -> np.ndarray:
    """Factors on the lights' colours, drawn in `ranges.gain` uniformly in the factor or in its logarithm."""
    low, high = ranges.gain
    if ranges.gain_draw == "log_uniform":
        return np.exp(rng.uniform(np.log(low), np.log(high), size=size))
    return rng.uniform(low, high, size=size)


def _sample_materials(cfg: SceneConfig, rng: np.random.Generator) -> dict:
    """Bench and fixture materials (textures) and colours (the first materials, nominal colours, if off)."""
    bench, fixture = np.array(world.BENCH_RGBA), np.array(world.FIXTURE_RGBA)
    if not cfg.randomize_materials:
        return dict(bench_material=0, fixture_material=0, bench_tint=bench, fixture_tint=fixture)
    return dict(bench_material=int(rng.integers(len(world.BENCH_MATERIALS))),
                fixture_material=int(rng.integers(len(world.FIXTURE_MATERIALS))),
                bench_tint=(bench * np.r_[rng.uniform(*MATERIAL_TINT, size=3), 1.0]).clip(0, 1),
                fixture_tint=(fixture * np.r_[rng.uniform(*MATERIAL_TINT, size=3), 1.0]).clip(0, 1))


def clutter_positions(count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 3) clutter positions on the bench (m, world), in `CLUTTER_AREA` and `CLUTTER_CLEARANCE` clear of
    the nominal work point."""
    positions = []
    while len(positions) < count:
        xy = np.array([rng.uniform(*CLUTTER_AREA[0]), rng.uniform(*CLUTTER_AREA[1])])
        if np.linalg.norm(xy - world.WORK_POINT) >= CLUTTER_CLEARANCE:
            positions.append([*xy, world.BENCH_TOP])
    return np.array(positions).reshape(count, 3)


def apply(model: mujoco.MjModel, group: GroupParams) -> mujoco.MjModel:
    """A copy of (nominal) `model` with the group's world; `model` itself is not changed."""
    out = copy.deepcopy(model)
    _write(out, group)
    return out


def _write(m: mujoco.MjModel, group: GroupParams) -> None:
    """Write the group's values into the fields listed in `FIELDS` of model `m`, in place."""
    fixture = m.body(world.FIXTURE_BODY).id
    m.body_pos[fixture] = group.fixture_pos
    m.body_quat[fixture] = _axis_angle_quat([0, 0, 1.0], group.fixture_yaw)
    for size, angle in zip(_screws_in(m), group.slot_angles, strict=True):
        screw = m.body(world.screw_body(size)).id
        m.body_quat[screw] = _axis_angle_quat([0, 0, 1.0], world.SLOT_YAW + angle)
        shown = group.other_screws or size == group.screw
        m.body_pos[screw] = [*world.screw_xy_on_plate(size), 0.0 if shown else -HIDDEN_SCREW_DEPTH]
    tool = m.body(world.TOOL_BODY).id
    m.body_pos[tool], m.body_quat[tool] = group.grasp_pos, group.grasp_quat
    lights = [m.light(name).id for name in world.LIGHTS]
    m.light_dir[lights], m.light_diffuse[lights] = group.light_dir, group.light_diffuse
    m.light_ambient[lights] = group.light_ambient
    for geom, names, index, tint in (("bench", world.BENCH_MATERIALS, group.bench_material, group.bench_tint),
                                     ("plate", world.FIXTURE_MATERIALS, group.fixture_material,
                                      group.fixture_tint)):
        mat = m.material(names[index]).id
        m.geom_matid[m.geom(geom).id] = mat
        m.mat_rgba[mat] = tint
    for i, (pos, rgba) in enumerate(zip(group.clutter_pos, group.clutter_rgba)):
        m.body_pos[m.body(world.clutter_body(i)).id] = pos
        m.geom_rgba[m.geom(f"{world.clutter_body(i)}_geom").id] = rgba


def _screws_in(m: mujoco.MjModel) -> list[int]:
    """Screw sizes present in model `m`, in body order = `cfg.screws` order (that of `slot_angles`)."""
    by_name = {world.screw_body(s): s for s in world.ISO1207}
    return [by_name[m.body(i).name] for i in range(m.nbody) if m.body(i).name in by_name]


def batch_fields(model: mujoco.MjModel, groups: list[GroupParams]) -> dict[str, np.ndarray]:
    """The `FIELDS` of `model` with each group applied, stacked: {name: (len(groups), ...)}."""
    scratch = copy.deepcopy(model)
    stacked = {name: [] for name in FIELDS}
    for group in groups:
        for name in FIELDS:  # start from `model` each time (a group writes only some materials)
            getattr(scratch, name)[...] = getattr(model, name)
        _write(scratch, group)
        for name in FIELDS:
            stacked[name].append(np.array(getattr(scratch, name)))
    return {name: np.stack(values) for name, values in stacked.items()}

