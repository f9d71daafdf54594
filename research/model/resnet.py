"""ResNet backbone (He et al. 2016) built from `stage_sizes`: [2, 2, 2, 2] with width 64 is ResNet18.

Normalisation is GroupNorm, not BatchNorm: it has no running statistics, so a network's output depends
only on its parameters and its own input. Training and inference then behave the same (batch-1
deployment needs no frozen statistics), a checkpoint is parameters plus optimiser state, resume is
bit-exact, and a data-parallel step equals a one-device step without cross-device statistics.

The stem's 7x7 stride-2 convolution can also be computed as a 4x4 stride-1 convolution of the image
rearranged 2x2 space-to-depth (12 channels), with the same 7x7x3 kernel rearranged to match (`stem:
'space_to_depth'`, as MLPerf's ResNet does): the same function of the same parameters, up to float
summation order, with four times the input channels per tap, which suits tensor cores better than 3.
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
    """uint8 (B, H, W, 3) images -> zero-mean, unit-variance floats of `dtype`."""
    x = images.astype(jnp.float32) / 255.0
    x = (x - jnp.asarray(IMAGE_MEAN)) / jnp.asarray(IMAGE_STD)
    return x.astype(dtype)


def space_to_depth_conv(x: jax.Array, kernel: jax.Array) -> jax.Array:
    """The 7x7 stride-2 convolution with padding 3 of `x` (B, H, W, C) by `kernel` (7, 7, C, O), computed as a
    4x4 stride-1 convolution of `x` rearranged 2x2 space-to-depth: (B, ceil(H/2), ceil(W/2), O).

    Image row 2m + r is row m, sub-row r of the rearranged image; kernel tap k reads image row 2i + k - 3 for
    output row i, which is rearranged row i + j - 2, sub-row r, for k = 2j + r - 1 (j = 0..3, r = 0, 1; the tap
    k = -1 is zero). So the kernel padded by one zero tap in front (8 taps) and split into 4 x 2 is the
    rearranged kernel, and the padding is 2 rows before and 1 after (3 zero image rows after, as before).
    """
    b, h, w, c = x.shape
    x = jnp.pad(x, ((0, 0), (0, h % 2), (0, w % 2), (0, 0)))  # odd sizes: one more zero row / column
    hs, ws = x.shape[1] // 2, x.shape[2] // 2
    x = x.reshape(b, hs, 2, ws, 2, c).transpose(0, 1, 3, 2, 4, 5).reshape(b, hs, ws, 4 * c)
    k = jnp.pad(kernel, ((1, 0), (1, 0), (0, 0), (0, 0)))  # (8, 8, C, O): tap k at index k + 1 = 2j + r
    k = k.reshape(4, 2, 4, 2, c, -1).transpose(0, 2, 1, 3, 4, 5).reshape(4, 4, 4 * c, -1)
    return jax.lax.conv_general_dilated(x, k.astype(x.dtype), (1, 1), ((2, 1), (2, 1)),
                                        dimension_numbers=("NHWC", "HWIO", "NHWC"))


def _group_norm(channels: int, groups: int, dtype: jnp.dtype, rngs: nnx.Rngs) -> nnx.GroupNorm:
    """GroupNorm with the largest group count <= `groups` that divides `channels`."""
    return nnx.GroupNorm(channels, num_groups=math.gcd(channels, groups), dtype=dtype, rngs=rngs)


class BasicBlock(nnx.Module):
    """Two 3x3 convolutions with a residual connection (1x1 projection when the shape changes)."""

    def __init__(self, c_in: int, c_out: int, stride: int, groups: int, dtype: jnp.dtype, rngs: nnx.Rngs):
        conv = dict(use_bias=False, dtype=dtype, rngs=rngs)
        self.conv1 = nnx.Conv(c_in, c_out, (3, 3), strides=stride, padding=1, **conv)
        self.norm1 = _group_norm(c_out, groups, dtype, rngs)
        self.conv2 = nnx.Conv(c_out, c_out, (3, 3), padding=1, **conv)
        self.norm2 = _group_norm(c_out, groups, dtype, rngs)
        self.project = stride != 1 or c_in != c_out
        if self.project:
            self.conv_skip = nnx.Conv(c_in, c_out, (1, 1), strides=stride, **conv)
            self.norm_skip = _group_norm(c_out, groups, dtype, rngs)

    def __call__(self, x: jax.Array) -> jax.Array:
        y = nnx.relu(self.norm1(self.conv1(x)))
        y = self.norm2(self.conv2(y))
        skip = self.norm_skip(self.conv_skip(x)) if self.project else x
        return nnx.relu(y + skip)


class ResNet(nnx.Module):
    """Stem (7x7 stride-2 conv, 3x3 stride-2 max-pool) then stages of BasicBlocks.

    Stage i has width `base_width * 2**i` and halves the resolution (except stage 0), so the
    output stride is 4 * 2**(len(stage_sizes) - 1) (32 for ResNet18).
    """

    def __init__(self, stage_sizes: list[int], base_width: int, groups: int, dtype: jnp.dtype, rngs: nnx.Rngs,
                 stem: str = "conv"):
        if stem not in STEMS:
            raise ValueError(f"stem must be one of {STEMS}, got {stem!r}")
        self.dtype, self.stem_impl = dtype, stem
        self.stem = nnx.Conv(3, base_width, (7, 7), strides=2, padding=3, use_bias=False, dtype=dtype, rngs=rngs)
        self.stem_norm = _group_norm(base_width, groups, dtype, rngs)
        blocks, self.block_stage = [], []
        c_in = base_width
        for i, size in enumerate(stage_sizes):
            c_out = base_width * 2**i
            for j in range(size):
                stride = 2 if (i > 0 and j == 0) else 1
                blocks.append(BasicBlock(c_in, c_out, stride, groups, dtype, rngs))
                self.block_stage.append(i)
                c_in = c_out
        self.blocks = nnx.List(blocks)
        self.out_channels = c_in
        self.stride = 4 * 2 ** (len(stage_sizes) - 1)

    def feature_shape(self, image_shape: tuple[int, int]) -> tuple[int, int]:
        """(h, w) of the feature map for an (H, W) image."""
        h, w = image_shape
        for _ in range(int(math.log2(self.stride))):
            h, w = -(-h // 2), -(-w // 2)
        return h, w

    def __call__(self, images: jax.Array) -> jax.Array:
        """uint8 (B, H, W, 3) -> feature map (B, h, w, out_channels)."""
        with jax.named_scope("stem"):  # scopes name the ops in profiles (experiments/profile_train_step.py)
            x = normalize_images(images, self.dtype)
            x = space_to_depth_conv(x, self.stem.kernel[...]) if self.stem_impl == "space_to_depth" else self.stem(x)
            x = nnx.relu(self.stem_norm(x))
            x = nnx.max_pool(x, (3, 3), strides=(2, 2), padding=((1, 1), (1, 1)))
        for stage, block in zip(self.block_stage, self.blocks):
            with jax.named_scope(f"stage{stage}"):
                x = block(x)
        return x
