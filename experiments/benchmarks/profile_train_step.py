"""Where one train step of the network spends its time.

    python experiments/benchmarks/profile_train_step.py [CONFIG] [key=value ...] [--resolution 240x320]
        [--batch 256] [--steps 10] [--rounds 3] [--top 15] [--out FILE.md]

Builds the trainer's own jitted step (`common.TrainSteps`: AdamW, the MPH loss, the config's augmentation and
image shifts) on one random batch, compiles it, times `--rounds` rounds of `--steps` steps dispatched back to
back (samples/s of each round), then records `--steps` steps with `jax.profiler` and adds up the device time of
every XLA op. Each op is attributed, through the compiled HLO's metadata, to the part of the network its source
ran in (the named scopes: backbone_head/stem, .../stage0-3, encoder, decoder, heads, loss, augment, optimizer)
and to forward or backward (ops under a JAX transpose). Prints Markdown: the rounds, ms per step by part and
direction, by kind of op, and the slowest ops. On a GPU run it with `XLA_FLAGS=--xla_gpu_enable_command_buffer=`:
inside a CUDA graph (command buffer) the trace names only the graph, not its ops (the step's speed is the same
without them). On a CPU use a tiny network (`research.model.config.TINY`) and a small batch; CPU ops run on
several threads, so the summed op time there can exceed the wall time.
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import collections  # noqa: E402
import os  # noqa: E402
import time  # noqa: E402

from common import TrainSteps, hlo_index, machine_line, part_of, table, traced, xla_op_events  # noqa: E402
from research import cli  # noqa: E402
from research.config import Config  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--resolution", type=cli.image_size, default=(240, 320), help="HxW image size")
    p.add_argument("--batch", type=int, default=256, help="global train batch")
    p.add_argument("--steps", type=int, default=10, help="steps per timed round, and steps traced")
    p.add_argument("--rounds", type=int, default=3, help="timed rounds before the trace")
    p.add_argument("--top", type=int, default=15, help="slowest ops listed")
    p.add_argument("--out", default=None, help="also write the report to this file")
    args, config = cli.parse(p)
    if args.steps < 1 or args.rounds < 0:
        p.error("--steps must be >= 1 and --rounds >= 0")
    with cli.tee(args.out):
        profile(config, args.resolution, args)


def profile(config: Config, shape: tuple[int, int], args: argparse.Namespace) -> None:
    train = TrainSteps(config, shape, args.batch)
    start = time.perf_counter()
    train.run(1)
    compile_s = time.perf_counter() - start
    index = hlo_index(train.compiled_text())
    rates = []
    for _ in range(args.rounds):
        start = time.perf_counter()
        train.run(args.steps)
        rates.append(args.batch * args.steps / (time.perf_counter() - start))
    with traced() as planes:
        start = time.perf_counter()
        train.run(args.steps)
        traced_s = (time.perf_counter() - start) / args.steps
    events = [(ev.hlo_op, ev.seconds) for ev in xla_op_events(planes, "train")]
    print(f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}")
    print(machine_line())
    print(f"{config.model.name}, {config.model.compute_dtype}, model.stem {config.model.stem}, "
          f"{shape[0]}x{shape[1]}, batch {args.batch}, train.augment {config.train.augment}, "
          f"train.shift_pixels {config.train.shift_pixels}\n")
    print(f"compile + first step {compile_s:.1f} s; rounds of {args.steps} steps: "
          + ", ".join(f"{r:.0f}" for r in rates) + " samples/s"
          + f"; traced round {traced_s * 1e3:.1f} ms per step\n")
    if not events:
        print("(the trace holds no XLA op events of the train step)")
        return
    per_step = 1e3 / args.steps  # seconds summed over the traced steps -> ms per step
    busy = sum(s for _, s in events) * per_step
    print(f"device op time {busy:.1f} ms per step ({len(events) // args.steps} kernels per step), "
          f"{100 * busy / (traced_s * 1e3):.0f}% of the traced wall time\n")
    by_part, by_kind, by_op = collections.Counter(), collections.Counter(), collections.Counter()
    for name, seconds in events:
        kind, op_name = index.get(name, ("?", ""))
        by_part[part_of(op_name)] += seconds * per_step
        by_kind[kind] += seconds * per_step
        by_op[(name, kind, op_name.split("/")[-1] if op_name else "")] += seconds * per_step
    pct = lambda ms: f"{100 * ms / busy:.1f}"  # noqa: E731
    print(table([(part, direction, f"{ms:.2f}", pct(ms)) for (part, direction), ms in
                 sorted(by_part.items(), key=lambda kv: -kv[1])], ("part", "direction", "ms per step", "%")))
    print()
    print(table([(kind, f"{ms:.2f}", pct(ms)) for kind, ms in by_kind.most_common()],
                ("op kind", "ms per step", "%")))
    print()
    print(table([(name, kind, prim, f"{ms:.3f}", pct(ms)) for (name, kind, prim), ms in by_op.most_common(args.top)],
                ("op", "kind", "source primitive", "ms per step", "%")))


if __name__ == "__main__":
    main()
