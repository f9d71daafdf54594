"""Per-perception-head layers: one independent weight set per head, applied to that head's feature."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import nnx


class PerHeadLinear(nnx.Module):
    """n independent Linear layers: (B, n, d_in) -> (B, n, d_out), head h using weights h."""

    def __init__(self, n: int, d_in: int, d_out: int, dtype: jnp.dtype, rngs: nnx.Rngs):
        init = jax.nn.initializers.lecun_normal(in_axis=1, out_axis=2, batch_axis=(0,))
        self.kernel = nnx.Param(init(rngs.params(), (n, d_in, d_out), jnp.float32))
        self.bias = nnx.Param(jnp.zeros((n, d_out), jnp.float32))
        self.dtype = dtype

    def __call__(self, x: jax.Array) -> jax.Array:
        y = jnp.einsum("bnd,nde->bne", x.astype(self.dtype), self.kernel[...].astype(self.dtype))
        return y + self.bias[...].astype(self.dtype)


class PerHeadMLP(nnx.Module):
    """Per head: Linear -> ReLU -> Linear -> ReLU -> Linear (DETR's 3-layer box MLP)."""

    def __init__(self, n: int, d_in: int, hidden: int, d_out: int, dtype: jnp.dtype, rngs: nnx.Rngs):
        self.layers = nnx.List([PerHeadLinear(n, d_in, hidden, dtype, rngs),
                                PerHeadLinear(n, hidden, hidden, dtype, rngs),
                                PerHeadLinear(n, hidden, d_out, dtype, rngs)])

    def __call__(self, x: jax.Array) -> jax.Array:
        for layer in self.layers[:-1]:
            x = nnx.relu(layer(x))
        return self.layers[-1](x)
