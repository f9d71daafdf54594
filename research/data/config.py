"""Data config: how many measurement groups, how the data points are spread, splits, renderer."""

from __future__ import annotations

from dataclasses import dataclass, field

from research._validate import require
from research.data.schema import SPLITS

# How the batched IK computes its residual's Jacobian (`data.ik_jacobian`, research.data.batched_ik): here, not
# there, so that checking a config does not import JAX.
JACOBIANS = ("autodiff", "analytic")
# Entries that change how fast a dataset is made, not the arrays it holds: the datasets' keys leave them out
# (research.pipeline), and an unfinished file may be resumed with them changed (research.data.dataset).
SPEED_ONLY = ("render_batch", "workers", "image_compression")
ALL_SPLITS = tuple(SPLITS)  # a file's splits, in order


@dataclass
class OnlineConfig:
    """Online training (`train.source: online`): fresh measurement groups from the device executor, held in
    a ring buffer on the device and drawn from by the train step (research/data/online.py)."""

    # Groups per generated batch of the stream (0: data.batch_groups, the file's). A batch costs the device
    # executor about a second however few groups it holds, so the stream wants more groups per batch than the
    # file; it changes which groups share the buffer, not what a group is (the file's key is untouched).
    batch_groups: int = 0
    buffer_groups: int = 256  # groups held on the device at once (a whole number of the stream's batch_groups)
    reuse: float = 4.0  # mean number of times each sample is drawn before it leaves the buffer
    epoch_groups: int = 1024  # fresh groups per epoch (a whole number of the stream's batch_groups)

    def __post_init__(self) -> None:
        require(self.batch_groups >= 0, "train.online.batch_groups",
                f"must be >= 0 (0: data.batch_groups), got {self.batch_groups}")
        require(self.buffer_groups >= 1, "train.online.buffer_groups", f"must be >= 1, got {self.buffer_groups}")
        require(self.reuse > 0 and self.reuse < float("inf"), "train.online.reuse",
                f"must be a finite number > 0, got {self.reuse}")
        require(self.epoch_groups >= 1, "train.online.epoch_groups", f"must be >= 1, got {self.epoch_groups}")


def stream_batch_groups(data: "DataConfig", online: OnlineConfig) -> int:
    """Groups per generated batch of the online stream: `train.online.batch_groups`, or the file's where that is 0."""
    return online.batch_groups or data.batch_groups


@dataclass
class DataConfig:
    """Measurement-group collection (paper Sec. II-D). Distances in metres."""

    groups: int = 120  # measurement groups in the dataset (over all screw sizes)
    points_min: int = 15  # data points per group, inclusive range
    points_max: int = 25
    # Distance distribution: equal shares of these bands (Table I head bands), plus `beyond_fraction`
    # uniformly in [last edge, max_distance].
    band_edges: list[float] = field(default_factory=lambda: [0.0, 0.016, 0.032, 0.064, 0.128])
    beyond_fraction: float = 0.04
    max_distance: float = 0.15
    # False: points on the upper hemisphere around the slot centre (tip above the head's top). True: also
    # below that plane, beside the head down to `beside_head_clearance` above the plate, where a closed loop
    # whose tool touches the screw ends up; candidates whose bit or blade would be inside the screw or the
    # fixture are rejected (a contact check on the group's world).
    beside_head: bool = False
    beside_head_clearance: float = 0.0005  # m, tip above the plate at the lowest
    # A DAgger-like round: this share of the data points takes its candidate offsets from where a closed loop
    # went (`visited`: an evaluation's eval/trajectories.csv, the true tip-to-slot offsets of its estimates, of
    # the group's screw size, within max_distance), the others from the bands; the tool clearance check is on.
    visited: str = ""
    visited_fraction: float = 0.0
    alignment_noise: float = 0.0002  # benchmark tip-to-slot error left by "teleoperation", m (1 sigma)
    val_fraction: float = 0.1
    test_fraction: float = 0.1
    # The splits whose groups the file holds. A file for online training (train.source: online, whose training
    # groups come from the stream) needs only val and test: the same groups, the same arrays, a fifth of the work.
    splits: list[str] = field(default_factory=lambda: list(ALL_SPLITS))
    renderer: str = "classic"  # 'classic' (CPU OpenGL) or 'warp' (MJX Warp batch renderer)
    # Which executor of the plan (research/data/plan.py) makes the groups: 'host', each point's view check,
    # labels and sensor noise on the CPU (MuJoCo, numpy; research/data/host.py); 'device', every per-point
    # step as jitted JAX on the accelerator (research/data/device.py; needs renderer 'warp'). The same rules
    # and draws: the datasets differ only where float32 rounding or the noise generator does.
    pipeline: str = "host"
    batch_groups: int = 64  # groups generated per batched call
    # Targets per batched IK call, in both pipelines (research.data.plan.ik_call_size): every call has this
    # size (the last of a round padded), so the IK compiles once. A candidate round of n points makes
    # ceil(n / ik_batch) calls; on a GPU, where each call has a fixed launch cost, about batch_groups x
    # points_max makes one call per round. The IK's float32 results differ in their last bits with the call's
    # size, and so do the pixels they move: it is part of the dataset.
    ik_batch: int = 48
    # The IK's Jacobian (JACOBIANS): 'analytic', the geometric one, or 'autodiff', JAX's derivative of the
    # kinematics (~3x slower); their solutions differ in the float32 rounding, so it is part of the dataset.
    ik_jacobian: str = "analytic"
    render_batch: int = 256  # worlds per Warp render call (speed only: the images do not depend on it)
    # Processes generating batches of groups with the host pipeline (speed only: the file does not depend on
    # it); the device pipeline runs in one process, on one device.
    workers: int = 1
    # HDF5 filter of the images in the file: 'lzf', 'gzip' (level 1, readable by every HDF5 tool),
    # 'bitshuffle' (Bitshuffle + LZ4 via hdf5plugin: smaller and faster than LZF) or 'none' (speed and size
    # only: the arrays read back are the same).
    image_compression: str = "lzf"
    path: str = ""  # dataset file; empty: runs/datasets/<content hash>.h5

    def __post_init__(self) -> None:
        require(self.groups >= 1, "data.groups", f"must be >= 1, got {self.groups}")
        require(1 <= self.points_min <= self.points_max, "data.points_min",
                f"need 1 <= points_min <= points_max, got {self.points_min}, {self.points_max}")
        edges = self.band_edges
        require(len(edges) >= 2 and all(a < b for a, b in zip(edges, edges[1:])) and edges[0] >= 0,
                "data.band_edges", f"must be increasing and >= 0, got {edges}")
        require(0 <= self.beyond_fraction < 1, "data.beyond_fraction", f"must be in [0, 1), got {self.beyond_fraction}")
        require(self.max_distance >= edges[-1], "data.max_distance", "must be >= the last band edge")
        require(self.alignment_noise >= 0, "data.alignment_noise", "must be >= 0")
        require(0 <= self.visited_fraction <= 1, "data.visited_fraction", f"must be in [0, 1], got {self.visited_fraction}")
        require(self.visited_fraction == 0 or self.visited, "data.visited",
                "data.visited_fraction > 0 needs the trajectories file of an evaluation (eval/trajectories.csv)")
        from research.sim.world import ISO1207  # the screw heads' heights bound the clearance

        lowest = min(head.k for head in ISO1207.values())
        require(0 <= self.beside_head_clearance < lowest, "data.beside_head_clearance",
                f"must be in [0, {lowest}) m (the lowest screw head's height), got {self.beside_head_clearance}")
        require(0 <= self.val_fraction < 1 and 0 <= self.test_fraction < 1
                and self.val_fraction + self.test_fraction < 1, "data.val_fraction",
                "val_fraction + test_fraction must be in [0, 1)")
        require(len(self.splits) >= 1 and set(self.splits) <= set(ALL_SPLITS)
                and len(set(self.splits)) == len(self.splits), "data.splits",
                f"must be some of {list(ALL_SPLITS)}, each once, got {list(self.splits)}")
        require(self.renderer in ("classic", "warp"), "data.renderer",
                f"must be 'classic' or 'warp', got {self.renderer!r}")
        require(self.pipeline in ("host", "device"), "data.pipeline",
                f"must be 'host' or 'device', got {self.pipeline!r}")
        if self.pipeline == "device":
            require(self.renderer == "warp", "data.renderer", "data.pipeline 'device' renders with Warp: set it to 'warp'")
        require(self.batch_groups >= 1, "data.batch_groups", "must be >= 1")
        require(self.ik_batch >= 1, "data.ik_batch", f"must be >= 1, got {self.ik_batch}")
        require(self.ik_jacobian in JACOBIANS, "data.ik_jacobian", f"must be one of {JACOBIANS}, got {self.ik_jacobian!r}")
        require(self.render_batch >= 1, "data.render_batch", "must be >= 1")
        require(self.workers >= 1, "data.workers", f"must be >= 1, got {self.workers}")
        from research.data.dataset import IMAGE_COMPRESSION

        require(self.image_compression in IMAGE_COMPRESSION, "data.image_compression",
                f"must be one of {sorted(IMAGE_COMPRESSION)}, got {self.image_compression!r}")
