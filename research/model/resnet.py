"""ResNet backbone (He et al. 2016) built from `stage_sizes`: [2, 2, 2, 2] with width 64 is ResNet18.

Normalisation is GroupNorm, not BatchNorm: it has no running statistics, so a network's output depends
only on its parameters and its own input. Training and inference then behave the same (batch-1
deployment needs no frozen statistics), a checkpoint is parameters plus optimiser state, resume is
bit-exact, and a data-parallel step equals a one-device step without cross-device statistics.

The stem's 7x7 stride-2 convolution can also be computed as a 4x4 stride-1 convolution of the image
rearranged 2x2 space-to-depth (12 channels), with the same 7x7x3 kernel rearranged to match (`stem:
'space_to_depth'`, as MLPerf's ResNet does): the same function of the same parameters, up to float
summation order, with four times the input channels per tap, which suits tensor cores better than 3.

For inference, `fuse_resnets` runs k per-camera ResNets as one (`cameras=k`): camera c owns channel block c of
every layer, its input is the cameras' images concatenated on the channel axis, every GroupNorm has k times
the groups, and every convolution kernel is block-diagonal (zero between cameras). The same function, up to
float summation order, in fewer than half the backbone's kernel launches for two cameras, which is what
bounds a batch-1 call on a GPU. The dense block-diagonal convolutions do twice the arithmetic of the two
separate ones, yet at batch 1 take less GPU time (0.21 against 0.29 ms at 240x320 on an H200,
results/bench/gpu_profile_inference_h200.md); grouped convolutions (`feature_group_count`), tried first, took
3-4 cuDNN kernels each and more GPU time on an H100 (results/bench/gpu_profile_inference.md).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from flax import nnx

from research.model.config import STEMS

# ImageNet channel statistics, for inputs in [0, 1] (the usual ResNet input normalisation).
IMAGE_MEAN = (0.485, 0.456, 0.406)
IMAGE_STD = (0.229, 0.224, 0.225)


def normalize_images(images: jax.Array, dtype: jnp.dtype) -> jax.Array:
    """uint8 (B, H, W, 3k) images (k RGB images concatenated on channels) -> zero-mean, unit-variance floats
    of `dtype`."""
    k = images.shape[-1] // 3
    x = images.astype(jnp.float32) / 255.0
    x = (x - jnp.asarray(IMAGE_MEAN * k)) / jnp.asarray(IMAGE_STD * k)
    return x.astype(dtype)


def space_to_depth_conv(x: jax.Array, kernel: jax.Array, blocks: int = 1) -> jax.Array:
    """The 7x7 stride-2 convolution with padding 3 of `x` (B, H, W, C) by `kernel` (7, 7, C, O), computed as a
    4x4 stride-1 convolution of `x` rearranged 2x2 space-to-depth within each of `blocks` channel blocks (one
    per camera of a fused ResNet): (B, ceil(H/2), ceil(W/2), O).

    Image row 2m + r is row m, sub-row r of the rearranged image; kernel tap k reads image row 2i + k - 3 for
    output row i, which is rearranged row i + j - 2, sub-row r, for k = 2j + r - 1 (j = 0..3, r = 0, 1; the tap
    k = -1 is zero). So the kernel padded by one zero tap in front (8 taps) and split into 4 x 2 is the
    rearranged kernel, and the padding is 2 rows before and 1 after (3 zero image rows after, as before).
    """
    b, h, w, channels = x.shape
    c = channels // blocks
    x = jnp.pad(x, ((0, 0), (0, h % 2), (0, w % 2), (0, 0)))  # odd sizes: one more zero row / column
    hs, ws = x.shape[1] // 2, x.shape[2] // 2
    x = x.reshape(b, hs, 2, ws, 2, blocks, c).transpose(0, 1, 3, 5, 2, 4, 6).reshape(b, hs, ws, 4 * channels)
    k = jnp.pad(kernel, ((1, 0), (1, 0), (0, 0), (0, 0)))  # (8, 8, C, O): tap k at index k + 1 = 2j + r
    k = k.reshape(4, 2, 4, 2, blocks, c, -1).transpose(0, 2, 4, 1, 3, 5, 6).reshape(4, 4, 4 * channels, -1)
    return jax.lax.conv_general_dilated(x, k.astype(x.dtype), (1, 1), ((2, 1), (2, 1)),
                                        dimension_numbers=("NHWC", "HWIO", "NHWC"))


def _group_norm(channels: int, groups: int, dtype: jnp.dtype, rngs: nnx.Rngs, cameras: int = 1) -> nnx.GroupNorm:
    """GroupNorm over `cameras` blocks of `channels`, each with the largest group count <= `groups` that
    divides `channels`."""
    return nnx.GroupNorm(cameras * channels, num_groups=cameras * math.gcd(channels, groups), dtype=dtype, rngs=rngs)


class BasicBlock(nnx.Module):
    """Two 3x3 convolutions with a residual connection (1x1 projection when the shape changes)."""

    def __init__(self, c_in: int, c_out: int, stride: int, groups: int, dtype: jnp.dtype, rngs: nnx.Rngs,
                 cameras: int = 1):
        conv = dict(use_bias=False, dtype=dtype, rngs=rngs)
        norm = dict(groups=groups, dtype=dtype, rngs=rngs, cameras=cameras)
        k = cameras
        self.conv1 = nnx.Conv(k * c_in, k * c_out, (3, 3), strides=stride, padding=1, **conv)
        self.norm1 = _group_norm(c_out, **norm)
        self.conv2 = nnx.Conv(k * c_out, k * c_out, (3, 3), padding=1, **conv)
        self.norm2 = _group_norm(c_out, **norm)
        self.project = stride != 1 or c_in != c_out
        if self.project:
            self.conv_skip = nnx.Conv(k * c_in, k * c_out, (1, 1), strides=stride, **conv)
            self.norm_skip = _group_norm(c_out, **norm)

    def __call__(self, x: jax.Array) -> jax.Array:
        y = nnx.relu(self.norm1(self.conv1(x)))
        y = self.norm2(self.conv2(y))
        skip = self.norm_skip(self.conv_skip(x)) if self.project else x
        return nnx.relu(y + skip)


class ResNet(nnx.Module):
    """Stem (7x7 stride-2 conv, 3x3 stride-2 max-pool) then stages of BasicBlocks.

    Stage i has width `base_width * 2**i` and halves the resolution (except stage 0), so the
    output stride is 4 * 2**(len(stage_sizes) - 1) (32 for ResNet18). `cameras` k > 1 gives k * 3 input and
    k * `out_channels` output channels, and is what `fuse_resnets` builds (module docstring).
    """

    def __init__(self, stage_sizes: list[int], base_width: int, groups: int, dtype: jnp.dtype, rngs: nnx.Rngs,
                 stem: str = "conv", cameras: int = 1):
        if stem not in STEMS:
            raise ValueError(f"stem must be one of {STEMS}, got {stem!r}")
        self.dtype, self.stem_impl, self.cameras = dtype, stem, cameras
        self.config = dict(stage_sizes=list(stage_sizes), base_width=base_width, groups=groups, dtype=dtype,
                           stem=stem)
        self.stem = nnx.Conv(3 * cameras, base_width * cameras, (7, 7), strides=2, padding=3, use_bias=False,
                             dtype=dtype, rngs=rngs)
        self.stem_norm = _group_norm(base_width, groups, dtype, rngs, cameras)
        blocks, self.block_stage = [], []
        c_in = base_width
        for i, size in enumerate(stage_sizes):
            c_out = base_width * 2**i
            for j in range(size):
                stride = 2 if (i > 0 and j == 0) else 1
                blocks.append(BasicBlock(c_in, c_out, stride, groups, dtype, rngs, cameras))
                self.block_stage.append(i)
                c_in = c_out
        self.blocks = nnx.List(blocks)
        self.out_channels = c_in  # per camera
        self.stride = 4 * 2 ** (len(stage_sizes) - 1)

    def feature_shape(self, image_shape: tuple[int, int]) -> tuple[int, int]:
        """(h, w) of the feature map for an (H, W) image."""
        h, w = image_shape
        for _ in range(int(math.log2(self.stride))):
            h, w = -(-h // 2), -(-w // 2)
        return h, w

    def __call__(self, images: jax.Array) -> jax.Array:
        """uint8 (B, H, W, 3 * cameras) -> feature map (B, h, w, cameras * out_channels)."""
        with jax.named_scope("stem"):  # scopes name the ops in profiles (experiments/benchmarks/)
            x = normalize_images(images, self.dtype)
            if self.stem_impl == "space_to_depth":
                x = space_to_depth_conv(x, self.stem.kernel[...], self.cameras)
            else:
                x = self.stem(x)
            x = nnx.relu(self.stem_norm(x))
            x = nnx.max_pool(x, (3, 3), strides=(2, 2), padding=((1, 1), (1, 1)))
        for stage, block in zip(self.block_stage, self.blocks):
            with jax.named_scope(f"stage{stage}"):
                x = block(x)
        return x


def fuse_resnets(resnets: list[ResNet]) -> ResNet:
    """One ResNet with `cameras=len(resnets)` that computes all of them at once: input channel block c (RGB)
    goes through `resnets[c]`, whose output is channel block c. Convolution kernels are the per-camera ones on
    the diagonal of zero blocks, stored in the compute dtype (which the convolution casts them to anyway);
    GroupNorm scales and biases are concatenated. The same ResNet may appear more than once (a shared
    backbone). The result is a new module; the inputs are unchanged."""
    config = resnets[0].config
    if any(r.config != config or r.cameras != 1 for r in resnets):
        raise ValueError("fuse_resnets needs single-camera ResNets of one configuration")
    graphdef, _ = nnx.split(nnx.eval_shape(lambda: ResNet(**config, rngs=nnx.Rngs(0), cameras=len(resnets))))
    states = [nnx.state(r, nnx.Param) for r in resnets]
    return nnx.merge(graphdef, jax.tree.map(lambda *leaves: _fuse_leaves(leaves, config["dtype"]), *states))


def _fuse_leaves(leaves: tuple[jax.Array, ...], dtype: jnp.dtype) -> jax.Array:
    """Per-camera parameters -> the fused one: (kh, kw, I, O) kernels block-diagonal in (k*I, k*O) and `dtype`,
    (C,) vectors concatenated."""
    if leaves[0].ndim == 1:
        return jnp.concatenate(leaves)
    kh, kw, ci, co = leaves[0].shape
    fused = jnp.zeros((kh, kw, len(leaves) * ci, len(leaves) * co), dtype)
    for i, kernel in enumerate(leaves):
        fused = fused.at[:, :, i * ci:(i + 1) * ci, i * co:(i + 1) * co].set(kernel.astype(dtype))
    return fused
