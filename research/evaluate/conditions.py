"""Evaluation-time conditions: how the closed-loop trials' world differs from the one the network was trained in.

Each condition is a named entry of `CONDITIONS`; a robustness config (configs/robustness.yaml) gives it severity
levels, and `Condition.level(value)` makes the `Level` of one: config overrides of the trials' config (encoder
bits, the true robot's calibration, screw size, start distances) and/or a `WorldTransform` of every trial's
world (lights, camera mounts, extra objects). Both act only where a closed-loop trial is set up
(`research.evaluate.plant`: `trial_world`, `place_start`): the network, its training data and the controller's
model stay as they were, so a condition tells how a trained servo holds up in what it never saw.

A transform is a frozen (picklable) dataclass, a function of the trial's randomised model:
    transform.add(spec)                 objects it adds to the world before compiling (may do nothing)
    transform.apply(model, rng, screw)  in place, on one trial's randomised CPU model, after
                                        `randomize.apply` and before the tool is placed
    transform.fields                    model fields beyond `randomize.FIELDS` it changes per trial (a
                                        batch renderer carries them per world, `research.evaluate.views`)
Its random numbers come from seed stream "condition" of the trial (`condition_rng`), so the trial's own stream,
and with it the group, the start and the camera noise, stays that of the nominal trial: the trials of every
level are paired with the nominal ones, seed by seed (where a moved camera no longer sees the nominal start, the
start is drawn again, as any start out of view is).

Frames and units: world = torso frame, metres, radians (a level's value is given in the unit its condition
names: mm, deg, mrad, bits, objects, a factor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Protocol

import mujoco
import numpy as np

from research._validate import ConfigError
from research.seeding import stream
from research.sim import randomize, world
from research.sim.config import LightingConfig


class WorldTransform(Protocol):
    """A change of every trial's world (see the module docstring)."""

    fields: tuple[str, ...]

    def add(self, spec: mujoco.MjSpec) -> None: ...

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator, screw: int) -> None: ...


def condition_rng(seed: int, trial_seed: int, screw: int) -> np.random.Generator:
    """The random numbers of a trial's transform: stream "condition" of run seed `seed`, item (trial, screw)."""
    return stream(seed, "condition", trial_seed, screw)


@dataclass(frozen=True)
class Level:
    """One severity of one condition: overrides of the trials' config and/or a transform of their world."""

    condition: str
    label: str  # the level as the table and the figure show it, with its unit ("2 mm", "M3", "nominal")
    overrides: tuple[str, ...] = ()
    transform: WorldTransform | None = None

    @property
    def key(self) -> str:
        """A file name for the level's trials: condition and label, no spaces or slashes."""
        return f"{self.condition}_{self.label}".replace(" ", "").replace("/", "-")


NOMINAL = Level("nominal", "nominal")


@dataclass(frozen=True)
class Condition:
    """A named condition: what it changes (`about`), the figure's axis label with its unit, what training saw,
    and `make(value) -> Level` for a severity given in the config (raising ValueError for one it cannot take)."""

    name: str
    about: str
    axis: str
    training: str
    make: Callable[[Any], Level]

    def level(self, value: Any) -> Level:
        """The level of severity `value`; `ConfigError` naming `robustness.<name>` if it cannot be one."""
        try:
            return self.make(value)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"config key 'robustness.{self.name}': level {value!r}: {err}") from None


def _number(value: Any, low: float, high: float, unit: str) -> float:
    """`value` as a float in [low, high] (ValueError otherwise)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number ({unit}), got {type(value).__name__}")
    if not low <= value <= high:
        raise ValueError(f"must be in [{low:g}, {high:g}] {unit}")
    return float(value)


def levels(suite: dict[str, list], names: list[str] | None = None) -> list[Level]:
    """The nominal level, then every level of the suite's conditions (or of `names` only), in the suite's order;
    `ConfigError` for a condition the registry does not know or a level it cannot take."""
    unknown = [n for n in (names or []) if n not in suite]
    if unknown:
        raise ConfigError(f"conditions {unknown} are not in the robustness config; it has {sorted(suite)}")
    out = [NOMINAL]
    for name, values in suite.items():
        if names and name not in names:
            continue
        if name not in CONDITIONS:
            raise ConfigError(f"config key 'robustness.{name}': no such condition; known: {sorted(CONDITIONS)}")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"config key 'robustness.{name}': must be a non-empty list of levels, got {values!r}")
        out += [CONDITIONS[name].level(v) for v in values]
    return out


# ---- Transforms: functions of one trial's world --------------------------------------------------------------
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _axis_angle_quat(axis: np.ndarray, angle: float) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, float), float(angle))
    return quat


def _turned(vector: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """`vector` turned by `angle` (rad) about an axis perpendicular to it, of random direction."""
    axis = _unit(np.cross(vector, rng.normal(size=3)))
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(vector, float), _axis_angle_quat(axis, angle))
    return out


@dataclass(frozen=True)
class LightScale:
    """Every light's diffuse and ambient colour (as the trial drew them) times `factor`, clipped to 1 as the
    randomiser clips them (MuJoCo's OpenGL renderer saturates a light at 1: above ~1.3 the key light stays at
    the brightest that training drew, and only the fill light and the ambient grow)."""

    factor: float
    fields: ClassVar[tuple[str, ...]] = ()

    def add(self, spec: mujoco.MjSpec) -> None:
        pass

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator, screw: int) -> None:
        lights = [model.light(name).id for name in world.LIGHTS]
        model.light_diffuse[lights] = np.clip(model.light_diffuse[lights] * self.factor, 0.0, 1.0)
        model.light_ambient[lights] = np.clip(model.light_ambient[lights] * self.factor, 0.0, 1.0)


@dataclass(frozen=True)
class LightTurn:
    """Every light's direction: its nominal one turned by `angle` (rad) about a random axis (the trial's drawn
    direction is replaced)."""

    angle: float
    fields: ClassVar[tuple[str, ...]] = ()

    def add(self, spec: mujoco.MjSpec) -> None:
        pass

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator, screw: int) -> None:
        for name, light in world.LIGHTS.items():
            model.light_dir[model.light(name).id] = _turned(_unit(np.asarray(light["dir"], float)), self.angle, rng)


@dataclass(frozen=True)
class CameraMount:
    """Camera `camera` moved on its mount: `shift` (m) in a random direction and turned by `tilt` (rad) about a
    random axis, both in the frame of the body that carries it (the head pitch link, or the torso). The world's
    camera moves; the network, the controller and the head camera site (which only the data generator aims)
    do not."""

    camera: str
    shift: float = 0.0
    tilt: float = 0.0
    fields: ClassVar[tuple[str, ...]] = ("cam_pos", "cam_quat")

    def add(self, spec: mujoco.MjSpec) -> None:
        pass

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator, screw: int) -> None:
        cam = model.camera(self.camera).id
        direction, axis = _unit(rng.normal(size=3)), _unit(rng.normal(size=3))
        model.cam_pos[cam] += self.shift * direction
        turned = np.zeros(4)
        mujoco.mju_mulQuat(turned, _axis_angle_quat(axis, self.tilt), model.cam_quat[cam].copy())
        model.cam_quat[cam] = turned


EXTRA_CLUTTER = "extra_clutter_{}"  # body names of the clutter a condition adds


@dataclass(frozen=True)
class ExtraClutter:
    """`count` clutter objects more than the training's, placed and coloured by the training's rule
    (`randomize.clutter_positions`: on the bench, clear of the work point)."""

    count: int
    fields: ClassVar[tuple[str, ...]] = ()

    def add(self, spec: mujoco.MjSpec) -> None:
        for i in range(self.count):
            world.add_clutter(spec, EXTRA_CLUTTER.format(i), i)

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator, screw: int) -> None:
        positions = randomize.clutter_positions(self.count, rng)
        colours = np.c_[rng.uniform(0.1, 0.9, size=(self.count, 3)), np.ones(self.count)]
        for i, (pos, rgba) in enumerate(zip(positions, colours)):
            name = EXTRA_CLUTTER.format(i)
            model.body_pos[model.body(name).id] = pos
            model.geom_rgba[model.geom(f"{name}_geom").id] = rgba


OCCLUDER = "occluder"
OCCLUDER_HEIGHT = 0.035  # the occluder hides the tool shaft around this far above the slot, on the screw axis, m
OCCLUDER_FRACTION = 0.4  # ... standing this fraction of the way from the camera to that point
OCCLUDER_RGBA = (0.25, 0.25, 0.28, 1.0)


@dataclass(frozen=True)
class Occluder:
    """A dark ball (seen, never touched) in front of camera `camera`, on its line of sight to the tool shaft
    `OCCLUDER_HEIGHT` above the slot (where the shaft is once the tip is on the slot), covering a disc of
    radius `radius` (m) around that point as the camera sees it; the tip and the slot stay in sight."""

    radius: float
    camera: str = "torso"
    fields: ClassVar[tuple[str, ...]] = ()

    def add(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name=OCCLUDER, pos=[0.0, 0.0, -1.0])
        body.add_geom(name=OCCLUDER, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[OCCLUDER_FRACTION * self.radius, 0, 0],
                      rgba=OCCLUDER_RGBA, contype=0, conaffinity=0, mass=0)

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator, screw: int) -> None:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        slot = data.site(world.slot_site(screw))
        shaft = slot.xpos + OCCLUDER_HEIGHT * slot.xmat.reshape(3, 3)[:, 2]
        camera = data.cam_xpos[model.camera(self.camera).id]
        model.body_pos[model.body(OCCLUDER).id] = camera + OCCLUDER_FRACTION * (shaft - camera)


# ---- The registry ------------------------------------------------------------------------------------------
def _whole(value: Any, low: int, high: int, unit: str) -> int:
    number = _number(value, low, high, unit)
    if number != int(number):
        raise ValueError(f"must be a whole number of {unit}")
    return int(number)


def training_light_turn(jitter: float = LightingConfig().direction_jitter) -> float:
    """The largest angle (rad) between a light's nominal direction and one the randomiser can draw with its
    horizontal components moved by up to `jitter` each (`scene.lighting.direction_jitter`; default: the
    default's)."""
    worst = 0.0
    for light in world.LIGHTS.values():
        nominal = np.asarray(light["dir"], float)
        for dx in (-1, 1):
            for dy in (-1, 1):
                drawn = nominal + jitter * np.array([dx, dy, 0.0])
                worst = max(worst, math.acos(_unit(nominal) @ _unit(drawn)))
    return worst


def light_intensity(value: Any) -> Level:
    factor = _number(value, 0.01, 10, "factor")
    return Level("light_intensity", f"x{factor:g}", transform=LightScale(factor))


def light_direction(value: Any) -> Level:
    degrees = _number(value, 0, 80, "deg")
    return Level("light_direction", f"{degrees:g} deg", transform=LightTurn(math.radians(degrees)))


def _camera_shift(camera: str) -> Callable[[Any], Level]:
    def make(value: Any) -> Level:
        mm = _number(value, 0, 50, "mm")
        return Level(f"{camera}_camera_shift", f"{mm:g} mm", transform=CameraMount(camera, shift=mm / 1e3))
    return make


def head_camera_tilt(value: Any) -> Level:
    degrees = _number(value, 0, 10, "deg")
    return Level("head_camera_tilt", f"{degrees:g} deg", transform=CameraMount("head", tilt=math.radians(degrees)))


def calibration_drift(value: Any) -> Level:
    mrad = _number(value, 0, 100, "mrad")
    return Level("calibration_drift", f"{mrad:g} mrad", (f"scene.calibration_std={mrad / 1e3}",))


def encoder_bits(value: Any) -> Level:
    bits = _whole(value, 8, 24, "bits")
    return Level("encoder_bits", f"{bits} bits", (f"scene.encoder_bits={bits}",))


def clutter(value: Any) -> Level:
    count = _whole(value, 1, 40, "objects")
    return Level("clutter", f"+{count}", transform=ExtraClutter(count))


def occluder(value: Any) -> Level:
    mm = _number(value, 1, 30, "mm")
    return Level("occluder", f"{mm:g} mm", transform=Occluder(mm / 1e3))


def screw_size(value: Any) -> Level:
    size = _whole(value, 1, 100, "mm")
    if size not in world.ISO1207:
        raise ValueError(f"the world builds ISO 1207 sizes {sorted(world.ISO1207)}")
    return Level("screw_size", f"M{size}", (f"scene.screws=[{size}]",))


def _start_distance(name: str, in_view: bool) -> Callable[[Any], Level]:
    def make(value: Any) -> Level:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ValueError("must be a [min, max] pair in mm")
        low, high = (_number(v, 1, 200, "mm") for v in value)
        if low > high:
            raise ValueError("needs min <= max")
        overrides = (f"eval.start_min={low / 1e3}", f"eval.start_max={high / 1e3}")
        return Level(name, f"{low:g}-{high:g} mm", overrides + (() if in_view else ("eval.start_in_view=false",)))
    return make


CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    Condition("light_intensity", "every light's diffuse and ambient colour, as the trial drew it, times the level "
              "(clipped to 1)",
              "light intensity (factor on the drawn)",
              "drawn {:g}-{:g} x nominal".format(*LightingConfig().gain), light_intensity),
    Condition("light_direction", "every light's direction: its nominal one turned by the level about a random axis",
              "light direction turned (deg)", f"up to {math.degrees(training_light_turn()):.0f} deg", light_direction),
    Condition("head_camera_shift", "the head camera moved on its mount by the level, in a random direction",
              "head camera shift (mm)", "0 mm", _camera_shift("head")),
    Condition("head_camera_tilt", "the head camera turned on its mount by the level, about a random axis",
              "head camera tilt (deg)", "0 deg", head_camera_tilt),
    Condition("torso_camera_shift", "the torso camera moved on its mount by the level, in a random direction",
              "torso camera shift (mm)", "0 mm", _camera_shift("torso")),
    Condition("calibration_drift", "the true robot's joint zero offsets at this std (scene.calibration_std: the "
              "data's robot's offsets scaled); the controller's model stays nominal",
              "joint zero offsets, std (mrad)", "3 mrad", calibration_drift),
    Condition("encoder_bits", "the joint encoders quantise a turn into 2^level steps (scene.encoder_bits)",
              "encoder resolution (bits per turn)", "14 bits", encoder_bits),
    Condition("clutter", "this many clutter objects more, placed as the training's are",
              "extra clutter objects (-)", "none extra (4 in all)", clutter),
    Condition("occluder", "a ball before the torso camera hides the tool shaft in a disc of this radius around the "
              f"point {OCCLUDER_HEIGHT * 1e3:g} mm above the slot", "occluded disc radius at the shaft (mm)", "none",
              occluder),
    Condition("screw_size", "the target screw is of the level's size (M3, M5), with its ISO 1207 head and slot "
              "(scene.screws)",
              "screw size (mm)", "M4, M6, M8", screw_size),
    Condition("start_distance", "the tool starts [min, max] mm from the slot, tip and slot in both views (as nominal)",
              "start distance (mm)", "30-100 mm", _start_distance("start_distance", in_view=True)),
    Condition("start_distance_unseen", "the tool starts [min, max] mm from the slot, tip or slot possibly out of "
              "a view (eval.start_in_view=false)", "start distance, any view (mm)", "30-100 mm, in both views",
              _start_distance("start_distance_unseen", in_view=False)),
)}
