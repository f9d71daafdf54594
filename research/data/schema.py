"""The dataset file format (HDF5), fixed so that other tools can read it.

One file holds N samples (benchmarks and data points of many measurement groups):

| name            | dtype, shape          | meaning                                                      |
|-----------------|-----------------------|--------------------------------------------------------------|
| images/head     | uint8 (N, H, W, 3)    | preprocessed head-camera view                                |
| images/torso    | uint8 (N, H, W, 3)    | preprocessed torso-camera view                               |
| head_angles     | float32 (N, 2)        | yaw, pitch as the encoders read them, rad                    |
| q_arm           | float64 (N, 7)        | encoder readings of the arm joints, rad                      |
| q_arm_bench     | float64 (N, 7)        | encoder readings of that sample's group benchmark, rad       |
| label           | float32 (N, 3)        | p_ee(q_arm) - p_ee(q_arm_bench), nominal model, torso frame, m |
| true_offset     | float32 (N, 3)        | simulator truth: tool tip minus slot centre, torso frame, m  |
| group           | int32 (N,)            | measurement-group id                                         |
| screw           | int32 (N,)            | screw size, mm (4, 6, 8)                                     |
| split           | uint8 (N,)            | 0 train, 1 val, 2 test (whole groups)                        |

With a fovea (`scene.fovea.size` S > 0, file attribute `fovea_size`; `research.sim.fovea`), also:

| name            | dtype, shape          | meaning                                                      |
|-----------------|-----------------------|--------------------------------------------------------------|
| fovea/head      | uint8 (N, S, S, 3)    | the head camera's window on the fovea grid, as the camera delivers it |
| fovea/torso     | uint8 (N, S, S, 3)    | the torso camera's window                                    |
| fovea_origin    | int32 (N, 4)          | window origins (x0, y0) on the fovea grid, head then torso, px, from the readings |
| fovea_centre    | float32 (N, 4)        | the windows' centres in their frames, -1..1 (`fovea.centre_feature`), the network's input |

File attributes (`ATTRS`): the resolved config (YAML), the seed, provenance (package versions, git commit,
machine; JSON), the controller's nominal kinematic model as MJCF text and the name of its end-effector
frame (so `label` can be recomputed from `q_arm` and `q_arm_bench`), image size and preprocessing,
`groups_done` of `groups_total`, `checksum` (the CRC-32 of every array's rows, group by group in the order above,
as stored) and `complete` (true only once every group is written and the file read back to that checksum; the
file is renamed into place only then).
"""

from __future__ import annotations

import numpy as np

SCHEMA_VERSION = 2
SPLITS = {"train": 0, "val": 1, "test": 2}

# name -> (dtype, trailing shape; "image" means (H, W, 3))
DATASETS: dict[str, tuple[type, tuple | str]] = {
    "images/head": (np.uint8, "image"),
    "images/torso": (np.uint8, "image"),
    "head_angles": (np.float32, (2,)),
    "q_arm": (np.float64, (7,)),
    "q_arm_bench": (np.float64, (7,)),
    "label": (np.float32, (3,)),
    "true_offset": (np.float32, (3,)),
    "group": (np.int32, ()),
    "screw": (np.int32, ()),
    "split": (np.uint8, ()),
}

FOVEA_DATASETS: dict[str, tuple[type, tuple | str]] = {
    "fovea/head": (np.uint8, "fovea"),
    "fovea/torso": (np.uint8, "fovea"),
    "fovea_origin": (np.int32, (4,)),
    "fovea_centre": (np.float32, (4,)),
}

# The fovea's network inputs, as the train step names them, and the datasets they come from.
FOVEA_INPUTS = {"fovea_head": "fovea/head", "fovea_torso": "fovea/torso", "fovea_centre": "fovea_centre"}

ATTRS = ("schema_version", "config_yaml", "seed", "provenance_json", "nominal_mjcf", "ee_frame",
         "image_height", "image_width", "preprocessing", "groups_total", "groups_done", "checksum", "complete")


def is_benchmark(label):
    """True where a sample is its group's benchmark, the tool on the slot: its label is exactly zero
    (`p_ee(q_arm_bench) - p_ee(q_arm_bench)`; a data point's never is). `label` (..., 3), numpy or JAX."""
    return (label == 0).all(axis=-1)


def datasets(fovea_size: int = 0) -> dict[str, tuple[type, tuple | str]]:
    """The arrays of a file: `DATASETS`, and `FOVEA_DATASETS` with a fovea of `fovea_size` > 0 pixels."""
    return {**DATASETS, **(FOVEA_DATASETS if fovea_size else {})}


def is_image(name: str) -> bool:
    """Whether dataset `name` holds images (compressed, chunked one sample at a time)."""
    return name.startswith(("images/", "fovea/"))


def trailing_shape(name: str, height: int, width: int, fovea_size: int = 0) -> tuple[int, ...]:
    """The per-sample shape of dataset `name` for views of height x width and fovea windows of `fovea_size`."""
    shape = {**DATASETS, **FOVEA_DATASETS}[name][1]
    if shape == "fovea":
        return (fovea_size, fovea_size, 3)
    return (height, width, 3) if shape == "image" else tuple(shape)
