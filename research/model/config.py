"""Model config: which network (by registry name) and every size, plus the perception heads (Table I)."""

from __future__ import annotations

from dataclasses import dataclass, field

from research._validate import require

MODEL_NAMES = ("det_mph", "det_sph", "resnet_mlp")
STEMS = ("conv", "space_to_depth")  # ResNet stem implementations (research.model.resnet.space_to_depth_conv)

# Dotted overrides for a tiny network that keeps tests and CPU smoke runs to seconds (e.g. 32x24 images).
TINY = ["model.stage_sizes=[1,1]", "model.base_width=8", "model.norm_groups=4", "model.d_model=32",
        "model.num_heads=2", "model.enc_layers=1", "model.dec_layers=1", "model.ff_dim=64", "model.mlp_hidden=32",
        "model.dropout=0.0"]


@dataclass
class ModelConfig:
    """Network sizes and perception-head bands. Distances in metres."""

    name: str = "det_mph"  # one of MODEL_NAMES
    # ResNet backbone: blocks per stage and base width (ResNet18 = [2, 2, 2, 2], 64).
    stage_sizes: list[int] = field(default_factory=lambda: [2, 2, 2, 2])
    base_width: int = 64
    share_backbone: bool = False  # one ResNet for both cameras instead of one per camera
    d_model: int = 256
    num_heads: int = 8  # attention heads
    enc_layers: int = 4
    dec_layers: int = 4
    ff_dim: int = 1024
    dropout: float = 0.1
    mlp_hidden: int = 256  # width of the per-head output MLP and of the ResNet18+MLP baseline
    # Perception heads (Table I): band centre mu, half-width sigma, GCW decay alpha, one entry per head.
    head_mu: list[float] = field(default_factory=lambda: [0.008, 0.024, 0.048, 0.096])
    head_sigma: list[float] = field(default_factory=lambda: [0.008, 0.008, 0.016, 0.032])
    head_alpha: list[float] = field(default_factory=lambda: [1.6, 1.0, 1.0, 1.0])
    head_gain: str = "inverse_mu"  # 'inverse_mu' (paper: gain 1/mu per head) or 'shared' (one gain for all)
    single_head_gain: float = 20.0  # output gain of DET-SPH / ResNet18+MLP, and the 'shared' gain, 1/m
    output_clip: float = 3.0  # targets clipped to +- this (paper: 3)
    # How the stem's 7x7 stride-2 convolution is computed: 'conv', or 'space_to_depth' (the same function of
    # the same kernel as a 4x4 convolution of the 2x2-rearranged image; float rounding differs, so it is hashed).
    stem: str = "conv"
    norm_groups: int = 32  # GroupNorm groups in the ResNet (capped to a divisor of each layer's width)
    pretrained_backbone: str = ""  # optional local .npz of ResNet weights; empty: train from scratch
    compute_dtype: str = "float32"  # 'float32' or 'bfloat16' (parameters stay float32)
    attention: str = "auto"  # 'auto' (cuDNN fused attention on GPU in bfloat16, else XLA), 'xla' or 'cudnn'

    def __post_init__(self) -> None:
        require(self.name in MODEL_NAMES, "model.name", f"must be one of {MODEL_NAMES}, got {self.name!r}")
        require(len(self.stage_sizes) >= 1 and all(s >= 1 for s in self.stage_sizes), "model.stage_sizes",
                f"must be a non-empty list of positive ints, got {self.stage_sizes}")
        for key in ("base_width", "d_model", "num_heads", "ff_dim", "mlp_hidden", "norm_groups"):
            require(getattr(self, key) >= 1, f"model.{key}", f"must be >= 1, got {getattr(self, key)}")
        require(self.d_model % self.num_heads == 0, "model.num_heads", "must divide model.d_model")
        require(self.d_model % 4 == 0, "model.d_model", f"must be a multiple of 4 (2D sinusoidal embedding), got {self.d_model}")
        require(self.enc_layers >= 0 and self.dec_layers >= 1, "model.dec_layers", "need enc_layers >= 0, dec_layers >= 1")
        require(0 <= self.dropout < 1, "model.dropout", f"must be in [0, 1), got {self.dropout}")
        n = len(self.head_mu)
        require(n >= 1 and len(self.head_sigma) == n and len(self.head_alpha) == n, "model.head_mu",
                "head_mu, head_sigma and head_alpha must have the same non-zero length")
        require(all(m > 0 for m in self.head_mu) and all(s > 0 for s in self.head_sigma)
                and all(a > 0 for a in self.head_alpha), "model.head_mu", "mu, sigma and alpha must be > 0")
        require(self.head_gain in ("inverse_mu", "shared"), "model.head_gain",
                f"must be 'inverse_mu' or 'shared', got {self.head_gain!r}")
        require(self.single_head_gain > 0, "model.single_head_gain", "must be > 0")
        require(self.output_clip > 0, "model.output_clip", "must be > 0")
        require(self.compute_dtype in ("float32", "bfloat16"), "model.compute_dtype",
                f"must be 'float32' or 'bfloat16', got {self.compute_dtype!r}")
        require(self.stem in STEMS, "model.stem", f"must be one of {STEMS}, got {self.stem!r}")
        require(self.attention in ("auto", "xla", "cudnn"), "model.attention",
                f"must be 'auto', 'xla' or 'cudnn', got {self.attention!r}")
