"""The MPH loss of the paper (Sec. II-C, eqs. d_o, con_o, gcw, L) and the decoding of a prediction into metres.

For a label d_r (metres) and perception head h with band centre mu_h, half-width sigma_h, decay alpha_h and
output gain g_h (1/mu_h by default):

    d_o,h  = clip(d_r * g_h, -3, 3)                       target output of head h (3 numbers)
    con_o  = one-hot of the head whose [mu-sigma, mu+sigma) holds |d_r|   (beyond the last band: the last head)
    gcw_h  = min(exp(alpha_h^2/2) * exp(-(alpha_h (|d_r| - mu_h) / sigma_h)^2 / 2), 1)
    L      = mean_i [ CE(con_o, softmax(logits)) + k * sum_h gcw_h * L1(d_o,h, d_hat_o,h) ]

L1 is the MEAN absolute error over the 3 components (PyTorch's `L1Loss` default reduction).
A single-head network (DET-SPH, ResNet18+MLP) is one head with gain `single_head_gain`, mu = 0 and
sigma = inf: its band holds every distance, its gcw is 1 everywhere and its CE term is 0, so L = k * L1.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from research.model.config import ModelConfig


@dataclass(frozen=True)
class HeadSpec:
    """Per perception head: gain (1/m), mu, sigma (m), alpha; and the target clip (units of the output)."""

    gain: tuple[float, ...]
    mu: tuple[float, ...]
    sigma: tuple[float, ...]
    alpha: tuple[float, ...]
    clip: float

    @property
    def n(self) -> int:
        return len(self.gain)


def head_spec(cfg: ModelConfig) -> HeadSpec:
    """The heads of the network that `cfg` builds (Table I for DET-MPH; one all-range head otherwise)."""
    if cfg.name == "det_mph":
        gain = [1.0 / m for m in cfg.head_mu] if cfg.head_gain == "inverse_mu" else [cfg.single_head_gain] * len(cfg.head_mu)
        return HeadSpec(tuple(gain), tuple(cfg.head_mu), tuple(cfg.head_sigma), tuple(cfg.head_alpha), cfg.output_clip)
    return HeadSpec((cfg.single_head_gain,), (0.0,), (float("inf"),), (1.0,), cfg.output_clip)


def _arrays(spec: HeadSpec) -> tuple[jax.Array, ...]:
    return tuple(jnp.asarray(np.asarray(v, np.float32)) for v in (spec.gain, spec.mu, spec.sigma, spec.alpha))


def gcw(distance: jax.Array, spec: HeadSpec) -> jax.Array:
    """Gaussian Clipped Weight of each head at |d_r| = `distance` (B,) m -> (B, n_h), in (0, 1]."""
    _, mu, sigma, alpha = _arrays(spec)
    z = alpha * (distance[:, None] - mu) / sigma
    return jnp.exp(jnp.minimum(0.5 * alpha**2 - 0.5 * z**2, 0.0))  # = min(e^(a^2/2) e^(-z^2/2), 1)


def band(distance: jax.Array, spec: HeadSpec) -> jax.Array:
    """Index of the head whose [mu - sigma, mu + sigma) holds `distance` (B,) m; past the last band: the last."""
    _, mu, sigma, _ = _arrays(spec)
    above_lower_edge = jnp.sum(distance[:, None] >= mu - sigma, axis=1)
    return jnp.clip(above_lower_edge - 1, 0, spec.n - 1)


def targets(label: jax.Array, spec: HeadSpec) -> jax.Array:
    """d_o: each head's target output for labels (B, 3) m -> (B, n_h, 3)."""
    gain = _arrays(spec)[0]
    return jnp.clip(label[:, None, :] * gain[None, :, None], -spec.clip, spec.clip)


def loss_terms(out: dict[str, jax.Array], label: jax.Array, spec: HeadSpec) -> dict[str, jax.Array]:
    """Per sample (B,): 'ce' (confidence cross-entropy) and 'dist' (sum_h gcw_h * L1_h, before k)."""
    label = label.astype(jnp.float32)
    distance = jnp.linalg.norm(label, axis=-1)
    log_p = jax.nn.log_softmax(out["logits"].astype(jnp.float32), axis=-1)
    ce = -jnp.take_along_axis(log_p, band(distance, spec)[:, None], axis=1)[:, 0]
    l1 = jnp.mean(jnp.abs(targets(label, spec) - out["offset"].astype(jnp.float32)), axis=-1)
    return {"ce": ce, "dist": jnp.sum(gcw(distance, spec) * l1, axis=-1)}


def mph_loss(out: dict[str, jax.Array], label: jax.Array, spec: HeadSpec, k: float,
             weight: jax.Array | None = None) -> tuple[jax.Array, dict[str, jax.Array]]:
    """L (the batch mean, or the `weight`-weighted mean, e.g. 0 for padding) and the per-sample terms."""
    terms = loss_terms(out, label, spec)
    per_sample = terms["ce"] + k * terms["dist"]
    if weight is None:
        return jnp.mean(per_sample), terms
    return jnp.sum(weight * per_sample) / jnp.maximum(jnp.sum(weight), 1.0), terms


def decode_heads(out: dict[str, jax.Array], spec: HeadSpec) -> jax.Array:
    """Every head's offset in metres (B, n_h, 3): output / gain (= output * mu for gain 1/mu)."""
    return out["offset"].astype(jnp.float32) / _arrays(spec)[0][None, :, None]


def decode(out: dict[str, jax.Array], spec: HeadSpec) -> jax.Array:
    """Deployment decoding: the most confident head's offset in metres (B, 3)."""
    best = jnp.argmax(out["logits"], axis=-1)
    return jnp.take_along_axis(decode_heads(out, spec), best[:, None, None], axis=1)[:, 0]
