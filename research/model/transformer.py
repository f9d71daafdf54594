"""Transformer pieces for DET: attention on `jax.nn.dot_product_attention` (cuDNN-fused on GPU),
pre-norm encoder and decoder layers, and the 2D sinusoidal position embedding.

Pre-norm (LayerNorm before each sub-layer) rather than DETR's post-norm: it trains from scratch without
warm-up tricks. Dropout follows the attention and feed-forward outputs; it is active only when the
caller passes `rngs` (training), so inference is deterministic.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import nnx


def attention_backend(setting: str, dtype: jnp.dtype, head_dim: int) -> str:
    """'xla' or 'cudnn' for `model.attention`; 'auto' picks cuDNN's fused kernel where it applies
    (GPU, 16-bit compute, head size a multiple of 8 up to 128)."""
    if setting != "auto":
        return setting
    fits = jax.default_backend() == "gpu" and jnp.dtype(dtype).itemsize == 2 and head_dim % 8 == 0 and head_dim <= 128
    return "cudnn" if fits else "xla"


def sinusoidal_2d(h: int, w: int, d_model: int) -> np.ndarray:
    """(h*w, d_model) embedding of a row-major h x w grid: d/4 sin and d/4 cos frequencies per axis."""
    quarter = d_model // 4
    freqs = 1.0 / (10000.0 ** (np.arange(quarter) / quarter))
    ys, xs = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    parts = []
    for pos in (ys.reshape(-1), xs.reshape(-1)):
        angle = pos[:, None] * freqs[None, :]
        parts += [np.sin(angle), np.cos(angle)]
    return np.concatenate(parts, axis=1).astype(np.float32)


class Attention(nnx.Module):
    """Multi-head attention: queries from `x`, keys and values from `memory` (from `x` itself when None)."""

    def __init__(self, d_model: int, num_heads: int, backend: str, dtype: jnp.dtype, rngs: nnx.Rngs):
        self.num_heads = num_heads
        self.backend = attention_backend(backend, dtype, d_model // num_heads)
        self.may_fall_back = backend == "auto"  # 'auto' falls back to XLA where cuDNN refuses; 'cudnn' raises
        self.q = nnx.Linear(d_model, d_model, dtype=dtype, rngs=rngs)
        # No key bias: softmax over keys ignores it (zero gradient), and Adam would amplify rounding noise.
        self.k = nnx.Linear(d_model, d_model, use_bias=False, dtype=dtype, rngs=rngs)
        self.v = nnx.Linear(d_model, d_model, dtype=dtype, rngs=rngs)
        self.out = nnx.Linear(d_model, d_model, dtype=dtype, rngs=rngs)
        self.fused: nnx.Linear | None = nnx.data(None)  # set by `fuse_projections`

    def fuse_projections(self, with_queries: bool) -> None:
        """For inference, in place: one matmul for the keys and values, [W_k | W_v] (and the queries first,
        [W_q | W_k | W_v], for `with_queries`, which then only serves self-attention): the same function up to
        float rounding, in one kernel instead of two or three. Calling it again changes nothing."""
        if self.fused is not None:
            return
        parts = [self.q, self.k, self.v] if with_queries else [self.k, self.v]
        d_in = self.k.in_features
        fused = nnx.Linear(d_in, d_in * len(parts), dtype=self.k.dtype, rngs=nnx.Rngs(0))
        fused.kernel[...] = jnp.concatenate([part.kernel[...] for part in parts], axis=1)
        fused.bias[...] = jnp.concatenate([part.bias[...] if part.bias is not None else jnp.zeros(d_in)
                                           for part in parts])
        self.fused, self.k, self.v = fused, None, None
        if with_queries:
            self.q = None

    def __call__(self, x: jax.Array, memory: jax.Array | None = None) -> jax.Array:
        """(B, T, d) queries attend to (B, S, d) memory (None: to `x`, self-attention) -> (B, T, d)."""
        b, t, d = x.shape
        heads = lambda y: y.reshape(*y.shape[:2], self.num_heads, d // self.num_heads)  # noqa: E731
        if self.q is None:  # fused [W_q | W_k | W_v]
            if memory is not None:
                raise ValueError("attention with fused query projections serves self-attention only")
            q, k, v = jnp.split(self.fused(x), 3, axis=-1)
        else:
            memory = x if memory is None else memory
            q = self.q(x)
            k, v = jnp.split(self.fused(memory), 2, axis=-1) if self.k is None else (self.k(memory), self.v(memory))
        q, k, v = heads(q), heads(k), heads(v)
        try:
            y = jax.nn.dot_product_attention(q, k, v, implementation=self.backend)
        except (NotImplementedError, RuntimeError):  # cuDNN refused this shape or is absent (raised while tracing)
            if not self.may_fall_back:
                raise
            y = jax.nn.dot_product_attention(q, k, v, implementation="xla")
        return self.out(y.reshape(b, t, d))


class FeedForward(nnx.Module):
    """Linear -> GELU -> Linear."""

    def __init__(self, d_model: int, ff_dim: int, dtype: jnp.dtype, rngs: nnx.Rngs):
        self.up = nnx.Linear(d_model, ff_dim, dtype=dtype, rngs=rngs)
        self.down = nnx.Linear(ff_dim, d_model, dtype=dtype, rngs=rngs)

    def __call__(self, x: jax.Array) -> jax.Array:
        return self.down(nnx.gelu(self.up(x)))


class EncoderLayer(nnx.Module):
    """Self-attention over all tokens, then feed-forward (pre-norm residuals)."""

    def __init__(self, d_model: int, num_heads: int, ff_dim: int, dropout: float, attention: str,
                 dtype: jnp.dtype, rngs: nnx.Rngs):
        self.norm1 = nnx.LayerNorm(d_model, dtype=dtype, rngs=rngs)
        self.attn = Attention(d_model, num_heads, attention, dtype, rngs)
        self.norm2 = nnx.LayerNorm(d_model, dtype=dtype, rngs=rngs)
        self.ff = FeedForward(d_model, ff_dim, dtype, rngs)
        self.drop = nnx.Dropout(dropout)

    def __call__(self, x: jax.Array, rngs: nnx.Rngs | None) -> jax.Array:
        train = rngs is not None
        y = self.norm1(x)
        x = x + self.drop(self.attn(y), deterministic=not train, rngs=rngs)
        return x + self.drop(self.ff(self.norm2(x)), deterministic=not train, rngs=rngs)


class DecoderLayer(nnx.Module):
    """Self-attention among the queries, cross-attention to the whole memory, then feed-forward."""

    def __init__(self, d_model: int, num_heads: int, ff_dim: int, dropout: float, attention: str,
                 dtype: jnp.dtype, rngs: nnx.Rngs):
        self.norm1 = nnx.LayerNorm(d_model, dtype=dtype, rngs=rngs)
        self.self_attn = Attention(d_model, num_heads, attention, dtype, rngs)
        self.norm2 = nnx.LayerNorm(d_model, dtype=dtype, rngs=rngs)
        self.cross_attn = Attention(d_model, num_heads, attention, dtype, rngs)
        self.norm3 = nnx.LayerNorm(d_model, dtype=dtype, rngs=rngs)
        self.ff = FeedForward(d_model, ff_dim, dtype, rngs)
        self.drop = nnx.Dropout(dropout)

    def __call__(self, queries: jax.Array, memory: jax.Array, rngs: nnx.Rngs | None) -> jax.Array:
        train = rngs is not None
        y = self.norm1(queries)
        x = queries + self.drop(self.self_attn(y), deterministic=not train, rngs=rngs)
        x = x + self.drop(self.cross_attn(self.norm2(x), memory), deterministic=not train, rngs=rngs)
        return x + self.drop(self.ff(self.norm3(x)), deterministic=not train, rngs=rngs)
