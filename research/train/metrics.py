"""Training metrics: per-batch sums on the device (cheap to add up asynchronously), summarised per epoch.

Keys of a summary (prefixed 'train/' or 'val/' in metrics.jsonl):
    loss        mean L (confidence CE + k * distance loss)
    dist_loss   mean distance loss sum_h gcw_h * L1_h (before k)
    conf_loss   mean confidence cross-entropy
    conf_acc    fraction of samples whose most confident head is the head of their band
    err_mm      mean |decoded - label| in mm
    err_mm_head{h}  the same over samples whose |label| lies in head h's band (h = 1..n_h)
    err_mm_close    the same over samples with |label| < 16 mm (paper Fig. 6b)
    err_mm_near     the same over samples with 0 < |label| < 2 mm (the last millimetres; benchmarks excluded)
    zero_err_mm_close  the error of always predicting zero over those samples (mean |label| in mm): the
                    level err_mm_close must fall below for the network to have learnt the close range
    samples     number of samples
A mean over no samples is NaN.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from research.loss import HeadSpec, band, decode

CLOSE_RANGE_M = 0.016
NEAR_RANGE_M = 0.002


def batch_sums(out: dict[str, jax.Array], terms: dict[str, jax.Array], label: jax.Array, weight: jax.Array,
               spec: HeadSpec, k: float) -> dict[str, jax.Array]:
    """Weighted sums of one batch (weight 0 marks padding)."""
    distance = jnp.linalg.norm(label, axis=-1)
    truth = band(distance, spec)
    err_mm = 1000.0 * jnp.linalg.norm(decode(out, spec) - label, axis=-1)
    in_band = jax.nn.one_hot(truth, spec.n) * weight[:, None]
    close = (distance < CLOSE_RANGE_M) * weight
    near = ((distance > 0) & (distance < NEAR_RANGE_M)) * weight
    return {
        "samples": jnp.sum(weight),
        "loss": jnp.sum(weight * (terms["ce"] + k * terms["dist"])),
        "dist_loss": jnp.sum(weight * terms["dist"]),
        "conf_loss": jnp.sum(weight * terms["ce"]),
        "conf_acc": jnp.sum(weight * (jnp.argmax(out["logits"], axis=-1) == truth)),
        "err_mm": jnp.sum(weight * err_mm),
        "band_err_mm": jnp.sum(in_band * err_mm[:, None], axis=0),
        "band_samples": jnp.sum(in_band, axis=0),
        "close_err_mm": jnp.sum(close * err_mm),
        "close_samples": jnp.sum(close),
        "close_zero_err_mm": jnp.sum(close * 1000.0 * distance),
        "near_err_mm": jnp.sum(near * err_mm),
        "near_samples": jnp.sum(near),
    }


def add(total: dict | None, sums: dict) -> dict:
    """Running total of batch sums (None to start)."""
    return sums if total is None else jax.tree.map(jnp.add, total, sums)


def _mean(total: float, count: float) -> float:
    return float(total / count) if count > 0 else float("nan")


def summarise(total: dict | None, prefix: str) -> dict[str, float]:
    """Epoch means from running sums, keyed '<prefix>/<name>'."""
    if total is None:
        return {}
    s = jax.tree.map(np.asarray, jax.device_get(total))
    n = float(s["samples"])
    out = {key: _mean(s[key], n) for key in ("loss", "dist_loss", "conf_loss", "conf_acc", "err_mm")}
    for h, (err, count) in enumerate(zip(s["band_err_mm"], s["band_samples"]), start=1):
        out[f"err_mm_head{h}"] = _mean(err, count)
    out["err_mm_close"] = _mean(s["close_err_mm"], s["close_samples"])
    out["err_mm_near"] = _mean(s["near_err_mm"], s["near_samples"])
    out["zero_err_mm_close"] = _mean(s["close_zero_err_mm"], s["close_samples"])
    out["samples"] = int(n)
    return {f"{prefix}/{key}": value for key, value in out.items()}
