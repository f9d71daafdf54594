"""A trial's simulated robot and scene (CPU MuJoCo), and the servo that drives it.

The true robot differs from the controller's model by joint zero-point offsets: the controller reads
encoders  q_enc = quantise(q_true - offsets)  and its command  q_cmd  becomes the position actuators'
target  q_cmd + offsets  (finite stiffness and gravity: the joints lag and sag). Geometry for CE and
engagement is read from the true simulation state (tip site, slot site), never from the controller.

Set-up of a trial (`setup_trial`): the robot is the one the training data came from (its calibration
offsets drawn from seed stream "scene", as `research.data.generate` does); the world is randomised as
a training group is (`research.sim.randomize.sample_group`: screw placement and slot direction, grasp,
misalignment, lighting, materials, clutter, head angles, exposure) from seed stream "eval"; the
tool tip is placed (CPU IK on the true model) `start_min`-`start_max` from the slot centre in a
direction at least `start_elevation` above the head plane, the tool axis along the screw axis turned
by the group's misalignment (with `eval.start_in_view`, redrawn until the tip and the slot centre are in both
network views, as in every data point); the actuators hold that pose and the arm settles for `SETTLE_S`.
With `eval.tool_contacts` the bit and blade collide with the screw head, the fixture and the bench
(`trial_world`): the tip rests on the head (or drops into the slot) instead of passing into it.

An evaluation condition (`research.evaluate.conditions`) acts here and nowhere else: its overrides are in
`config`, its `WorldTransform` adds its objects to the trial world (`trial_world`) and changes each trial's
randomised model before the tool is placed (`place_start`), with random numbers of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from research.config import Config
from research.errors import Refusal
from research.control.ik import IKSolver
from research.control.kinematics import Kinematics
from research.control.servo import Servo
from research.evaluate.conditions import WorldTransform, condition_rng
from research.evaluate.engagement import LateralOffset, lateral_offset
from research.evaluate.trial import TrialSpec
from research.seeding import stream
from research.sim import fovea, placement, randomize, render, robot, world
from research.sim.config import SceneConfig

SETTLE_S = 0.3  # simulated time the arm settles on its start pose before the servo starts, s
# Start offsets drawn before a trial is declared impossible. A start is the first draw that is reachable (and in
# view), so a higher limit changes no start a lower one found; starts beyond ~115 mm are in both views for few
# directions (research.evaluate.conditions, start_distance) and need up to a few hundred draws.
PLACEMENT_TRIES = 500
READY_POSE = np.array([-0.8, -0.3, 0.0, -1.2, 0.0, 0.0, 0.0])  # IK seed of the placement (arm forward), rad


class SimPlant:
    """One randomised world in CPU MuJoCo, seen and driven only as the real robot would be."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, screw: int, offsets: np.ndarray,
                 encoder_bits: int, exposure: float, noise_std: float, rng: np.random.Generator,
                 fields: dict[str, np.ndarray] | None = None, locator: fovea.Locator | None = None) -> None:
        self.model, self.data, self.screw = model, data, screw
        self.locator = locator  # where the fovea windows go, from the readings (None: no fovea)
        self.fields = fields  # this world's randomised model fields, (1, ...) each, for a batch renderer
        self.offsets = offsets  # (16,) true minus model zero points, rad, in world.ROBOT_JOINTS order
        self.bits = encoder_bits
        self.exposure, self.noise_std, self.rng = exposure, noise_std, rng  # camera effects (gain, 0-255 std)
        qpos = robot.robot_qpos_addresses(model)
        self.arm = [world.ROBOT_JOINTS.index(j) for j in world.ARM_JOINTS]  # indices into ROBOT_JOINTS
        self.head = [world.ROBOT_JOINTS.index(j) for j in world.HEAD_JOINTS]
        self.arm_qpos, self.head_qpos = qpos[self.arm], qpos[self.head]
        self.arm_act = np.array([model.actuator(j).id for j in world.ARM_JOINTS])
        self.tip = model.site(world.TIP_SITE).id
        self.slot = model.site(world.slot_site(screw)).id
        self._renderer: render.ClassicRenderer | None = None  # made on the first render
        self._side: mujoco.Renderer | None = None

    def arm_encoders(self) -> np.ndarray:
        return robot.read_encoders(self.data.qpos[self.arm_qpos], self.offsets[self.arm], self.bits)

    def head_encoders(self) -> np.ndarray:
        return robot.read_encoders(self.data.qpos[self.head_qpos], self.offsets[self.head], self.bits)

    def arm_command_now(self) -> np.ndarray:
        """The joint command currently held by the actuators, in the controller's angles (rad)."""
        return self.data.ctrl[self.arm_act] - self.offsets[self.arm]

    def command(self, q_arm: np.ndarray) -> None:
        lo, hi = self.model.actuator_ctrlrange[self.arm_act].T
        self.data.ctrl[self.arm_act] = np.clip(robot.true_targets(q_arm, self.offsets[self.arm]), lo, hi)

    def advance(self, seconds: float) -> None:
        for _ in range(round(seconds / self.model.opt.timestep)):
            mujoco.mj_step(self.model, self.data)

    def true_offset(self) -> np.ndarray:
        return self.data.site_xpos[self.tip] - self.data.site_xpos[self.slot]

    def render(self) -> tuple[np.ndarray, np.ndarray, dict | None]:
        """Head and torso views (uint8 (H, W, 3)) by the classic renderer and, with a fovea, its windows, as
        `observe` finishes them."""
        if self._renderer is None:
            self._renderer = render.ClassicRenderer(self.model)
        clean = self._renderer.views(self.data)
        if self.locator is not None:
            clean.update(self.fovea_windows())
        return self.observe(clean)

    def fovea_windows(self) -> dict[str, np.ndarray]:
        """Clean fovea windows {'fovea/<camera>': uint8 (S, S, 3)} and their origins ('fovea_origin' (4,)) where
        the nominal model at the current readings puts the tool tip (`research.sim.fovea`)."""
        origin = self.locator.origins(self.arm_encoders()[None], self.head_encoders()[None])[0]
        out = {"fovea_origin": origin}
        for c, camera in enumerate(world.CAMERAS):
            k = fovea.window_intrinsics(self.locator.grids[c], origin[2 * c:2 * c + 2], self.locator.size)
            out[f"fovea/{camera}"] = self._renderer.render_window(self.data, camera, k)
        return out

    def observe(self, clean: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, dict | None]:
        """(head, torso, fovea) as the training data saw them: the preprocessed views `clean` ({camera: image},
        any renderer), then exposure gain and camera noise (this trial's stream), head then torso; with fovea
        windows in `clean` (`fovea_windows`) they get theirs after the views', and fovea is the network's
        {'fovea_head', 'fovea_torso', 'fovea_centre'}; else None."""
        views = tuple(render.sensor_effects(clean[c], self.rng, self.noise_std, self.exposure) for c in world.CAMERAS)
        if "fovea_origin" not in clean:
            return (*views, None)
        windows = {f"fovea_{c}": render.sensor_effects(clean[f"fovea/{c}"], self.rng, self.noise_std, self.exposure)
                   for c in world.CAMERAS}
        return (*views, {**windows, "fovea_centre": fovea.centre_feature(clean["fovea_origin"], self.locator.scene)})

    def render_side(self, size: tuple[int, int]) -> np.ndarray:
        """A third view (uint8 (H, W, 3)) for the GIF: from the side, framing the tip and the slot."""
        if self._side is None:
            self._side = mujoco.Renderer(self.model, *size)
        tip, slot = self.data.site_xpos[self.tip], self.data.site_xpos[self.slot]
        camera = mujoco.MjvCamera()
        camera.lookat[:] = 0.5 * (tip + slot)
        camera.distance = 0.08 + 1.2 * float(np.linalg.norm(tip - slot))
        camera.azimuth, camera.elevation = 90.0, -8.0
        self._side.update_scene(self.data, camera)
        return self._side.render().copy()

    def outcome(self) -> tuple[LateralOffset, float]:
        """The tip relative to the slot (along/across/height/tilt) and CE = |tip - slot centre| (m)."""
        mujoco.mj_kinematics(self.model, self.data)
        slot_axes = self.data.site_xmat[self.slot].reshape(3, 3)  # x along the slot, z the screw axis
        tool_axis = self.data.site_xmat[self.tip].reshape(3, 3)[:, 2]
        offset = lateral_offset(self.data.site_xpos[self.tip], self.data.site_xpos[self.slot], slot_axes[:, 0],
                                slot_axes[:, 2], tool_axis)
        return offset, float(np.linalg.norm(self.true_offset()))

    def close(self) -> None:
        for r in (self._renderer, self._side):
            if r is not None:
                r.close()
        self._renderer = self._side = None


@dataclass
class Trial:
    plant: SimPlant
    servo: Servo
    start_distance: float  # |tip - slot centre| when the servo starts, m


_LOCATORS: dict[str, fovea.Locator] = {}  # one per scene and process: its nominal model is built once


def fovea_locator(scene: SceneConfig) -> fovea.Locator | None:
    """The fovea's locator of `scene` (None without a fovea), built once per process."""
    if not scene.fovea.size:
        return None
    key = repr(scene)
    if key not in _LOCATORS:
        _LOCATORS[key] = fovea.Locator(scene)
    return _LOCATORS[key]


def trial_world(config: Config, transform: WorldTransform | None = None) -> world.World:
    """The nominal world the trials of `config` run in (with the tool's contacts if `eval.tool_contacts`, and
    the objects `transform` adds)."""
    return world.build(config.scene, tool_contacts=config.eval.tool_contacts,
                       additions=transform.add if transform is not None else None)


def place_start(scene: world.World, config: Config, spec: TrialSpec, transform: WorldTransform | None = None
                ) -> tuple[mujoco.MjModel, mujoco.MjData, randomize.GroupParams, np.random.Generator]:
    """The randomised world of `spec` (changed by `transform`, if given) with the tool placed at its start
    (before the arm settles), the group drawn and the trial's random stream, which goes on to drive its camera
    noise."""
    rng = stream(config.seed, "eval", spec.seed, spec.screw)
    group = randomize.sample_group(config.scene, rng, spec.screw)
    model = randomize.apply(scene.model, group)
    if transform is not None:
        transform.apply(model, condition_rng(config.seed, spec.seed, spec.screw), spec.screw)
    model.opt.timestep = config.control.physics_dt
    data = mujoco.MjData(model)
    head = [model.joint(j).qposadr[0] for j in world.HEAD_JOINTS]
    data.qpos[head] = group.head_angles
    _place_tool(model, data, spec, group.misalignment, config, rng)
    return model, data, group, rng


def setup_trial(scene: world.World, config: Config, spec: TrialSpec, kin: Kinematics,
                transform: WorldTransform | None = None) -> Trial:
    """The randomised world of `spec` (changed by `transform`, if given), the tool placed at its start, and a
    fresh servo."""
    model, data, group, rng = place_start(scene, config, spec, transform)
    data.ctrl[:] = data.qpos[[model.joint(model.actuator(i).trnid[0]).qposadr[0] for i in range(model.nu)]]
    offsets = randomize.sample_robot(config.scene, stream(config.seed, "scene")).joint_offsets  # the data's robot
    extra = transform.fields if transform is not None else ()
    fields = {name: np.array(getattr(model, name))[None] for name in (*randomize.FIELDS, *extra)}
    plant = SimPlant(model, data, spec.screw, offsets, config.scene.encoder_bits, group.exposure,
                     config.scene.camera_noise_std, rng, fields=fields, locator=fovea_locator(config.scene))
    plant.advance(SETTLE_S)
    c = config.control
    ik = IKSolver(kin, tolerance=c.ik_tolerance, restarts=c.ik_restarts, rotation_weight=c.ik_rotation_weight,
                  restart_spread=c.ik_restart_spread, seed=spec.seed)
    q_command = plant.arm_command_now()
    workspace_center = kin.pose(q_command)[0] - plant.true_offset()  # where the set-up knows the screw to be
    servo = Servo(c, ik, q_command, workspace_center)
    return Trial(plant, servo, float(np.linalg.norm(plant.true_offset())))


class UnreachableStart(Refusal, RuntimeError):
    """No start pose of a trial's configured distances and directions is reachable (and in view)."""


def _place_tool(model: mujoco.MjModel, data: mujoco.MjData, spec: TrialSpec, misalignment: np.ndarray,
                config: Config, rng: np.random.Generator) -> None:
    """Set the true arm joints so the tip is at a random start offset from the slot (CPU IK seeded with the
    ready pose, then via a pose straight above the slot); a start that is unreachable (or, with
    `eval.start_in_view`, not in both views) is redrawn."""
    arm = [model.joint(j).qposadr[0] for j in world.ARM_JOINTS]
    above = placement.tool_target(model, data, spec.screw, (0.0, 0.0, config.eval.start_min), misalignment)
    for _ in range(PLACEMENT_TRIES):
        target = placement.tool_target(model, data, spec.screw, _start_offset(config, rng), misalignment)
        for via_above in (False, True):
            data.qpos[arm] = READY_POSE
            if via_above:
                placement.solve_ik(model, data, world.TIP_SITE, *above)
            if placement.solve_ik(model, data, world.TIP_SITE, *target).converged():
                if not config.eval.start_in_view or start_in_view(model, data, spec.screw, config):
                    return
                break  # reachable but out of view: draw another start
    e = config.eval
    where = " in both views" if e.start_in_view else ""
    raise UnreachableStart(f"trial {spec.seed} (M{spec.screw}): no start the arm can reach{where} in "
                           f"{PLACEMENT_TRIES} draws of eval.start_min..start_max = {e.start_min}..{e.start_max} m "
                           f"at eval.start_elevation >= {e.start_elevation} rad: bring the starts closer to the slot"
                           + (" or set eval.start_in_view=false" if e.start_in_view else ""))


def start_in_view(model: mujoco.MjModel, data: mujoco.MjData, screw: int, config: Config) -> bool:
    """Whether the tool tip and the slot centre of screw M`screw` are in both network views now."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    points = (data.site(world.TIP_SITE).xpos, data.site(world.slot_site(screw)).xpos)
    return placement.in_views(model, data, points, config.scene.image_scale)


def _start_offset(config: Config, rng: np.random.Generator) -> np.ndarray:
    """Tip start minus slot centre (m, torso frame): distance uniform in [start_min, start_max], direction
    uniform over the part of the upper hemisphere at least `start_elevation` above the head plane."""
    e = config.eval
    distance = rng.uniform(e.start_min, e.start_max)
    z = rng.uniform(np.sin(e.start_elevation), 1.0)  # uniform in z = uniform on the sphere's zone
    phi = rng.uniform(0, 2 * np.pi)
    r = np.sqrt(1 - z * z)
    return distance * np.array([r * np.cos(phi), r * np.sin(phi), z])
