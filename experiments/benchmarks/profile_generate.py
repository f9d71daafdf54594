"""Where the data generator spends its time: cProfile of one batch of groups after a warm-up batch.

    python experiments/benchmarks/profile_generate.py [CONFIG] [key=value ...] [--top 15]

Prints the config's resolution, the samples made, and the functions with the most cumulative time
(`pstats`, sorted by cumulative time), so that rendering, sensor noise, the batched IK and placement checks
can be compared. One process (`data.workers` is ignored). Machine: any; on 2 CPU cores one batch of the CPU
default takes ~10 s.
"""

from research.env import configure

configure()

import cProfile  # noqa: E402
import pstats  # noqa: E402

from research import cli  # noqa: E402
from research.data.generate import executor  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--top", type=int, default=15, help="how many functions to list")
    args, config = cli.parse(p)
    run = executor(config.scene, config.data, config.seed)
    try:
        size = config.data.batch_groups
        run.groups(0, size)  # warm-up: compiles the batched IK
        profile = cProfile.Profile()
        profile.enable()
        out = run.groups(size, 2 * size)
        profile.disable()
    finally:
        run.close()
    print(f"{run.plan.width}x{run.plan.height}, {size} groups, {sum(len(s['label']) for s in out)} samples")
    pstats.Stats(profile).sort_stats("cumulative").print_stats(args.top)


if __name__ == "__main__":
    main()
