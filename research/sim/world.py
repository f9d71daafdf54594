"""The simulated world, built from one parametrised `mujoco.MjSpec` source.

Frames and units: metres, radians; the torso frame is the world frame (x forward, y left, z up), the
torso is fixed at the origin. The robot is an upper-body humanoid: two 7-DOF arms (shoulder pitch,
roll, yaw; elbow; wrist yaw, pitch, roll), a 2-DOF head (yaw, pitch) carrying the head camera, a fixed
torso camera, and an electric screwdriver with a slotted bit held in the right hand. In front of it a
workbench carries a fixture plate with slotted cheese-head screws (ISO 1207) and some clutter.

The same robot-building function writes `kinematics_xml`, the robot alone under an anchor body at the
origin, which `pinocchio.buildModelFromMJCF` loads with the same joint order, ranges and frames
(sites become pinocchio frames; a site "head_cam" sits at the head camera).

Everything that varies (calibration, grasp, fixture placement, lighting...) is applied to the compiled
model by `research.sim.randomize`; `build` gives the nominal world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

from research.sim import cameras
from research.sim.config import SceneConfig

# ---- Names (the public vocabulary; see docs/interfaces.md) ----------------------------------------
_ARM_PARTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch",
              "wrist_roll")
ARM_JOINTS = tuple(f"r_{p}" for p in _ARM_PARTS)  # right arm, holds the tool, shoulder -> wrist
LEFT_ARM_JOINTS = tuple(f"l_{p}" for p in _ARM_PARTS)
HEAD_JOINTS = ("head_yaw", "head_pitch")
ROBOT_JOINTS = ARM_JOINTS + LEFT_ARM_JOINTS + HEAD_JOINTS  # model joint order (qpos = these, in order)
EE_SITE = "ee"  # right hand flange (palm centre): the controller's end-effector frame
TIP_SITE = "tool_tip"  # bit tip on the tool body; x axis along the blade, z axis along the tool (up)
HEAD_CAM_SITE = "head_cam"  # at the head camera, same frame as the camera (looks along -z)
TORSO_CAM_SITE = "torso_cam"
CAMERAS = ("head", "torso")
TOOL_BODY = "tool"
FIXTURE_BODY = "fixture"
ROBOT_BODY = "robot"  # the anchor body at the origin
SITE_GROUP = 4  # sites live in a group the renderers do not draw


def slot_site(size: int) -> str:
    """Site at the slot centre (top surface centre) of screw M`size`; its x axis runs along the slot."""
    return f"slot_M{size}"


def screw_body(size: int) -> str:
    """Body of screw M`size` (child of the fixture; its z axis is the screw axis, up)."""
    return f"screw_M{size}"


def clutter_body(index: int) -> str:
    return f"clutter_{index}"


# ---- Screws: ISO 1207 slotted cheese-head (DIN 84), metres ---------------------------------------
@dataclass(frozen=True)
class ScrewSize:
    """ISO 1207 head: diameter dk, height k, slot width n (nominal), slot depth t (min), metres."""

    dk: float
    k: float
    n: float
    t: float


ISO1207 = {3: ScrewSize(0.0055, 0.0020, 0.0008, 0.00085),
           4: ScrewSize(0.0070, 0.0026, 0.0012, 0.0011),
           5: ScrewSize(0.0085, 0.0033, 0.0012, 0.0013),
           6: ScrewSize(0.0100, 0.0039, 0.0016, 0.0016),
           8: ScrewSize(0.0130, 0.0050, 0.0020, 0.0020)}


# ---- Robot geometry: human-like link lengths (m), joint limits (rad) -------------------------------
SHOULDER_POS = np.array([0.0, -0.19, 0.30])  # right shoulder centre; the left one is mirrored in y
UPPER_ARM = 0.28  # shoulder -> elbow
FOREARM = 0.25  # elbow -> wrist
HAND = 0.08  # wrist -> palm centre (ee site)
NECK_POS = np.array([0.0, 0.0, 0.40])  # head yaw axis foot
HEAD_PITCH_HEIGHT = 0.06  # head pitch axis above the yaw joint
HEAD_CAM_POS = np.array([0.09, 0.0, 0.06])  # head camera in the head pitch link
HEAD_CAM_TILT = 0.35  # head camera mounted looking down by this much, rad
# Right-arm joints: (axis in the parent link, range). Zero pose: arm hanging straight down.
_RIGHT_ARM = {
    "shoulder_pitch": ((0, 1, 0), (-3.1, 0.8)),  # negative lifts the arm forward
    "shoulder_roll": ((1, 0, 0), (-2.6, 0.5)),  # negative abducts (away from the body)
    "shoulder_yaw": ((0, 0, 1), (-1.5, 1.5)),
    "elbow": ((0, 1, 0), (-2.6, 0.0)),  # negative flexes
    "wrist_yaw": ((0, 0, 1), (-1.6, 1.6)),  # pronation / supination
    "wrist_pitch": ((0, 1, 0), (-1.3, 1.3)),  # flexion / extension
    "wrist_roll": ((1, 0, 0), (-0.6, 0.6)),  # radial / ulnar deviation
}
_HEAD = {"head_yaw": ((0, 0, 1), (-1.2, 1.2)), "head_pitch": ((0, 1, 0), (-0.6, 1.1))}  # + looks down
_LINK_MASS = {"shoulder_pitch": 0.3, "shoulder_roll": 0.3, "shoulder_yaw": 1.5, "elbow": 1.0,
              "wrist_yaw": 0.1, "wrist_pitch": 0.1, "wrist_roll": 0.4}  # kg
_LIMB_RADIUS = {"shoulder_yaw": 0.035, "elbow": 0.03}  # upper-arm and forearm capsules, m

# ---- Tool: electric screwdriver, tool frame at the grasp point, z along the tool (tip at -z) ------
TOOL_TIP = np.array([0.0, 0.0, -0.16])  # tip of the blade in the tool frame
# The hand frame (wrist-roll link) has z along the forearm (to the elbow) and y out of the palm (the
# palm faces the body when the arm hangs); the tool lies across the fist along the hand's x axis, tip
# out of the little-finger side (hand -x). Tool frame: x = hand y (blade across), z = hand x (up).
TOOL_GRASP_POS = np.array([0.0, 0.035, -0.09])  # nominal tool frame in the hand frame (ee at z=-HAND)
TOOL_GRASP_QUAT = np.array([0.5, 0.5, 0.5, 0.5])  # tool axes (x, y, z) = hand axes (y, z, x)
BLADE = (0.0045, 0.0004, 0.004)  # slotted blade half-width, half-thickness, length, m
TOOL_CONTACT_GEOMS = ("bit", "blade")  # the tool's parts that can touch the screw head and the fixture
TOOL_FRICTION = 0.3  # sliding friction of steel bit on steel head (MuJoCo's default, 1, is rubber on rubber)

# ---- Bench and fixture -----------------------------------------------------------------------------
BENCH_TOP = 0.06  # bench top height, m
BENCH_CENTRE = np.array([0.50, -0.05])
BENCH_HALF = np.array([0.32, 0.45])
PLATE_HALF = np.array([0.04, 0.075, 0.006])  # fixture plate half sizes, m
SCREW_SPACING = 0.045  # along the plate's y axis, m
# The work point is in front of the body, left of the right shoulder, so that the right forearm comes in
# diagonally and leaves the head camera's line of sight to the tool tip free.
WORK_POINT = np.array([0.42, -0.06])  # nominal (x, y) of the target screw, m
SLOT_YAW = 2.1  # nominal slot direction (angle of the slot from world x), matching the hand there, rad
# Ready pose (rad, ROBOT_JOINTS order): the tool tip on the nominal slot, head looking at it; an IK seed.
READY_POSE = np.array([-0.68, -0.05, 0.27, -1.6, -0.26, 0.66, 0.18,  # right arm
                       0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  # left arm, hanging
                       -0.14, 0.54])  # head yaw, pitch


@dataclass
class World:
    """The nominal world: the compiled model and the robot-only MJCF for pinocchio."""

    model: mujoco.MjModel
    kinematics_xml: str
    cfg: SceneConfig


def build(cfg: SceneConfig, tool_contacts: bool = False,
          additions: Callable[[mujoco.MjSpec], None] | None = None) -> World:
    """Compile the nominal world (no calibration offsets, nominal grasp, nominal fixture, all screws); with
    `tool_contacts`, the bit and blade collide with the scene (see `_make_tool_collide`); `additions(spec)`
    adds to the scene before compiling (an evaluation condition's objects, `research.evaluate.conditions`;
    the robot, and so `kinematics_xml`, stays as it is)."""
    spec = build_spec(cfg, tool_contacts)
    if additions is not None:
        additions(spec)
    return World(model=compile_spec(spec), kinematics_xml=robot_spec(cfg).to_xml(), cfg=cfg)


def build_spec(cfg: SceneConfig, tool_contacts: bool = False) -> mujoco.MjSpec:
    """The world's spec (robot, bench, fixture, cameras, lights), before compilation."""
    spec = _new_spec("det_world")
    _add_appearance_assets(spec)
    _add_robot(spec, cfg)
    if tool_contacts:
        _make_tool_collide(spec)
    _add_scene(spec, cfg)
    _add_cameras(spec, cfg)
    return spec


def robot_spec(cfg: SceneConfig) -> mujoco.MjSpec:
    """The robot alone (anchor body at the origin): the source of `kinematics_xml`."""
    spec = _new_spec("det_robot")
    _add_robot(spec, cfg)
    return spec


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile through the XML text, so MuJoCo reads the same (6-digit) numbers as pinocchio."""
    return mujoco.MjModel.from_xml_string(spec.to_xml())


# ---- Builders --------------------------------------------------------------------------------------
def _new_spec(name: str) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.autolimits = True
    spec.compiler.degree = False  # angles in radians, also in the exported XML
    spec.option.timestep = 0.002
    spec.visual.global_.offwidth = max(s.width for s in cameras.SENSORS.values())
    spec.visual.global_.offheight = max(s.height for s in cameras.SENSORS.values())
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.headlight.diffuse = [0.15, 0.15, 0.15]
    spec.visual.headlight.ambient = [0.05, 0.05, 0.05]
    return spec


def _inertial(body: mujoco.MjsBody, mass: float, com: np.ndarray, radius: float) -> None:
    """An explicit inertial (pinocchio needs one per body): a solid sphere of `radius` at `com`."""
    body.explicitinertial = True
    body.mass = mass
    body.ipos = com
    body.inertia = [0.4 * mass * radius**2] * 3


def _visual(body: mujoco.MjsBody, rgba, **geom) -> mujoco.MjsGeom:
    """A geom that is seen but never collides (the robot is kinematic for contacts)."""
    return body.add_geom(rgba=rgba, contype=0, conaffinity=0, mass=0, **geom)


SKIN = (0.78, 0.80, 0.84, 1.0)
DARK = (0.15, 0.15, 0.17, 1.0)


def _add_robot(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """Anchor body 'robot' at the origin with torso, arms, head, hand and tool; actuators."""
    robot = spec.worldbody.add_body(name=ROBOT_BODY, pos=[0, 0, 0])
    _inertial(robot, 10.0, np.array([0, 0, 0.2]), 0.15)
    _visual(robot, SKIN, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.08, 0.15, 0.20], pos=[-0.02, 0, 0.18])
    torso_cam_pos = np.array(cfg.torso_cam_pos)
    robot.add_site(name=TORSO_CAM_SITE, pos=torso_cam_pos, size=[0.005] * 3, group=SITE_GROUP,
                   quat=_look_at(torso_cam_pos, np.array(cfg.torso_cam_target)))
    _visual(robot, DARK, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.012, 0.03, 0.012],
            pos=torso_cam_pos - np.array([0.012, 0, 0]))
    _add_arm(spec, robot, "r", cfg)
    _add_arm(spec, robot, "l", cfg)
    _add_head(spec, robot, cfg)


def _add_joint(spec: mujoco.MjSpec, body: mujoco.MjsBody, name: str, axis, limits, kp: float,
               damping: float) -> None:
    """A hinge joint with a position actuator of stiffness `kp` (N m/rad) and joint damping (N m s/rad)."""
    body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis, range=limits,
                   damping=damping, armature=0.02)
    act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=kp)
    act.ctrlrange = limits
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def _joint_gains(cfg: SceneConfig, part: str) -> tuple[float, float]:
    """(kp, damping) of an arm joint from the config's shoulder/elbow/wrist values."""
    group = 0 if part.startswith("shoulder") else 1 if part == "elbow" else 2
    return cfg.actuator_kp[group], cfg.actuator_damping[group]


def _add_arm(spec: mujoco.MjSpec, robot: mujoco.MjsBody, side: str, cfg: SceneConfig) -> None:
    """A 7-DOF arm; side 'r' holds the tool, side 'l' is the right one mirrored in y."""
    mirror = 1.0 if side == "r" else -1.0
    parent = robot
    offsets = {"shoulder_pitch": SHOULDER_POS * [1, mirror, 1], "elbow": [0, 0, -UPPER_ARM],
               "wrist_yaw": [0, 0, -FOREARM]}
    for part in _ARM_PARTS:
        axis, (lo, hi) = _RIGHT_ARM[part]
        if side == "l" and axis != (0, 1, 0):  # mirroring in y flips rotations about x and z
            lo, hi = -hi, -lo
        body = parent.add_body(name=f"{side}_{part}_link", pos=offsets.get(part, [0, 0, 0]))
        kp, damping = _joint_gains(cfg, part)
        _add_joint(spec, body, f"{side}_{part}", axis, (lo, hi), kp, damping)
        length = {"shoulder_yaw": UPPER_ARM, "elbow": FOREARM, "wrist_roll": HAND}.get(part, 0.0)
        _inertial(body, _LINK_MASS[part], np.array([0, 0, -length / 2]), max(length / 2, 0.03))
        if part in _LIMB_RADIUS:  # upper arm and forearm
            _visual(body, SKIN, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[_LIMB_RADIUS[part], 0, 0],
                    fromto=[0, 0, -0.02, 0, 0, -length + 0.02])
        parent = body
    _add_hand(spec, parent, side)


def _add_hand(spec: mujoco.MjSpec, wrist: mujoco.MjsBody, side: str) -> None:
    """Palm and (visual) fingers; the right hand carries the ee site and the tool."""
    palm = 1.0 if side == "r" else -1.0  # the palm faces the body: +y for the right hand
    _visual(wrist, SKIN, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.015, 0.045], pos=[0, 0, -0.05])
    for x in (-0.027, -0.009, 0.009, 0.027):  # fingers curled around the tool handle (visual only)
        _visual(wrist, SKIN, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.0085, 0, 0],
                fromto=[x, palm * 0.015, -0.068, x, palm * 0.062, -0.072])
        _visual(wrist, SKIN, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.0085, 0, 0],
                fromto=[x, palm * 0.062, -0.072, x, palm * 0.058, -0.11])
    if side != "r":
        return
    wrist.add_site(name=EE_SITE, pos=[0, 0, -HAND], size=[0.006] * 3, group=SITE_GROUP)
    tool = wrist.add_body(name=TOOL_BODY, pos=TOOL_GRASP_POS, quat=TOOL_GRASP_QUAT)
    _add_tool(tool)


def _add_tool(tool: mujoco.MjsBody) -> None:
    """Electric screwdriver: body, chuck, bit shaft and slotted blade; tip site at the blade end."""
    _inertial(tool, 0.5, np.array([0, 0, 0.02]), 0.05)
    cyl = mujoco.mjtGeom.mjGEOM_CYLINDER
    _visual(tool, (0.10, 0.25, 0.55, 1), type=cyl, size=[0.019, 0, 0], fromto=[0, 0, -0.05, 0, 0, 0.11],
            name="tool_housing")
    _visual(tool, DARK, type=cyl, size=[0.011, 0, 0], fromto=[0, 0, -0.065, 0, 0, -0.05], name="chuck")
    half_w, half_t, length = BLADE
    _visual(tool, (0.55, 0.55, 0.58, 1), type=cyl, size=[0.003, 0, 0],
            fromto=[0, 0, TOOL_TIP[2] + length, 0, 0, -0.065], name="bit")
    _visual(tool, (0.62, 0.62, 0.66, 1), type=mujoco.mjtGeom.mjGEOM_BOX, size=[half_w, half_t, length / 2],
            pos=TOOL_TIP + [0, 0, length / 2], name="blade")
    tool.add_site(name=TIP_SITE, pos=TOOL_TIP, size=[0.001] * 3, group=SITE_GROUP)


def _make_tool_collide(spec: mujoco.MjSpec) -> None:
    """Let the bit and blade collide with the scene (screw heads, fixture plate, bench).

    Every robot and tool geom is otherwise visual-only: the data generator places the arm kinematically and
    needs no contacts. A closed-loop trial needs them for the parts that reach the screw, or the servo could
    push the tip into the head or the plate, where no real tool can be. The tool's geoms get priority, so
    their friction (`TOOL_FRICTION`) is the contact's. (Set before compiling: MuJoCo leaves bodies without
    collision geoms out of its collision phases, so switching contypes on a compiled model does nothing.)"""
    for name in TOOL_CONTACT_GEOMS:
        geom = spec.geom(name)
        geom.contype, geom.conaffinity, geom.priority = 1, 1, 1
        geom.friction = [TOOL_FRICTION, 0.005, 0.0001]


def _add_head(spec: mujoco.MjSpec, robot: mujoco.MjsBody, cfg: SceneConfig) -> None:
    """Neck yaw link and head pitch link with the head camera site."""
    yaw = robot.add_body(name="head_yaw_link", pos=NECK_POS)
    _add_joint(spec, yaw, "head_yaw", *_HEAD["head_yaw"], cfg.actuator_kp[3], cfg.actuator_damping[3])
    _inertial(yaw, 0.3, np.array([0, 0, 0.03]), 0.03)
    _visual(yaw, SKIN, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.03, 0.03, 0], pos=[0, 0, 0.02])
    pitch = yaw.add_body(name="head_pitch_link", pos=[0, 0, HEAD_PITCH_HEIGHT])
    _add_joint(spec, pitch, "head_pitch", *_HEAD["head_pitch"], cfg.actuator_kp[3], cfg.actuator_damping[3])
    _inertial(pitch, 1.2, np.array([0.02, 0, 0.05]), 0.08)
    _visual(pitch, SKIN, type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.08, 0.075, 0.09], pos=[0.0, 0, 0.07])
    view = np.array([math.cos(HEAD_CAM_TILT), 0, -math.sin(HEAD_CAM_TILT)])
    _visual(pitch, DARK, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.012, 0.01, 0],  # housing behind the lens
            pos=HEAD_CAM_POS - 0.012 * view, quat=_quat_axis_angle([0, 1, 0], math.pi / 2 + HEAD_CAM_TILT))
    pitch.add_site(name=HEAD_CAM_SITE, pos=HEAD_CAM_POS, quat=_head_cam_quat(), size=[0.005] * 3,
                   group=SITE_GROUP)


def _add_cameras(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """Cameras 'head' and 'torso' at their sites, with the intrinsics of the preprocessed view."""
    for name, site in (("head", HEAD_CAM_SITE), ("torso", TORSO_CAM_SITE)):
        s = spec.site(site)
        body = s.parent
        k = cameras.crop_intrinsics(name, cfg.image_scale)
        cam = body.add_camera(name=name, pos=s.pos, quat=s.quat)
        cam.resolution = [k.width, k.height]
        cam.sensor_size = [k.width, k.height]
        cam.focal_pixel = [k.fx, k.fy]
        cam.principal_pixel = [0.0, 0.0]


def _add_appearance_assets(spec: mujoco.MjSpec) -> None:
    """Textures and materials the randomiser chooses from (bench and fixture), and the screws' metal."""
    builtin, tex2d = mujoco.mjtBuiltin, mujoco.mjtTexture.mjTEXTURE_2D
    textures = {
        "wood": dict(builtin=builtin.mjBUILTIN_FLAT, rgb1=[0.55, 0.42, 0.30], rgb2=[0.40, 0.30, 0.20],
                     mark=mujoco.mjtMark.mjMARK_RANDOM, random=0.25, markrgb=[0.35, 0.25, 0.15]),
        "checker": dict(builtin=builtin.mjBUILTIN_CHECKER, rgb1=[0.55, 0.55, 0.55], rgb2=[0.45, 0.45, 0.48]),
        "grain": dict(builtin=builtin.mjBUILTIN_FLAT, rgb1=[0.35, 0.36, 0.38], rgb2=[0.3, 0.3, 0.3],
                      mark=mujoco.mjtMark.mjMARK_RANDOM, random=0.5, markrgb=[0.5, 0.5, 0.52]),
    }
    for name, kw in textures.items():
        spec.add_texture(name=f"tex_{name}", type=tex2d, width=256, height=256, **kw)
        spec.add_material(name=f"mat_bench_{name}", textures=["", f"tex_{name}"], texrepeat=[3, 3],
                          rgba=BENCH_RGBA)
        spec.add_material(name=f"mat_fixture_{name}", textures=["", f"tex_{name}"], texrepeat=[8, 8],
                          rgba=FIXTURE_RGBA)
    spec.add_material(name="mat_screw", rgba=[0.55, 0.56, 0.6, 1], specular=0.3, shininess=0.5)


# Directional lights (direction, colours); the randomiser varies direction, intensity and colour.
LIGHTS = {
    "key": dict(pos=[0.3, -0.3, 1.5], dir=[0.0, 0.2, -1.0], diffuse=[0.7, 0.7, 0.7],
                specular=[0.2, 0.2, 0.2], ambient=[0.25, 0.25, 0.25]),
    "fill": dict(pos=[0.4, 0.5, 1.0], dir=[0.0, -0.5, -1.0], diffuse=[0.3, 0.3, 0.3],
                 specular=[0.0, 0.0, 0.0], ambient=[0.0, 0.0, 0.0]),
}
BENCH_RGBA = (1.0, 1.0, 1.0, 1.0)  # nominal colour of the bench materials (times the texture)
FIXTURE_RGBA = (0.8, 0.8, 0.85, 1.0)
BENCH_MATERIALS = ("mat_bench_wood", "mat_bench_checker", "mat_bench_grain")
FIXTURE_MATERIALS = ("mat_fixture_grain", "mat_fixture_checker", "mat_fixture_wood")


def _add_scene(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """Floor, bench, fixture plate with the screws, clutter and lights."""
    wb = spec.worldbody
    wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], pos=[0, 0, -0.8],
                rgba=[0.35, 0.35, 0.38, 1])
    wb.add_geom(name="back_wall", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 2, 1.2], pos=[1.6, 0, 0.2],
                rgba=[0.6, 0.62, 0.6, 1])
    wb.add_geom(name="bench", type=mujoco.mjtGeom.mjGEOM_BOX, size=[*BENCH_HALF, 0.02],
                pos=[*BENCH_CENTRE, BENCH_TOP - 0.02], material=BENCH_MATERIALS[0])
    fixture = wb.add_body(name=FIXTURE_BODY, pos=[*nominal_fixture_xy(cfg.screws[0]), BENCH_TOP])
    fixture.add_geom(name="plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=PLATE_HALF,
                     pos=[0, 0, PLATE_HALF[2]], material=FIXTURE_MATERIALS[0])
    for size in cfg.screws:
        _add_screw(spec, fixture, size)
    for i in range(cfg.clutter_objects):
        add_clutter(spec, clutter_body(i), i)
    for name, light in LIGHTS.items():
        wb.add_light(name=name, type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=False, **light)


def add_clutter(spec: mujoco.MjSpec, name: str, index: int) -> mujoco.MjsBody:
    """A clutter object on the bench: body `name` with geom `<name>_geom`, a box (even `index`) or a cylinder
    (odd) 5 cm across and 6 cm high; the randomiser places and colours it."""
    body = spec.worldbody.add_body(name=name, pos=[0.6, 0.25 - 0.12 * index, BENCH_TOP])
    shape = (mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER)[index % 2]
    body.add_geom(name=f"{name}_geom", type=shape, size=[0.025, 0.02, 0.03], pos=[0, 0, 0.03],
                  rgba=[0.5, 0.3 + 0.1 * index, 0.2, 1])
    return body


def screw_xy_on_plate(size: int) -> np.ndarray:
    """(x, y) of screw M`size` in the fixture frame, m (M3 to M8 in a row along y, 22.5 mm per size step)."""
    return np.array([0.0, (size - 6) / 2 * SCREW_SPACING])


def nominal_fixture_xy(size: int) -> np.ndarray:
    """Fixture (x, y) on the bench that puts screw M`size` on the nominal work point, m."""
    return WORK_POINT - screw_xy_on_plate(size)


def _add_screw(spec: mujoco.MjSpec, fixture: mujoco.MjsBody, size: int) -> None:
    """Cheese head: a full disc below the slot bottom and two convex half-heads beside the slot."""
    iso = ISO1207[size]
    top = 2 * PLATE_HALF[2] + iso.k
    screw = fixture.add_body(name=screw_body(size), pos=[*screw_xy_on_plate(size), 0.0],
                             quat=_quat_axis_angle([0, 0, 1], SLOT_YAW))
    screw.add_geom(name=f"head_M{size}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, material="mat_screw",
                   size=[iso.dk / 2, (iso.k - iso.t) / 2, 0], pos=[0, 0, top - iso.t - (iso.k - iso.t) / 2])
    for side in (1, -1):
        mesh = f"half_head_M{size}_{'a' if side > 0 else 'b'}"
        spec.add_mesh(name=mesh, uservert=_half_head_vertices(iso, side).ravel().tolist())
        screw.add_geom(name=mesh, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh, material="mat_screw",
                       pos=[0, 0, top - iso.t])
    screw.add_site(name=slot_site(size), pos=[0, 0, top], size=[0.0005] * 3, group=SITE_GROUP)


def _half_head_vertices(iso: ScrewSize, side: int, segments: int = 24) -> np.ndarray:
    """Vertices (N, 3) of the circular segment y*side >= n/2 of the head disc, z from 0 to t (m)."""
    r = iso.dk / 2
    start = math.asin(iso.n / 2 / r)
    angles = np.linspace(start, math.pi - start, segments)
    xy = np.stack([r * np.cos(angles), side * r * np.sin(angles)], axis=1)
    return np.concatenate([np.c_[xy, np.zeros(segments)], np.c_[xy, np.full(segments, iso.t)]])


# ---- Orientation helpers -----------------------------------------------------------------------------
def _quat_axis_angle(axis, angle: float) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, float), angle)
    return q


def _mat_to_quat(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, float).ravel())
    return q


def _look_at(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Quaternion of a MuJoCo camera at `pos` looking at `target` with the world z axis up in the image."""
    back = (pos - target) / np.linalg.norm(pos - target)  # camera z axis
    right = np.cross([0, 0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return _mat_to_quat(np.stack([right, up, back], axis=1))


def _head_cam_quat() -> np.ndarray:
    """Camera looking along the head's +x, tilted down by HEAD_CAM_TILT, head z up in the image."""
    c, s = math.cos(HEAD_CAM_TILT), math.sin(HEAD_CAM_TILT)
    view = np.array([c, 0, -s])
    up = np.array([s, 0, c])
    right = np.cross(view, up)
    return _mat_to_quat(np.stack([right, up, -view], axis=1))
