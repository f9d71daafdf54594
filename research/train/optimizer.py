"""The optimiser: gradient clipping, then AdamW (paper: lr 1e-5, constant) with optional warm-up and cosine decay."""

from __future__ import annotations

import jax
import optax

from research.train.config import TrainConfig


def learning_rate(cfg: TrainConfig, total_steps: int) -> optax.Schedule:
    """Linear warm-up from 0 over `warmup_steps`, then `cfg.peak_lr` (lr scaled with the batch, `lr_scaling`)
    constant or decaying on a cosine to 0 at `total_steps`."""
    warmup = min(cfg.warmup_steps, max(total_steps - 1, 0))
    if cfg.schedule == "cosine":
        after = optax.cosine_decay_schedule(cfg.peak_lr, max(total_steps - warmup, 1))
    else:
        after = optax.constant_schedule(cfg.peak_lr)
    if warmup == 0:
        return after
    return optax.join_schedules([optax.linear_schedule(0.0, cfg.peak_lr, warmup), after], [warmup])


def make_optimizer(cfg: TrainConfig, total_steps: int) -> optax.GradientTransformation:
    """Global-norm clipping (unless 0) + AdamW; weight decay skips biases and norm scales (1-D params)."""
    decay_mask = lambda params: jax.tree.map(lambda p: p.ndim > 1, params)  # noqa: E731
    adamw = optax.adamw(learning_rate(cfg, total_steps), weight_decay=cfg.weight_decay, mask=decay_mask)
    return optax.chain(optax.clip_by_global_norm(cfg.grad_clip), adamw) if cfg.grad_clip > 0 else adamw
