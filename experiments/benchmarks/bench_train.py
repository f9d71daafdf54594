"""Benchmark the network of a config: train-step throughput and batch-1 inference latency per resolution.

    python experiments/bench_train.py [CONFIG.yaml] [dotted.key=value ...] [--resolutions 240x320 480x640]
                                      [--batch 32] [--steps 10]

Random images and labels; the train step is the trainer's own (data-parallel over all local devices,
AdamW, the MPH loss, the config's augmentation and image shifts; tables before session 11 ran without the
shifts). Prints a Markdown table: samples/s of the train step (mean step time of `--steps`
steps dispatched back to back, as the trainer runs them, after one compiling step; `--steps 0` times
inference only), batch-1 inference latency of the deployed Predictor's forward pass (median of 20 calls,
numpy images in, numpy offsets out, ms), the same fused for inference (`jit_forward(fuse=True)`: both
cameras through one block-diagonal backbone, one matmul per attention's projections; timed alternately with the
first, so that both see the same machine), and compile times. GPU tables before session 8's end waited for
every step (median of blocking steps). On this 2-core CPU use few steps and small batches; the GPU target is >= 4,000 samples/s at
240x320 and < 3 ms batch-1 (H100, model.compute_dtype=bfloat16).
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import time  # noqa: E402

import jax  # noqa: E402
import numpy as np  # noqa: E402
from flax import nnx  # noqa: E402

from research import cli  # noqa: E402
from research.config import Config  # noqa: E402
from research.loss import head_spec  # noqa: E402
from research.model import registry  # noqa: E402
from research.seeding import jax_key  # noqa: E402
from research.train.optimizer import make_optimizer  # noqa: E402
from research.train.predictor import jit_forward  # noqa: E402
from research.train.step import Steps, data_mesh  # noqa: E402


def random_batch(batch: int, shape: tuple[int, int], rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Uint8 images, angles (rad) and labels (m) of the trainer's batch layout."""
    image = lambda: rng.integers(0, 256, (batch, *shape, 3), dtype=np.uint8)  # noqa: E731
    return {"head": image(), "torso": image(), "head_angles": rng.normal(0, 0.2, (batch, 2)).astype(np.float32),
            "label": rng.normal(0, 0.03, (batch, 3)).astype(np.float32), "weight": np.ones(batch, np.float32)}


def timed(fn, repeats: int) -> tuple[float, float]:
    """(seconds of the first call, median seconds of `repeats` further calls, nan for none); fn blocks until
    done."""
    start = time.perf_counter()
    fn()
    first = time.perf_counter() - start
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return first, float(np.median(times)) if times else float("nan")


class TrainSteps:
    """The trainer's jitted step for `config` at image size `shape` (H, W) on one random batch, ready to run."""

    def __init__(self, config, shape: tuple[int, int], batch: int):
        net = registry.build(config.model, shape, registry.init_rngs(config.seed))
        self.graphdef, params = nnx.split(net)
        self.spec = head_spec(config.model)
        tx = make_optimizer(config.train, 1000)
        self.steps = Steps(self.graphdef, self.spec, tx, config.train.loss_k, config.train.augment,
                           jax_key(config.seed, "noise"), data_mesh(jax.local_devices()),
                           config.train.shift_pixels)
        self.state = {"params": self.steps.replicate(params), "opt": self.steps.replicate(tx.init(params))}
        self.data = self.steps.shard_batch(random_batch(batch, shape, np.random.default_rng(0)))

    def run(self, count: int) -> None:
        """`count` steps dispatched back to back, as the trainer runs them, then one wait for the last."""
        for _ in range(count):
            self.state["params"], self.state["opt"], sums = self.steps.train(self.state["params"], self.state["opt"],
                                                                            self.data, np.int32(0))
        jax.block_until_ready(sums)

    def compiled_text(self) -> str:
        """The optimised HLO of the train step (instruction names as profiles show them)."""
        return self.steps.train.lower(self.state["params"], self.state["opt"], self.data,
                                      np.int32(0)).compile().as_text()


def bench(config, shape: tuple[int, int], batch: int, steps: int) -> dict[str, float]:
    """Train-step and inference timings of `config.model` at image size `shape` (H, W)."""
    train = TrainSteps(config, shape, batch)
    compile_train, step_s = float("nan"), float("nan")
    if steps > 0:
        start = time.perf_counter()
        train.run(1)
        compile_train = time.perf_counter() - start
        start = time.perf_counter()
        train.run(steps)
        step_s = (time.perf_counter() - start) / steps
    one = random_batch(1, shape, np.random.default_rng(1))
    infer_params = jax.device_put(train.state["params"], jax.local_devices()[0])  # `params` were donated
    inputs = (one["head"], one["torso"], one["head_angles"])
    calls = [lambda f=jit_forward(train.graphdef, infer_params, train.spec, fuse): np.asarray(f(*inputs)["offset"])
             for fuse in (False, True)]
    compile_infer, _ = timed(calls[0], 0)
    timed(calls[1], 0)
    infer_s = ([], [])
    for _ in range(20):  # alternate, so that a drift of the machine affects both alike
        for call, times in zip(calls, infer_s):
            times.append(timed(call, 1)[1])
    return {"samples_per_s": batch / step_s, "step_s": step_s, "infer_ms": 1000 * float(np.median(infer_s[0])),
            "infer_fused_ms": 1000 * float(np.median(infer_s[1])),
            "compile_train_s": compile_train, "compile_infer_s": compile_infer}


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--resolutions", nargs="+", type=cli.image_size, default=[(240, 320), (480, 640)],
                   help="HxW image sizes")
    p.add_argument("--batch", type=int, default=32, help="global train batch (a multiple of the device count)")
    p.add_argument("--steps", type=int, default=10, help="timed train steps after the compiling one (0: inference only)")
    p.add_argument("--out", default=None, help="also write the table to this file (e.g. results/bench/...md)")
    args, config = cli.parse(p)
    if args.steps < 0:
        p.error(f"--steps must be >= 0, got {args.steps}")
    with cli.tee(args.out):
        _run(args, config)


def _run(args: argparse.Namespace, config: Config) -> None:
    devices = jax.local_devices()
    print(f"{config.model.name}, {config.model.compute_dtype}, model.stem {config.model.stem}, train.shift_pixels "
          f"{config.train.shift_pixels}, {len(devices)} x {devices[0].device_kind}, batch {args.batch}, "
          f"{args.steps} timed steps")
    print("| resolution | train samples/s | train step s | batch-1 inference ms | same, fused for inference | "
          "compile train s | compile infer s |")
    print("|---|---|---|---|---|---|---|")
    for h, w in args.resolutions:
        r = bench(config, (h, w), args.batch, args.steps)
        cell = lambda key, digits: "-" if np.isnan(r[key]) else f"{r[key]:.{digits}f}"  # noqa: E731
        print(f"| {h}x{w} | {cell('samples_per_s', 1)} | {cell('step_s', 3)} | {cell('infer_ms', 1)} | "
              f"{cell('infer_fused_ms', 1)} | {cell('compile_train_s', 1)} | {cell('compile_infer_s', 1)} |", flush=True)


if __name__ == "__main__":
    main()
