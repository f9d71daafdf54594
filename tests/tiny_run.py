"""The tiny sweep the end-to-end tests share: two points (DET-MPH, DET-SPH) of one dataset of a few groups at
80x60, a tiny network, one epoch, one closed-loop trial per screw. `tests/conftest.py`'s `tiny_sweep` fixture
reproduces it once per session."""

from research.model.config import TINY

SCALE = ["data.groups=6", "data.points_min=3", "data.points_max=4", "data.batch_groups=6",
         "data.val_fraction=0.2", "data.test_fraction=0.2", "scene.image_scale=0.125", *TINY,
         "train.epochs=1", "train.batch_size=4", "eval.trials=1", "eval.workers=1", "eval.gif_trials=0",
         "eval.batch=3", "control.time_limit=1.0"]
SWEEP = "name: tiny\nsweep:\n  det_mph: [model.name=det_mph]\n  det_sph: [model.name=det_sph]\n"
