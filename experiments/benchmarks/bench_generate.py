"""Benchmark data generation: samples/s end to end (IK + render + preprocess + write) and without the write.

    python experiments/benchmarks/bench_generate.py [CONFIG] [key=value ...] [--groups 48]
        [--scales 0.25 0.5 1.0] [--workers 1 2] [--variants "key=value ..." ...] [--end-to-end-only] [--no-write]
        [--out FILE.md]

Prints a Markdown table (machine, resolution, renderer, samples/s with and without writing). The first
batch of each resolution is a warm-up (it compiles the batched IK) and is not timed. With --workers, a
second table times `generate()` itself, start to finished file, with that many worker processes
(`data.workers`), start-up included (compiled programs come from the persistent cache the first table
filled, or compiles them: `--end-to-end-only` skips the first table); `--variants` repeats it for each
string of extra overrides ("" is the config as given), to compare the generator's speed knobs.
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from common import machine_line, table_header, table_row  # noqa: E402
from research import cli  # noqa: E402
from research.config import Config, replace  # noqa: E402
from research.data.dataset import Dataset, DatasetWriter  # noqa: E402
from research.data.device import DeviceExecutor  # noqa: E402
from research.data.generate import attrs, executor, generate  # noqa: E402
from research.sim.cameras import crop_size  # noqa: E402


def bench(config: Config, groups: int, stage_seconds: dict[str, float], write: bool = True
          ) -> tuple[int, float, float | None]:
    """(samples, s without writing, s with writing or None) for `groups` groups after one warm-up batch. With
    `data.pipeline=device` "without writing" ends with the samples in device memory (block_until_ready);
    writing then includes the copy to the host; and one more batch, timed stage by stage, fills
    `stage_seconds`."""
    run = executor(config.scene, config.data, config.seed)
    device = isinstance(run, DeviceExecutor)
    make = (lambda a, b: run.samples(a, b).block_until_ready()) if device else run.groups
    try:
        size = config.data.batch_groups
        make(0, size)  # warm-up: compiles
        start = time.perf_counter()
        batches = [make(first, min(first + size, size + groups)) for first in range(size, size + groups, size)]
        compute = time.perf_counter() - start
        samples = (sum(int(batch.group_sizes.sum()) for batch in batches) if device else
                   sum(len(group["label"]) for batch in batches for group in batch))
        write_seconds = _write(run, config, groups, batches, device) if write else None
        del batches  # device memory: at 640x480 a batch of 256 groups holds ~12 GB of images
        if device:  # once more, each stage waiting for the device: where the time goes
            run.samples(size, min(2 * size, size + groups), stage_seconds)
        return samples, compute, None if write_seconds is None else compute + write_seconds
    finally:
        run.close()


def _write(run, config: Config, groups: int, batches: list, device: bool) -> float:
    """Seconds to write `batches` (the groups of each, copied to the host if on the device) to a dataset file."""
    with tempfile.TemporaryDirectory() as tmp:
        file_attrs = {**attrs(run.plan), "groups_total": groups}  # the groups timed, whatever data.splits
        writer = DatasetWriter(f"{tmp}/bench.h5", run.plan.height, run.plan.width, file_attrs,
                               image_compression=config.data.image_compression)
        start = time.perf_counter()
        for batch in batches:
            for group in (batch.to_groups() if device else batch):
                writer.append_group(group)
        writer.finish()
        return time.perf_counter() - start


def bench_end_to_end(config: Config, groups: int, workers: int) -> tuple[int, float]:
    """(samples, s) of `generate()` writing `groups` groups with `workers` processes, start-up included."""
    cfg = replace(config, [f"data.groups={groups}", f"data.workers={workers}"])
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        dataset = Dataset.open(generate(cfg.scene, cfg.data, cfg.seed, f"{tmp}/bench.h5", progress=False))
        seconds = time.perf_counter() - start
        samples = len(dataset)
        dataset.close()
        return samples, seconds


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--groups", type=int, default=48)
    p.add_argument("--scales", type=float, nargs="+", default=[0.25])
    p.add_argument("--workers", type=int, nargs="*", default=[], help="also time generate() with these workers")
    p.add_argument("--variants", nargs="+", default=[""],
                   help="override strings for the generate() table, one row each ('' = none)")
    p.add_argument("--end-to-end-only", action="store_true", help="only the generate() table (needs --workers)")
    p.add_argument("--no-write", action="store_true", help="the first table without its 'with write' column (the "
                   "copy to the host and the compression take most of a device batch's time)")
    p.add_argument("--out", default=None, help="also write the table to this file (e.g. results/bench/...md)")
    args, config = cli.parse(p)
    quiet_warp()
    with cli.tee(args.out):
        _run(args, config)


def quiet_warp() -> None:
    """Keep Warp's start-up and module-load lines (printed to stdout) out of the table --out writes."""
    try:
        import warp
    except ImportError:
        return
    warp.config.log_level = warp.LOG_WARNING


def _run(args: argparse.Namespace, config: Config) -> None:
    print(machine_line())
    if not args.end_to_end_only:
        _batches_table(args, config)
    if args.workers:
        _end_to_end_table(args, config)


def _batches_table(args: argparse.Namespace, config: Config) -> None:
    print("\n" + table_header("resolution", "renderer", "pipeline", "images", "groups", "samples",
                              "samples/s (no write)", "samples/s (with write)"))
    stages = []  # the device pipeline's stage timings, printed under the table (and to stderr at once)
    for scale in args.scales:
        size = min(args.groups, config.data.batch_groups)  # the warm-up batch comes first: groups + size in all
        cfg = replace(config, [f"scene.image_scale={scale}", f"data.batch_groups={size}",
                               f"data.groups={max(config.data.groups, args.groups + size)}"])
        seconds = {}
        n, compute, total = bench(cfg, args.groups, seconds, write=not args.no_write)
        w, h = crop_size(scale)
        print(table_row(f"{w}x{h}", cfg.data.renderer, cfg.data.pipeline, cfg.data.image_compression, args.groups,
                        n, f"{n / compute:.0f}", "-" if total is None else f"{n / total:.0f}"), flush=True)
        if seconds:
            stages.append(f"{w}x{h}, one batch of the device pipeline stage by stage (each waiting for the device): "
                          + ", ".join(f"{stage} {s:.2f} s" for stage, s in seconds.items()))
            print(stages[-1], file=sys.stderr, flush=True)  # a call cut off later still shows it
    for line in stages:
        print(f"\n{line}")


def _end_to_end_table(args: argparse.Namespace, config: Config) -> None:
    print("\n" + table_header("resolution", "renderer", "overrides", "workers", "groups", "samples",
                              "samples/s, generate() start to finished file"))
    for scale in args.scales:
        for variant in args.variants:
            for workers in args.workers:
                cfg = replace(config, [f"scene.image_scale={scale}", *variant.split()])
                n, seconds = bench_end_to_end(cfg, args.groups, workers)
                w, h = crop_size(scale)
                print(table_row(f"{w}x{h}", cfg.data.renderer, variant or "-", workers, args.groups, n,
                                f"{n / seconds:.0f}"), flush=True)


if __name__ == "__main__":
    main()
