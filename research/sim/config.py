"""Scene config: the simulated world and every realism knob (each on by default, paper-like values)."""

from __future__ import annotations

from dataclasses import dataclass, field

from research._validate import require


@dataclass
class FoveaConfig:
    """Per camera, a square window of the view at a finer pixel grid around the tool tip (`research.sim.fovea`)."""

    size: int = 0  # window side, pixels of the fovea grid; 0: no fovea
    scale: float = 1.0  # image scale of the fovea grid (1.0: the paper's 640x480, 0.23 mm/px at the slot, head)

    def check(self, image_scale: float) -> None:
        require(self.size >= 0, "scene.fovea.size", f"must be >= 0 pixels, got {self.size}")
        if self.size == 0:
            return
        require(self.size >= 16 and self.size % 16 == 0, "scene.fovea.size",
                f"must be a multiple of 16 pixels (the ResNet's stride), >= 16, got {self.size}")
        require(image_scale < self.scale <= 1.0, "scene.fovea.scale",
                f"must be finer than scene.image_scale ({image_scale}) and <= 1, got {self.scale}")
        require(all(abs(n * self.scale - round(n * self.scale)) < 1e-9 for n in (320, 240)), "scene.fovea.scale",
                f"must give whole pixels (320 * scale and 240 * scale integers), got {self.scale}")
        require(self.size <= 480 * self.scale, "scene.fovea.size",
                f"must fit the fovea grid's height ({round(480 * self.scale)} px), got {self.size}")


@dataclass
class LightingConfig:
    """How `scene.randomize_lighting` draws each group's lights (`research.sim.randomize`); the defaults are the
    range every committed network was trained on. Widen it to train for light the defaults never show (the
    robustness suite's light_intensity and light_direction conditions)."""

    gain: list[float] = field(default_factory=lambda: [0.6, 1.3])  # factor on each light's diffuse and ambient
    gain_draw: str = "uniform"  # "uniform" in the factor, or "log_uniform" (as often darker as brighter)
    direction_jitter: float = 0.5  # each light direction's horizontal components +- this (unit-vector scale)
    tint: float = 0.1  # per-channel colour factor 1 +- this

    def check(self) -> None:
        require(len(self.gain) == 2 and 0 < self.gain[0] <= self.gain[1], "scene.lighting.gain",
                f"must be [low, high] with 0 < low <= high, got {self.gain}")
        require(self.gain_draw in ("uniform", "log_uniform"), "scene.lighting.gain_draw",
                f"must be 'uniform' or 'log_uniform', got {self.gain_draw!r}")
        require(self.direction_jitter >= 0, "scene.lighting.direction_jitter",
                f"must be >= 0, got {self.direction_jitter}")
        require(0 <= self.tint < 1, "scene.lighting.tint", f"must be in [0, 1), got {self.tint}")


@dataclass
class SceneConfig:
    """The world: robot, cameras, screws, and what makes the task hard. Lengths in metres, angles in rad."""

    # Images: the network input is the central 640x480 of the frame resized to 1280x960, times this scale.
    image_scale: float = 0.25
    screws: list[int] = field(default_factory=lambda: [4, 6, 8])  # ISO 1207 sizes on the fixture, mm (M3-M8)
    # Whether the non-target screws show on the fixture. Off (default): each group's fixture carries only its
    # target screw, one test fixture per task as in the paper (Fig. 4a); the network has no input that says
    # which screw is the target, so with the others showing (45 mm apart) the far range is ambiguous.
    other_screws: bool = False
    # Robot realism.
    calibration_std: float = 0.003  # joint zero-point offset of the true robot vs the model, rad (1 sigma)
    encoder_bits: int = 14  # joint encoders quantise one turn into 2**bits steps
    # Position-actuator stiffness (N m/rad) and joint damping (N m s/rad) for (shoulder, elbow, wrist, head).
    actuator_kp: list[float] = field(default_factory=lambda: [600.0, 400.0, 100.0, 50.0])
    actuator_damping: list[float] = field(default_factory=lambda: [30.0, 20.0, 4.0, 2.0])
    # Cameras: torso camera fixed on the chest looking at a point; nominal head angles (yaw, pitch), rad.
    torso_cam_pos: list[float] = field(default_factory=lambda: [0.10, -0.04, 0.15])
    torso_cam_target: list[float] = field(default_factory=lambda: [0.42, -0.06, 0.09])
    head_yaw: float = -0.14
    head_pitch: float = 0.54
    # Per measurement group.
    grasp_offset: float = 0.004  # tool position in the hand, uniform +- this, m
    grasp_tilt: float = 0.03  # tool tilt in the hand, uniform +- this, rad
    misalignment: float = 0.035  # tool-to-screw rotational misalignment bound, rad
    fixture_range: float = 0.03  # fixture placement on the bench, uniform +- this in x and y, m
    fixture_yaw_range: float = 0.15  # fixture rotation on the bench, uniform +- this, rad
    slot_angle_range: float = 0.5  # each screw's slot direction about its nominal one, uniform +- this, rad
    # Head angles about the nominal ones; the cropped head view spans only +-8.2 deg x +-6.3 deg.
    head_yaw_range: float = 0.05  # uniform +- this, rad
    head_pitch_range: float = 0.04  # uniform +- this, rad
    # Appearance.
    randomize_lighting: bool = True
    lighting: LightingConfig = field(default_factory=LightingConfig)  # the ranges it draws from
    randomize_materials: bool = True
    clutter_objects: int = 4
    camera_noise_std: float = 3.0  # additive Gaussian pixel noise, in 0-255 units (research.sim.render)
    exposure_range: float = 0.15  # brightness gain uniform in 1 +- this
    fovea: FoveaConfig = field(default_factory=FoveaConfig)  # off by default (size 0)

    def __post_init__(self) -> None:
        require(0.05 <= self.image_scale <= 1.0, "scene.image_scale", f"must be in [0.05, 1], got {self.image_scale}")
        require(all(abs(n * self.image_scale - round(n * self.image_scale)) < 1e-9 for n in (320, 240)),
                "scene.image_scale", f"must give whole pixels (320 * scale and 240 * scale integers), "
                f"got {self.image_scale}")
        from research.sim.world import ISO1207  # the sizes the world can build (world imports this module)

        require(len(self.screws) > 0 and set(self.screws) <= set(ISO1207),
                "scene.screws", f"must be a non-empty subset of {sorted(ISO1207)}, got {self.screws}")
        require(self.calibration_std >= 0, "scene.calibration_std", f"must be >= 0, got {self.calibration_std}")
        require(8 <= self.encoder_bits <= 24, "scene.encoder_bits", f"must be in [8, 24], got {self.encoder_bits}")
        for key in ("actuator_kp", "actuator_damping"):
            values = getattr(self, key)
            require(len(values) == 4 and min(values) >= 0 and (key != "actuator_kp" or min(values) > 0),
                    f"scene.{key}", f"must be 4 values (shoulder, elbow, wrist, head), > 0, got {values}")
        for key in ("torso_cam_pos", "torso_cam_target"):
            require(len(getattr(self, key)) == 3, f"scene.{key}", f"must be (x, y, z) in m, got {getattr(self, key)}")
        for key in ("grasp_offset", "grasp_tilt", "misalignment", "fixture_range", "fixture_yaw_range",
                    "slot_angle_range", "head_yaw_range",
                    "head_pitch_range", "camera_noise_std", "exposure_range"):
            require(getattr(self, key) >= 0, f"scene.{key}", f"must be >= 0, got {getattr(self, key)}")
        require(self.exposure_range < 1, "scene.exposure_range", f"must be < 1, got {self.exposure_range}")
        require(self.clutter_objects >= 0, "scene.clutter_objects", "must be >= 0")
        self.lighting.check()
        self.fovea.check(self.image_scale)
