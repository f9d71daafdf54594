"""The jitted train and eval steps, data-parallel over a 1-D device mesh ('data').

Parameters and optimiser state are replicated on every device; each batch is split along its first axis
over the mesh. Under `jax.jit` the program is written for the global batch, so XLA inserts the gradient
all-reduce and the result equals a one-device step on the same global batch (up to float summation order).
A batch is a dict of numpy arrays: head, torso uint8 (B, H, W, 3), head_angles (B, 2) rad, label (B, 3) m,
and weight (B,) (0 marks padding, so every batch has one shape and compiles once); with a fovea also
fovea_head, fovea_torso uint8 (B, S, S, 3) and fovea_centre (B, 4) (`research.data.schema.FOVEA_INPUTS`), each
window augmented as its camera's view is. The train step's loss
weighs the benchmark samples by `benchmark_weight` on top (`train.benchmark_weight`); its metrics do not.
With `micro_batches` > 1 the augmented batch is cut into that many equal micro-batches run one after the other
(`jax.lax.scan`), each loss normalised by the whole batch's weight so that their gradients sum to the whole
batch's; only one micro-batch's activations are alive at a time (`train.micro_batches`).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import nnx
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from research.data.schema import FOVEA_INPUTS, is_benchmark
from research.loss import HeadSpec, mph_loss
from research.train import metrics

BATCH_KEYS = ("head", "torso", "head_angles", "label", "weight")
IMAGE_KEYS = ("head", "torso", "fovea_head", "fovea_torso")  # the images a batch may hold, augmented in this order


def data_mesh(devices: list | None = None) -> Mesh:
    """A 1-D mesh named 'data' over `devices` (default: all devices of all processes)."""
    devices = jax.devices() if devices is None else devices
    return Mesh(np.asarray(devices), ("data",))


def augment(images: jax.Array, key: jax.Array) -> jax.Array:
    """Per-image brightness x U(0.9, 1.1) and offset U(-10, 10) grey levels: float (B, H, W, 3) in [0, 255]."""
    b = images.shape[0]
    k_gain, k_bias = jax.random.split(key)
    gain = jax.random.uniform(k_gain, (b, 1, 1, 1), minval=0.9, maxval=1.1)
    bias = jax.random.uniform(k_bias, (b, 1, 1, 1), minval=-10.0, maxval=10.0)
    return jnp.clip(images.astype(jnp.float32) * gain + bias, 0.0, 255.0)


def random_shift(images: jax.Array, key: jax.Array, pixels: int) -> jax.Array:
    """Translate each image by its own integer shift in [-pixels, pixels]^2, edges replicated: (B, H, W, C).

    The tip-to-screw displacement in the image, which the offset is read from, is unchanged by a shift;
    what the shift removes is the network's option to memorise where a scene's screw sits in the frame.
    """
    if pixels == 0:
        return images
    b, h, w, _ = images.shape
    padded = jnp.pad(images, ((0, 0), (pixels, pixels), (pixels, pixels), (0, 0)), mode="edge")
    corners = jax.random.randint(key, (b, 2), 0, 2 * pixels + 1)
    crop = lambda image, corner: jax.lax.dynamic_slice(image, (corner[0], corner[1], 0), (h, w, image.shape[-1]))
    return jax.vmap(crop)(padded, corners)


class Steps:
    """Compiled steps for one network structure (`graphdef`), head spec, optimiser and mesh."""

    def __init__(self, graphdef: nnx.GraphDef, spec: HeadSpec, tx: optax.GradientTransformation, k: float,
                 augment_images: bool, noise_key: jax.Array, mesh: Mesh, shift_pixels: int = 0,
                 benchmark_weight: float = 1.0, micro_batches: int = 1):
        self.mesh = mesh
        self.replicated = NamedSharding(mesh, PartitionSpec())
        self.split = NamedSharding(mesh, PartitionSpec("data"))
        self._graphdef, self._spec, self._tx, self._k = graphdef, spec, tx, k
        self._augment, self._noise_key, self._shift = augment_images, noise_key, shift_pixels
        self._benchmark_weight, self._micro_batches = benchmark_weight, micro_batches
        self.train = jax.jit(self._train, donate_argnums=(0, 1),
                             out_shardings=(self.replicated, self.replicated, self.replicated))
        self.eval = jax.jit(self._eval, out_shardings=self.replicated)

    def replicate(self, tree: Any) -> Any:
        """Place parameters / optimiser state on every device of the mesh."""
        return jax.device_put(tree, self.replicated)

    def shard_batch(self, batch: dict[str, np.ndarray]) -> dict[str, jax.Array]:
        """Split a global batch over the mesh; each process contributes its contiguous slice of rows."""
        size = len(batch["label"])
        if size % self.mesh.size:
            raise ValueError(f"batch size {size} must be a multiple of the device count {self.mesh.size}")
        per, pid = size // jax.process_count(), jax.process_index()
        return {key: jax.make_array_from_process_local_data(self.split, batch[key][pid * per:(pid + 1) * per])
                for key in (*BATCH_KEYS, *(k for k in FOVEA_INPUTS if k in batch))}

    def _forward(self, params: nnx.State, batch: dict, dropout_key: jax.Array | None, images: dict,
                 weight: jax.Array):
        """Loss and outputs on `batch` with its (augmented) `images` {head, torso[, fovea_head, fovea_torso]}."""
        rngs = None if dropout_key is None else nnx.Rngs(dropout=dropout_key)
        fovea = {"fovea_head": images["fovea_head"], "fovea_torso": images["fovea_torso"],
                 "fovea_centre": batch["fovea_centre"]} if "fovea_head" in images else None
        out = nnx.merge(self._graphdef, params)(images["head"], images["torso"], batch["head_angles"], fovea=fovea,
                                                rngs=rngs)
        with jax.named_scope("loss"):  # scopes name the ops in profiles (experiments/benchmarks/)
            loss, terms = mph_loss(out, batch["label"], self._spec, self._k, weight=weight)
        return loss, (out, terms)

    def _loss_weight(self, batch: dict) -> jax.Array:
        """Each sample's weight in the train step's loss: padding 0, benchmarks `benchmark_weight`, others 1."""
        if self._benchmark_weight == 1.0:
            return batch["weight"]
        return batch["weight"] * jnp.where(is_benchmark(batch["label"]), self._benchmark_weight, 1.0)

    def _train(self, params: nnx.State, opt_state: optax.OptState, batch: dict, step: jax.Array):
        key = jax.random.fold_in(self._noise_key, step)
        images = {name: batch[name] for name in IMAGE_KEYS if name in batch}
        with jax.named_scope("augment"):
            if self._augment:  # a camera's window gets its view's brightness change (the same key)
                k_head, k_torso = jax.random.split(jax.random.fold_in(key, 1))
                images = {name: augment(value, k_head if name.endswith("head") else k_torso)
                          for name, value in images.items()}
            if self._shift:  # each image its own shift (the windows' keys apart from the views')
                keys = [*jax.random.split(jax.random.fold_in(key, 2)), *jax.random.split(jax.random.fold_in(key, 3))]
                images = {name: random_shift(images[name], keys[i], self._shift)
                          for i, name in enumerate(IMAGE_KEYS) if name in images}
        if self._micro_batches == 1:
            grad_fn = jax.value_and_grad(self._forward, has_aux=True)
            (_, (out, terms)), grads = grad_fn(params, batch, jax.random.fold_in(key, 0), images,
                                               self._loss_weight(batch))
            sums = metrics.batch_sums(out, terms, batch["label"], batch["weight"], self._spec, self._k)
        else:
            grads, sums = self._micro_batch_grads(params, batch, images, jax.random.fold_in(key, 0))
        with jax.named_scope("optimizer"):
            updates, opt_state = self._tx.update(grads, opt_state, params)
            params = optax.apply_updates(params, updates)
        return params, opt_state, sums

    def _micro_batch_grads(self, params: nnx.State, batch: dict, images: dict, dropout_key: jax.Array):
        """The whole batch's loss gradient and metric sums, from `micro_batches` slices of (`batch`, its augmented
        `images`) one after the other: each slice's weighted mean loss rescaled to its share of the batch's weight."""
        m, weight = self._micro_batches, self._loss_weight(batch)
        if weight.shape[0] % m:
            raise ValueError(f"a batch of {weight.shape[0]} rows cannot be cut into {m} equal micro-batches "
                             "(train.micro_batches must divide the batch size)")
        total = jnp.maximum(jnp.sum(weight), 1.0)
        cut = lambda x: x.reshape(m, x.shape[0] // m, *x.shape[1:])  # noqa: E731
        slices = jax.tree.map(cut, ({k: batch[k] for k in batch if k not in IMAGE_KEYS}, images, weight))

        def share(p, part, part_images, part_weight, k):  # this slice's part of the batch's weighted mean loss
            loss, aux = self._forward(p, part, k, part_images, part_weight)
            return loss * jnp.maximum(jnp.sum(part_weight), 1.0) / total, aux

        def one(grads, xs):
            (part, part_images, part_weight), i = xs
            (_, (out, terms)), g = jax.value_and_grad(share, has_aux=True)(
                params, part, part_images, part_weight, jax.random.fold_in(dropout_key, i))
            sums = metrics.batch_sums(out, terms, part["label"], part["weight"], self._spec, self._k)
            return jax.tree.map(jnp.add, grads, g), sums

        zeros = jax.tree.map(jnp.zeros_like, params)
        grads, sums = jax.lax.scan(one, zeros, (slices, jnp.arange(m)))
        return grads, jax.tree.map(lambda x: jnp.sum(x, axis=0), sums)

    def _eval(self, params: nnx.State, batch: dict):
        images = {name: batch[name] for name in IMAGE_KEYS if name in batch}
        _, (out, terms) = self._forward(params, batch, None, images, batch["weight"])
        return metrics.batch_sums(out, terms, batch["label"], batch["weight"], self._spec, self._k)
