"""Two renderers with one camera geometry; both return preprocessed uint8 (H, W, 3) views.

The model's cameras carry the intrinsics of the preprocessed (cropped) view (`world._add_cameras`),
so rendering a camera directly gives the paper's network input geometry without the raw frame.

- `ClassicRenderer`: MuJoCo's OpenGL renderer (EGL headless on CPU), shadows and reflections off,
  no multisampling (fast, see FACTS.md).
- `WarpRenderer`: MJX Warp batch ray tracing of many worlds at once (CPU or GPU).

Camera noise and exposure (`sensor_effects`) are applied by the caller with its own rng, so the same
clean render can be reused.
"""

from __future__ import annotations

import mujoco
import numpy as np

from research.sim import world


def sensor_effects(image: np.ndarray, rng: np.random.Generator, noise_std: float, gain: float) -> np.ndarray:
    """Exposure `gain` (brightness factor) and additive Gaussian noise of `noise_std` (0-255 units)."""
    out = image.astype(np.float32) * gain
    if noise_std > 0:
        out += rng.normal(0.0, noise_std, size=image.shape).astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def view_size(model: mujoco.MjModel) -> tuple[int, int]:
    """(width, height) of the views in pixels (all cameras share the preprocessed size)."""
    sizes = {tuple(int(v) for v in model.cam_resolution[i]) for i in range(model.ncam)}
    if len(sizes) != 1:
        raise ValueError(f"cameras of the model have different resolutions {sorted(sizes)}")
    return sizes.pop()


class ClassicRenderer:
    """MuJoCo OpenGL renderer of one model's cameras; use as a context manager or call `close()`."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        width, height = view_size(model)
        self._renderer = mujoco.Renderer(model, height, width)
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0

    def render(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """uint8 (H, W, 3) view of `camera` at `data`'s joint angles (kinematics recomputed here)."""
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_camlight(self.model, data)
        self._renderer.update_scene(data, camera)
        return self._renderer.render().copy()

    def segment(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """int (H, W) geom id seen at each pixel (-1: background)."""
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_camlight(self.model, data)
        self._renderer.enable_segmentation_rendering()
        try:
            self._renderer.update_scene(data, camera)
            seg = self._renderer.render()
        finally:
            self._renderer.disable_segmentation_rendering()
        return np.where(seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, seg[..., 0], -1)

    def views(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        """Views of both cameras, {'head': ..., 'torso': ...}."""
        return {camera: self.render(data, camera) for camera in world.CAMERAS}

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> "ClassicRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
