"""How much device memory does the train step need? XLA's own account of the compiled step, per point and micro-batch count.

    python experiments/benchmarks/bench_step_memory.py CONFIG.yaml [dotted.key=value ...] --points P [P ...]
        [--micro-batches 1 4 8] [--batch 256] [--out FILE.md]

For each sweep point of CONFIG (its overrides, then `train.micro_batches=M` for each M) the trainer's step
(`common.TrainSteps`: the config's network, image size, windows, augmentation and shifts) is compiled for one batch
of `--batch` rows, nothing run, and `memory_analysis()` of the compiled program printed as a Markdown table: the
temporaries (activations kept for the backward pass, workspace), the arguments (parameters, optimiser state, the
batch) and the outputs, in GiB. On a CPU this is the CPU compiler's plan, not a GPU's: compare rows with each other
(a point that fits a device against one that does not), not with a card's memory.
"""

from research.env import configure

configure()

import time  # noqa: E402

from research import cli  # noqa: E402
from research.sweep import sweep_configs  # noqa: E402

GIB = 2 ** 30


def step_memory(config, batch: int) -> dict[str, float]:
    """The compiled train step's temporaries, arguments and outputs (GiB) and the compile time (s)."""
    from common import TrainSteps
    from research.sim import cameras

    width, height = cameras.crop_size(config.scene.image_scale)
    start = time.perf_counter()
    memory = TrainSteps(config, (height, width), batch).compiled().memory_analysis()
    return {"temp": memory.temp_size_in_bytes / GIB, "args": memory.argument_size_in_bytes / GIB,
            "out": memory.output_size_in_bytes / GIB, "compile_s": time.perf_counter() - start,
            "size": f"{width}x{height}"}


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--points", nargs="+", required=True, help="sweep points of CONFIG, in order")
    p.add_argument("--micro-batches", nargs="+", type=int, default=[1], help="train.micro_batches values")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--out", default=None, help="also write the table to this Markdown file")
    args = p.parse_args()
    cli.one_line_refusals(args)
    from common import machine_line

    with cli.tee(args.out):
        print(f"{machine_line()}; {args.config} {' '.join(args.overrides)}, batch {args.batch}, compiled, not run\n")
        print("| point | input | micro-batches | temporaries (GiB) | arguments (GiB) | outputs (GiB) | compile (s) |")
        print("|---|---|---|---|---|---|---|")
        for m in args.micro_batches:
            for name, config in sweep_configs(args.config, [*args.overrides, f"train.micro_batches={m}"], args.points):
                r = step_memory(config, args.batch)
                print(f"| {name} | {r['size']} | {m} | {r['temp']:.2f} | {r['args']:.2f} | {r['out']:.2f} | "
                      f"{r['compile_s']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
