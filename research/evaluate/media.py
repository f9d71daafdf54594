"""A short GIF of a few closed-loop trials: head view | torso view | a side view of the tool and screw.

Frames are the 10 Hz estimator ticks (the very images the estimator saw, by the evaluation's renderer),
played at 10 frames/s;
the trials are run again here, after the evaluation, with the same seeds and the same estimator.
"""

from __future__ import annotations

import pathlib
from typing import Sequence

import imageio.v2 as imageio
import numpy as np

from research.config import Config
from research.evaluate.estimators import Estimator
from research.control.kinematics import Kinematics
from research.evaluate.lockstep import run_lockstep
from research.evaluate.plant import setup_trial, trial_world
from research.evaluate.trial import TrialSpec
from research.evaluate.views import plant_views
from research.sim import world


def record_gif(config: Config, estimator: Estimator, specs: Sequence[TrialSpec], path: str | pathlib.Path) -> pathlib.Path:
    """Run `specs` in lockstep while recording, then write one GIF with the trials one after another."""
    scene = trial_world(config)
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    trials = [setup_trial(scene, config, spec, kin) for spec in specs]
    frames: list[list[np.ndarray]] = [[] for _ in trials]

    def on_frame(index: int, tick: int, head: np.ndarray, torso: np.ndarray) -> None:
        frames[index].append(_tile([head, torso, trials[index].plant.render_side(head.shape[:2])]))

    run_lockstep([t.plant for t in trials], [t.servo for t in trials], estimator, config.control, on_frame,
                 views=plant_views(config, scene.model, len(trials)))
    for trial in trials:
        trial.plant.close()
    path = pathlib.Path(path)
    imageio.mimsave(path, [f for trial_frames in frames for f in trial_frames], duration=1000 / config.control.estimator_hz,
                    loop=0)
    return path


def _tile(images: Sequence[np.ndarray]) -> np.ndarray:
    """Images of one height side by side, with a 2-pixel white gap."""
    gap = np.full((images[0].shape[0], 2, 3), 255, np.uint8)
    parts = []
    for image in images:
        parts += [image, gap]
    return np.concatenate(parts[:-1], axis=1)
