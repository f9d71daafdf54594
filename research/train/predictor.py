"""Load a trained network from its run directory and call it like an estimator (metres).

    p = Predictor.load(run_dir)                 # best checkpoint; which="latest" for the last epoch
    p(head, torso, head_angles) -> (B, 3) m     # the most confident head's offset, tool minus target
    p.predict_full(head, torso, head_angles)    # every head's offset (m), confidences, chosen head

A Predictor pickles as its run directory (a worker process loads it again), and its forward pass is
jitted once per batch size, so batch-1 calls in a control loop are fast after the first. On a GPU the
network is first fused for inference (`jit_forward(fuse=True)`), which a batch-1 call is faster with; on a
CPU it runs as trained.
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib

import jax
import numpy as np
from flax import nnx

from research.config import Config, load_config
from research.loss import decode, decode_heads, head_spec
from research.model import registry
from research.train.checkpoints import restore_params


def jit_forward(graphdef: nnx.GraphDef, params: nnx.State, spec, fuse: bool = False):
    """The network's jitted forward pass with `params` bound: (head, torso, head_angles) -> dict of offset
    (B, 3) m, offset_heads (B, n_h, 3) m, confidence (B, n_h) and head (B,), on the device.

    `fuse` calls the network's `fuse_for_inference` first (both cameras through one backbone, and for DET one
    matmul for each attention's projections; the parameters are concatenated here, once): the same function
    up to float rounding, in fewer kernels.

    The parameters go in as a flat tuple of arrays, not as the nnx State: jax flattens a State in Python at
    every call, a tuple in C++ (for DET-MPH's 295 arrays 0.32 against 0.06 ms a call on the 2-core CPU,
    `experiments/benchmarks/bench_dispatch.py` -> results/bench/cpu_dispatch.md; a batch-1 call takes ~3 ms on an
    H100)."""
    if fuse:
        net = nnx.merge(graphdef, params)
        net.fuse_for_inference()
        graphdef, params = nnx.split(net)
    leaves, treedef = jax.tree_util.tree_flatten(params)

    def forward(leaves, head, torso, head_angles, fovea=None):
        out = nnx.merge(graphdef, jax.tree_util.tree_unflatten(treedef, leaves))(head, torso, head_angles, fovea=fovea)
        return {"offset": decode(out, spec), "offset_heads": decode_heads(out, spec),
                "confidence": jax.nn.softmax(out["logits"], axis=-1), "head": jax.numpy.argmax(out["logits"], -1)}

    # A partial, not a lambda: `.func` is the jitted function and `.args` the parameters, for profiling
    # (experiments/benchmarks/profile_inference.py lowers it to read the compiled HLO).
    return functools.partial(jax.jit(forward), tuple(leaves))


def network_shapes(config: Config) -> tuple[nnx.GraphDef, nnx.State]:
    """The graph of `config`'s network and its parameters' shapes and dtypes (no weights): the target that a
    checkpoint's parameters are restored into. The parameters do not depend on the image size."""
    model_cfg = dataclasses.replace(config.model, pretrained_backbone="")  # weights come from the checkpoint
    fovea = config.scene.fovea.size > 0
    return nnx.split(nnx.eval_shape(lambda: registry.build(model_cfg, (64, 64), registry.init_rngs(0), fovea=fovea)))


class Predictor:
    """A trained network, its heads and its jitted forward pass."""

    def __init__(self, run_dir: pathlib.Path, which: str, graphdef: nnx.GraphDef, params: nnx.State, spec, meta: dict):
        self.run_dir, self.which, self.meta, self.spec = run_dir, which, meta, spec
        self.image_shape = tuple(meta["image_shape"])
        self.fovea_size = int(meta.get("fovea_size", 0))  # side of the fovea windows it reads, px (0: none)
        # Fused on a GPU: 2.2-2.8 against 2.6-3.3 ms a batch-1 call on an H100 (results/bench/gpu_bench_latency.md,
        # session 13). On the 2-core CPU fusion is 2x slower for the paper's network (62.5 against 34.0 ms at
        # 120x160 in float32, results/bench/cpu_inference_paper.md: its block-diagonal convolutions do twice the
        # arithmetic) and 1.25x faster for the CPU default's slim one (2.0 against 2.5 ms,
        # results/bench/cpu_train.md); the CPU keeps the trained network, so the main job's results do not move.
        self._forward = jit_forward(graphdef, params, spec, fuse=jax.default_backend() == "gpu")

    @classmethod
    def load(cls, run_dir: str | pathlib.Path, which: str = "best") -> "Predictor":
        """The network of `run_dir` (its config.yaml) with its `which` ('best' or 'latest') parameters."""
        run_dir = pathlib.Path(run_dir)
        config_path = run_dir / "config.yaml"
        if not config_path.is_file():
            raise FileNotFoundError(f"not a training run directory (no config.yaml): {run_dir}")
        config = load_config(config_path)
        graphdef, abstract_params = network_shapes(config)
        params, meta = restore_params(run_dir, abstract_params, which)
        return cls(run_dir, which, graphdef, params, head_spec(config.model),
                   {**meta, "fovea_size": config.scene.fovea.size})

    def __reduce__(self):
        return (Predictor.load, (str(self.run_dir), self.which))

    def _check(self, head: np.ndarray, torso: np.ndarray) -> None:
        for name, images in (("head", head), ("torso", torso)):
            if images.ndim != 4 or tuple(images.shape[1:3]) != self.image_shape:
                raise ValueError(f"{name} images must be (B, {self.image_shape[0]}, {self.image_shape[1]}, 3) "
                                 f"as in training, got {images.shape}")

    def _check_fovea(self, fovea: dict | None) -> dict | None:
        if not self.fovea_size:
            return None
        if fovea is None:
            raise ValueError(f"{self.run_dir} reads fovea windows of {self.fovea_size} px: pass fovea=")
        for name in ("fovea_head", "fovea_torso"):
            if np.asarray(fovea[name]).shape[1:3] != (self.fovea_size, self.fovea_size):
                raise ValueError(f"{name} must be (B, {self.fovea_size}, {self.fovea_size}, 3) as in training, "
                                 f"got {np.asarray(fovea[name]).shape}")
        return {"fovea_head": np.asarray(fovea["fovea_head"]), "fovea_torso": np.asarray(fovea["fovea_torso"]),
                "fovea_centre": np.asarray(fovea["fovea_centre"], np.float32)}

    def predict_full(self, head: np.ndarray, torso: np.ndarray, head_angles: np.ndarray,
                     fovea: dict | None = None) -> dict[str, np.ndarray]:
        """uint8 (B, H, W, 3) images and (B, 2) rad (and for a network with a fovea its windows and centres,
        `research.data.schema.FOVEA_INPUTS`) -> offset (B, 3) m, offset_heads (B, n_h, 3) m, confidence (B, n_h)
        (softmax over heads), head (B,) index of the most confident head."""
        self._check(np.asarray(head), np.asarray(torso))
        out = self._forward(np.asarray(head), np.asarray(torso), np.asarray(head_angles, np.float32),
                            self._check_fovea(fovea))
        return {key: np.asarray(value) for key, value in jax.device_get(out).items()}  # one transfer

    def __call__(self, head: np.ndarray, torso: np.ndarray, head_angles: np.ndarray,
                 fovea: dict | None = None) -> np.ndarray:
        """Deployment decoding: (B, 3) metres, tool minus target, torso frame."""
        return self.predict_full(head, torso, head_angles, fovea)["offset"]
