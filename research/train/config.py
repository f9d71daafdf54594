"""Train config: optimiser, schedule, epochs, batch, checkpoints (paper: AdamW, lr 1e-5, 125 epochs)."""

from __future__ import annotations

from dataclasses import dataclass, field

from research._validate import require
from research.data.config import OnlineConfig

SOURCES = ("file", "online")
LR_SCALINGS = {"none": 0.0, "sqrt": 0.5, "linear": 1.0}  # exponent of batch_size / lr_base_batch


@dataclass
class TrainConfig:
    """One canonical trainer's knobs."""

    epochs: int = 125
    batch_size: int = 32
    lr: float = 1e-5  # peak learning rate at batch `lr_base_batch` (see `lr_scaling`)
    # How the peak learning rate follows train.batch_size: 'none' (lr as given), 'sqrt' (lr x sqrt(batch /
    # lr_base_batch), the square-root rule for Adam) or 'linear' (lr x batch / lr_base_batch).
    lr_scaling: str = "none"
    lr_base_batch: int = 32
    weight_decay: float = 1e-4
    warmup_steps: int = 0
    schedule: str = "constant"  # 'constant' (paper) or 'cosine'
    grad_clip: float = 1.0  # global-norm clip; 0 disables
    loss_k: float = 1.0  # weight k of the distance loss against the confidence loss
    # Loss weight of the benchmark samples (the tool on the slot, label exactly 0: one per group, ~5% of the
    # samples, more than the data points within 2 mm of the slot): 1 as generated, 0 trains without them.
    # Validation and the metrics count every sample alike.
    benchmark_weight: float = 1.0
    augment: bool = True  # small photometric augmentation of training images
    shift_pixels: int = 0  # random translation of each training image by up to this many pixels per axis
    # Each train step's batch as this many micro-batches, their gradients summed before the one update (the same
    # step as the whole batch's but for the dropout masks and float summation order): the activations of one
    # micro-batch at a time, for inputs whose whole batch does not fit the device (640x480 at batch 256).
    micro_batches: int = 1
    eval_every: int = 1  # epochs between validation passes
    checkpoint_every: int = 1  # epochs between checkpoints (and after the last); a resume repeats the epochs since
    prefetch: int = 2  # batches prepared ahead of the device
    distributed: bool = False  # call jax.distributed.initialize() (multi-host) before training
    # Where training samples come from: 'file' (the dataset file's train split) or 'online' (fresh groups from
    # the device executor, `online`; validation and test still come from the dataset file).
    source: str = "file"
    online: OnlineConfig = field(default_factory=OnlineConfig)

    def __post_init__(self) -> None:
        require(self.epochs >= 1, "train.epochs", f"must be >= 1, got {self.epochs}")
        require(self.batch_size >= 1, "train.batch_size", f"must be >= 1, got {self.batch_size}")
        require(0 < self.lr < 1, "train.lr", f"must be in (0, 1), got {self.lr}")
        require(self.lr_scaling in LR_SCALINGS, "train.lr_scaling",
                f"must be one of {LR_SCALINGS}, got {self.lr_scaling!r}")
        require(self.lr_base_batch >= 1, "train.lr_base_batch", f"must be >= 1, got {self.lr_base_batch}")
        require(0 < self.peak_lr < 1, "train.lr", f"scaled to batch {self.batch_size} ({self.lr_scaling}) gives "
                f"{self.peak_lr:g}, outside (0, 1)")
        require(self.weight_decay >= 0, "train.weight_decay", "must be >= 0")
        require(self.warmup_steps >= 0, "train.warmup_steps", "must be >= 0")
        require(self.schedule in ("constant", "cosine"), "train.schedule",
                f"must be 'constant' or 'cosine', got {self.schedule!r}")
        require(self.grad_clip >= 0, "train.grad_clip", "must be >= 0")
        require(self.loss_k > 0, "train.loss_k", f"must be > 0, got {self.loss_k}")
        require(0 <= self.benchmark_weight < float("inf"), "train.benchmark_weight",
                f"must be a finite number >= 0, got {self.benchmark_weight}")
        require(self.shift_pixels >= 0, "train.shift_pixels", f"must be >= 0, got {self.shift_pixels}")
        require(self.micro_batches >= 1 and self.batch_size % self.micro_batches == 0, "train.micro_batches",
                f"must be >= 1 and divide train.batch_size ({self.batch_size}), got {self.micro_batches}")
        require(self.eval_every >= 1, "train.eval_every", "must be >= 1")
        require(self.checkpoint_every >= 1, "train.checkpoint_every", "must be >= 1")
        require(self.prefetch >= 0, "train.prefetch", "must be >= 0")
        require(self.source in SOURCES, "train.source", f"must be one of {SOURCES}, got {self.source!r}")
        require(self.source == "file" or not self.distributed, "train.source",
                "online training runs in one process: set train.distributed=false or train.source=file")

    @property
    def peak_lr(self) -> float:
        """The learning rate after warm-up: `lr` x (batch_size / lr_base_batch) ** {none: 0, sqrt: 0.5, linear: 1}."""
        return self.lr * (self.batch_size / self.lr_base_batch) ** LR_SCALINGS[self.lr_scaling]
