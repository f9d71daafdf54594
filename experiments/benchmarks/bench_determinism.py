"""Is the train step deterministic? The same steps twice from the same state, per set of XLA flags.

    python experiments/benchmarks/bench_determinism.py [CONFIG.yaml] [dotted.key=value ...]
        [--batch 256] [--steps 20] [--flags none xla_gpu_deterministic_ops=true ...] [--out FILE.md]

Each `--flags` entry runs in a fresh process (XLA reads its flags once, at start), with its flags added to
XLA_FLAGS (an entry: flag names without their leading dashes, comma-separated, `name=value`; `none` adds none): the trainer's own step (`common.TrainSteps`, at the config's image size, fovea included) on one random
batch, `--steps` steps from the initial state, then the same steps again from a copy of that state. Prints a
Markdown table: the flags, whether the two runs' parameters are bitwise equal, the largest parameter difference,
the largest difference of the steps' loss sums (every term the step sums), and samples/s of the step (mean step time of the
second run). A flag the installed XLA does not know makes its process refuse to start: its row says so. GPU
training that is not bitwise equal here cannot give the same network twice from one seed (two trainings of
configs/paper.yaml did not, results/paper_rerun/), whatever the data pipeline does.
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

from research import cli  # noqa: E402
from research.config import load_config  # noqa: E402

MARK = "determinism:"  # the line of a run's output that carries its result


def measure(config_path: str | None, overrides: list[str], batch: int, steps: int) -> dict[str, float]:
    """In this process: the two runs' largest parameter and loss differences and the step's samples/s."""
    import jax
    import numpy as np

    from common import TrainSteps
    from research.sim import cameras

    config = load_config(config_path, overrides)
    width, height = cameras.crop_size(config.scene.image_scale)
    train = TrainSteps(config, (height, width), batch)
    initial = jax.tree.map(lambda x: x.copy(), train.state)
    runs = []
    for _ in range(2):
        train.state = jax.tree.map(lambda x: x.copy(), initial)
        losses, start = [], time.perf_counter()
        for _ in range(steps):
            train.state["params"], train.state["opt"], sums = train.steps.train(
                train.state["params"], train.state["opt"], train.data, np.int32(0))
            losses.append(sums)
        jax.block_until_ready(losses)
        seconds = time.perf_counter() - start
        leaves = [np.asarray(x) for x in jax.tree.leaves(train.state["params"])]
        sums = np.array([[float(np.asarray(leaf).sum()) for leaf in jax.tree.leaves(s)] for s in losses])
        runs.append((leaves, sums, seconds))
    (a, loss_a, _), (b, loss_b, seconds) = runs
    return {"equal": all(np.array_equal(x, y) for x, y in zip(a, b)),
            "param_diff": max(float(np.max(np.abs(x.astype(np.float64) - y))) for x, y in zip(a, b)),
            "loss_diff": float(np.max(np.abs(loss_a - loss_b))), "samples_per_s": batch * steps / seconds}


def xla_flags(entry: str) -> str:
    """The XLA_FLAGS words of one `--flags` entry: 'a=1,b=2' -> '--a=1 --b=2'; 'none' -> ''."""
    return "" if entry == "none" else " ".join(f"--{name.strip()}" for name in entry.split(",") if name.strip())


def run_variant(entry: str, args: argparse.Namespace) -> str:
    """One table row: the entry's flags added to XLA_FLAGS in a fresh process running `measure`."""
    flags = xla_flags(entry)
    env = dict(os.environ, XLA_FLAGS=f"{os.environ.get('XLA_FLAGS', '')} {flags}".strip())
    command = [sys.executable, __file__, *([args.config] if args.config else []), *args.overrides,
               "--batch", str(args.batch), "--steps", str(args.steps), "--inner"]
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    line = next((ln for ln in done.stdout.splitlines() if ln.startswith(MARK)), None)
    shown = f"`{flags}`" if flags else "(none)"
    if done.returncode != 0 or line is None:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1][:120].replace("|", "/")
        return f"| {shown} | refused or failed (exit {done.returncode}): {last} | | | |"
    r = json.loads(line[len(MARK):])
    return (f"| {shown} | {'yes' if r['equal'] else 'no'} | {r['param_diff']:.3g} | {r['loss_diff']:.3g} | "
            f"{r['samples_per_s']:.0f} |")


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--flags", nargs="+", default=["none", "xla_gpu_deterministic_ops=true"],
                   help="XLA flags to add, one process per entry (names without dashes, comma-separated; none)")
    p.add_argument("--out", default=None, help="also write the table to this Markdown file")
    p.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)  # one variant, in this process
    args = p.parse_args()
    cli.one_line_refusals(args)
    if args.inner:
        print(MARK + json.dumps(measure(args.config, args.overrides, args.batch, args.steps)), flush=True)
        return
    from common import machine_line

    with cli.tee(args.out):
        what = " ".join([args.config or "defaults", *args.overrides])
        print(f"{machine_line()}; {what}, batch {args.batch}, {args.steps} steps twice from one state\n")
        print("| XLA flags added | parameters bitwise equal | max \\|param diff\\| | max \\|loss diff\\| | samples/s |")
        print("|---|---|---|---|---|")
        for entry in args.flags:
            print(run_variant(entry, args), flush=True)


if __name__ == "__main__":
    main()
