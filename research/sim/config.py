"""Scene config: the simulated world and every realism knob (each on by default, paper-like values)."""

from __future__ import annotations

from dataclasses import dataclass, field

from research._validate import require


@dataclass
class SceneConfig:
    """The world: robot, cameras, screws, and what makes the task hard. Lengths in metres, angles in rad."""

    # Images: the network input is the central 640x480 of the frame resized to 1280x960, times this scale.
    image_scale: float = 0.25
    screws: list[int] = field(default_factory=lambda: [4, 6, 8])  # ISO 1207 sizes on the fixture, mm
    # Robot realism.
    calibration_std: float = 0.003  # joint zero-point offset of the true robot vs the model, rad (1 sigma)
    encoder_bits: int = 14  # joint encoders quantise one turn into 2**bits steps
    actuator_kp: float = 150.0  # position-actuator stiffness, N m / rad
    actuator_damping: float = 8.0  # joint damping, N m s / rad
    # Per measurement group.
    grasp_offset: float = 0.004  # tool position in the hand, uniform +- this, m
    grasp_tilt: float = 0.03  # tool tilt in the hand, uniform +- this, rad
    misalignment: float = 0.035  # tool-to-screw rotational misalignment bound, rad
    fixture_range: float = 0.04  # fixture placement on the bench, uniform +- this in x and y, m
    head_yaw_range: float = 0.25  # head yaw about its nominal value, uniform +- this, rad
    head_pitch_range: float = 0.15  # head pitch about its nominal value, uniform +- this, rad
    # Appearance.
    randomize_lighting: bool = True
    randomize_materials: bool = True
    clutter_objects: int = 4
    camera_noise_std: float = 3.0  # additive pixel noise, in 0-255 units
    exposure_range: float = 0.15  # brightness gain uniform in 1 +- this

    def __post_init__(self) -> None:
        require(0.05 <= self.image_scale <= 1.0, "scene.image_scale", f"must be in [0.05, 1], got {self.image_scale}")
        require(len(self.screws) > 0 and set(self.screws) <= {4, 6, 8}, "scene.screws",
                f"must be a non-empty subset of [4, 6, 8], got {self.screws}")
        require(self.calibration_std >= 0, "scene.calibration_std", f"must be >= 0, got {self.calibration_std}")
        require(8 <= self.encoder_bits <= 24, "scene.encoder_bits", f"must be in [8, 24], got {self.encoder_bits}")
        require(self.actuator_kp > 0, "scene.actuator_kp", f"must be > 0, got {self.actuator_kp}")
        for key in ("grasp_offset", "grasp_tilt", "misalignment", "fixture_range", "head_yaw_range",
                    "head_pitch_range", "camera_noise_std", "exposure_range", "actuator_damping"):
            require(getattr(self, key) >= 0, f"scene.{key}", f"must be >= 0, got {getattr(self, key)}")
        require(self.clutter_objects >= 0, "scene.clutter_objects", "must be >= 0")
