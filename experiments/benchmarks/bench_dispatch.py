"""Call overhead of a jitted function that takes a network's parameters: as the nnx State, as a flat tuple of
arrays (what `predictor.jit_forward` passes), or none. The function itself does nothing, so the times are
jax's argument handling alone, which a batch-1 control-loop call pays on top of the network.

    python experiments/benchmarks/bench_dispatch.py [CONFIG] [key=value ...] [--calls 500]

Prints a Markdown table (machine, model, number of parameter arrays, microseconds per call).
"""

from research.env import configure

configure()

import time  # noqa: E402

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from flax import nnx  # noqa: E402

from common import machine_line, table_header, table_row  # noqa: E402
from research import cli  # noqa: E402
from research.model import registry  # noqa: E402


def per_call_us(fn, args: tuple, calls: int) -> float:
    """Mean time of `calls` blocking calls of `fn(*args)` after one compiling call, microseconds."""
    fn(*args).block_until_ready()
    start = time.perf_counter()
    for _ in range(calls):
        fn(*args).block_until_ready()
    return (time.perf_counter() - start) / calls * 1e6


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--calls", type=int, default=500)
    args, config = cli.parse(p)
    _, params = nnx.split(registry.build(config.model, (64, 64), registry.init_rngs(config.seed)))
    leaves = tuple(jax.tree_util.tree_leaves(params))
    x = jnp.ones(3)
    print(machine_line() + "\n")
    print(f"{config.model.name}: {len(leaves)} parameter arrays\n")
    print(table_header("parameters passed as", "us per call"))
    for name, fn, call_args in (("nnx State", jax.jit(lambda p, x: x + 1), (params, x)),
                                ("tuple of arrays", jax.jit(lambda p, x: x + 1), (leaves, x)),
                                ("none", jax.jit(lambda x: x + 1), (x,))):
        print(table_row(name, f"{per_call_us(fn, call_args, args.calls):.0f}"), flush=True)


if __name__ == "__main__":
    main()
