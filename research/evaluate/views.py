"""The closed loop's camera views: each running trial's head and torso images at a 10 Hz tick, made by the
renderer the network's training data was made with (`eval.renderer`; empty: `data.renderer`), so that a
network trained on MuJoCo Warp's images is not evaluated on the classic OpenGL renderer's shading, or the
other way round.

    views = plant_views(config, world_model, batch)   # once per worker
    views(plants) -> [(head uint8 (H, W, 3), torso uint8 (H, W, 3), fovea dict or None), ...]

'classic': each plant renders its own world with the CPU OpenGL renderer. 'warp': one MuJoCo Warp batch
renderer per worker renders every running plant's world (its randomised fields) at once, on the default
Warp device. Either way the plant then applies its exposure gain and camera noise (`SimPlant.observe`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Sequence

import mujoco
import numpy as np

from research.config import Config
from research.sim import fovea, render, world
from research.sim.config import SceneConfig

if TYPE_CHECKING:  # the plant calls its views: an import at run time would go round in a circle
    from research.evaluate.plant import SimPlant

PlantViews = Callable[[Sequence["SimPlant"]], list[tuple[np.ndarray, np.ndarray, dict | None]]]


def eval_renderer(config: Config) -> str:
    """The renderer of the closed loop's views: `eval.renderer`, or the data's where that is empty."""
    return config.eval.renderer or config.data.renderer


def classic_views(plants: Sequence) -> list[tuple[np.ndarray, np.ndarray, dict | None]]:
    """Each plant's own classic render (with its fovea windows, where it has a fovea)."""
    return [plant.render() for plant in plants]


class WarpViews:
    """One Warp batch renderer of `batch` worlds of `model` (the trials' nominal world), each plant rendered
    with its own randomised fields; a call with fewer plants pads with the first. With a fovea (`scene` given,
    `scene.fovea.size` > 0) a second one renders each plant's windows where its readings put them."""

    def __init__(self, model: mujoco.MjModel, batch: int, scene: SceneConfig | None = None):
        self.renderer = render.WarpRenderer(model, batch)
        self.windows = fovea.WarpWindows(model, scene, batch) if scene is not None and scene.fovea.size else None
        self.batch = batch

    def __call__(self, plants: Sequence) -> list[tuple[np.ndarray, np.ndarray, dict | None]]:
        if not 1 <= len(plants) <= self.batch:
            raise ValueError(f"{len(plants)} plants for a Warp renderer of {self.batch} worlds")
        padded = list(plants) + [plants[0]] * (self.batch - len(plants))
        qpos = np.stack([plant.data.qpos for plant in padded])
        fields = {name: np.concatenate([plant.fields[name] for plant in padded]) for name in padded[0].fields}
        clean = self.renderer.render(qpos, fields)
        views = [{camera: clean[camera][i] for camera in world.CAMERAS} for i in range(len(plants))]
        if self.windows is not None:
            origins = np.stack([p.locator.origins(p.arm_encoders()[None], p.head_encoders()[None])[0] for p in padded])
            windows = {c: np.asarray(v) for c, v in self.windows.pixels(qpos, fields, origins).items()}
            for i, view in enumerate(views):
                view.update({f"fovea/{c}": windows[c][i] for c in world.CAMERAS}, fovea_origin=origins[i])
        return [plant.observe(view) for plant, view in zip(plants, views)]


def plant_views(config: Config, model: mujoco.MjModel, batch: int) -> PlantViews:
    """The views of up to `batch` plants of `model`'s world at once, by `eval_renderer(config)`."""
    return classic_views if eval_renderer(config) == "classic" else WarpViews(model, batch, config.scene)
