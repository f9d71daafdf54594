"""Does online training keep the train step busy? Train-step samples/s on random device batches against the
same step fed by the online source (`train.source: online`), and the device generator's own samples/s.

    python experiments/benchmarks/bench_online.py [CONFIG.yaml] [dotted.key=value ...]
        [--rows SCALE:BATCH:REUSE:GROUPS ...] [--rounds 3] [--out results/bench/online_train]
    python experiments/benchmarks/bench_online.py --table-from results/bench/online_train.json   (the table again)

Each row: `scene.image_scale` SCALE (0.5: 320x240, 1.0: 640x480), `train.batch_size` BATCH,
`train.online.reuse` REUSE, `train.online.batch_groups` GROUPS (the generated batch; the buffer holds two of
them).
Columns, each timed after a first compiling pass:
- train only: `--steps` train steps on one random batch already on the device, dispatched back to back;
- online: the trainer's loop over `--rounds` rounds of the online source (each trains `steps_per_round` steps on
  rows drawn from the ring buffer while the next round's fresh batch is generated ahead in a thread), samples/s
  of the train step, timed from round 2 (round 0 compiles; round 1's batch is made during round 0, so round 1
  waits for no generation as no round of a whole training does);
- generator: `DevicePipeline.samples` of one batch of GROUPS fresh groups (the second of two), kept samples per
  second.
Writes OUT.json (`card`, `rows`: resolution "HxW", batch, reuse, train_only_samples_s, online_samples_s,
generator_samples_s, and the counts behind them) and OUT.md. Needs `data.pipeline=device` (set here) and so
Warp; on the 2-core CPU only tiny rows finish (e.g. --rows 0.125:8:2:3 with configs/cpu_default.yaml).
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import jax  # noqa: E402
import numpy as np  # noqa: E402
from flax import nnx  # noqa: E402

from research import cli  # noqa: E402
from research.config import replace  # noqa: E402
from research.data.online import OnlineSource  # noqa: E402
from research.loss import head_spec  # noqa: E402
from research.model import registry  # noqa: E402
from research.seeding import jax_key  # noqa: E402
from research.train.optimizer import make_optimizer  # noqa: E402
from research.train.step import Steps, data_mesh  # noqa: E402

DEVICE = ["data.pipeline=device", "data.renderer=warp", "train.source=online"]
WARM_ROUNDS = 2  # rounds before the timed ones: round 0 compiles, round 1 trains on a batch made during round 0


def row_config(base, scale: float, batch: int, reuse: float, groups: int):
    return replace(base, [*DEVICE, f"scene.image_scale={scale}", f"train.batch_size={batch}",
                          f"train.online.reuse={reuse}", f"train.online.batch_groups={groups}",
                          f"train.online.buffer_groups={2 * groups}", f"train.online.epoch_groups={groups}"])


def measure(config, rounds: int, steps_only: int) -> dict:
    """One row's three rates (samples/s) on the first local device; each phase's seconds on stderr as it ends, so
    that a call cut short shows where its time went."""
    clock = [time.perf_counter()]

    def phase(name: str) -> None:
        now = time.perf_counter()
        print(f"[bench_online] {name}: {now - clock[0]:.1f} s", file=sys.stderr, flush=True)
        clock[0] = now

    mesh = data_mesh(jax.local_devices())
    tx = make_optimizer(config.train, 10_000)
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("data"))
    source = OnlineSource(config, sharding)
    source_shape = source.plan.image_shape
    net = registry.build(config.model, source_shape, registry.init_rngs(config.seed),
                         fovea=config.scene.fovea.size > 0)  # as the trainer builds it
    graphdef, params = nnx.split(net)
    steps = Steps(graphdef, head_spec(config.model), tx, config.train.loss_k, config.train.augment,
                  jax_key(config.seed, "noise"), mesh, config.train.shift_pixels, config.train.benchmark_weight,
                  config.train.micro_batches)
    state = [steps.replicate(params), steps.replicate(tx.init(params))]
    phase("source and model built")

    def train_on(batches) -> int:
        count, sums = 0, None
        for batch in batches:
            state[0], state[1], sums = steps.train(state[0], state[1], batch, np.int32(count))
            count += 1
        jax.block_until_ready(sums)
        return count

    # Online: round 0 fills the buffer and compiles, while the batch of round 1 is generated ahead, done before
    # round 1 starts; from round 2 on each round waits for the batch generated beside the previous round's steps,
    # as in a whole training. Rounds 2.. are timed.
    train_on(source.round_batches(0))
    phase("round 0 (buffer filled, generator and train step compiled)")
    train_on(source.round_batches(1))
    phase("round 1 (its batch made during round 0: not timed)")
    start = time.perf_counter()
    trained = sum(train_on(source.round_batches(r)) for r in range(WARM_ROUNDS, WARM_ROUNDS + rounds))
    online = trained * config.train.batch_size / (time.perf_counter() - start)
    phase(f"{rounds} online rounds ({trained} steps)")
    # Train only: one batch the source drew, again and again.
    batch = next(source.round_batches(WARM_ROUNDS + rounds))
    source.settle()  # the next round's batch, generated ahead, would share the card with these steps
    train_on([batch])
    start = time.perf_counter()
    train_on([batch] * steps_only)
    train_only = steps_only * config.train.batch_size / (time.perf_counter() - start)
    phase(f"train only ({steps_only} steps)")
    # Generator: fresh batches of groups into device memory (the first of them may still compile a round size).
    rates = []
    for b in range(2):
        first = source.plan.groups_of(WARM_ROUNDS + 1 + rounds + source.plan.slots + b)[0]
        start = time.perf_counter()
        samples = source.device.samples(first, first + source.plan.batch_groups).block_until_ready()
        rates.append(int(np.sum(samples.group_sizes)) / (time.perf_counter() - start))
    generator = rates[-1]
    phase("generator (2 batches)")
    source.release()
    h, w = source_shape
    return {"resolution": f"{h}x{w}", "batch": config.train.batch_size, "reuse": config.train.online.reuse,
            "batch_groups": source.plan.batch_groups, "steps_per_round": source.plan.steps_per_round,
            "rounds": rounds, "train_only_samples_s": train_only, "online_samples_s": online,
            "generator_samples_s": generator, "online_over_train_only": online / train_only, "generation": "ahead",
            "timed_from_round": WARM_ROUNDS}


def serial_rate(row: dict) -> float:
    """Train-step samples/s if each round's generation and its steps ran one after the other: a round trains
    `reuse` samples per generated one, so 1 / (1 / train_only + 1 / (reuse * generator))."""
    return 1.0 / (1.0 / row["train_only_samples_s"] + 1.0 / (row["reuse"] * row["generator_samples_s"]))


def overlap_rate(row: dict) -> float:
    """Train-step samples/s if each round's generation ran wholly beside its steps: the slower of the two,
    min(train_only, reuse * generator) (an upper bound: the generator's own device work shares the card)."""
    return min(row["train_only_samples_s"], row["reuse"] * row["generator_samples_s"])


def overlap_gained(row: dict) -> float:
    """How much of the possible overlap the online rate reached: 0 where it equals the serial estimate (generation
    and steps one after the other), 1 where it reaches the overlap bound."""
    serial, bound_rate = serial_rate(row), overlap_rate(row)
    return (row["online_samples_s"] - serial) / (bound_rate - serial) if bound_rate > serial else 0.0


def bound(row: dict) -> str:
    """What bounds the online rate. Generation ahead (`generation` 'ahead'): the slower of the generator (reuse x
    its rate) and the train step, and the share of the possible overlap reached. Serial (rows measured before the
    source generated ahead, no `generation`): the generator where its time is over a third of the round. With the
    share of a serial round generation takes."""
    generator_share = serial_rate(row) / (row["reuse"] * row["generator_samples_s"])
    if row.get("generation") == "ahead":
        slower = "generator" if row["reuse"] * row["generator_samples_s"] < row["train_only_samples_s"] else "train step"
        timed = "" if row.get("timed_from_round", 1) >= 2 else "; round 1 timed (its batch made while compiling)"
        return (f"{slower}, generation {generator_share:.0%} of a serial round, {overlap_gained(row):.0%} of the "
                f"overlap reached{timed}")
    slower = "generator (serial)" if generator_share > 1 / 3 else "train step (serial)"
    return f"{slower}, generation {generator_share:.0%} of a serial round"


def markdown(card: str, rows: list[dict], command: str) -> str:
    lines = [f"# Online training throughput ({card})", "", f"Command: `{command}`", "",
             "Serial estimate: the online rate if each round's generation and train steps ran one after the other, "
             "1 / (1 / train only + 1 / (reuse x generator)); online above it means generation overlapped the steps. "
             "Overlap bound: the rate if generation ran wholly beside the steps, min(train only, reuse x generator). "
             "Overlap reached: (online - serial estimate) / (overlap bound - serial estimate). Rows that timed round 1 "
             "(its batch made during the compiling round 0, so one round of the two had no generation to wait for) "
             "overstate a whole training's rate.",
             "", "| resolution | batch | reuse | groups per batch | steps per round | train only (samples/s) | "
             "online (samples/s) | online / train only | generator (samples/s) | serial estimate | overlap bound | "
             "bound by |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['resolution']} | {r['batch']} | {r['reuse']:g} | {r['batch_groups']} | "
                     f"{r['steps_per_round']} | {r['train_only_samples_s']:.0f} | {r['online_samples_s']:.0f} | "
                     f"{r['online_over_train_only']:.2f} | {r['generator_samples_s']:.0f} | {serial_rate(r):.0f} | "
                     f"{overlap_rate(r):.0f} | {bound(r)} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = cli.parser(__doc__)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--rows", nargs="+", default=["0.5:256:4:256", "0.5:32:4:256", "1.0:64:4:128"],
                        help="SCALE:BATCH:REUSE:GROUPS per row")
    parser.add_argument("--rounds", type=int, default=3, help="timed rounds of the online source per row")
    parser.add_argument("--steps", type=int, default=40, help="timed train-only steps per row")
    parser.add_argument("--out", default="results/bench/online_train", help="OUT.json and OUT.md are written")
    parser.add_argument("--table-from", default=None, metavar="OUT.json",
                        help="measure nothing: write OUT.md beside this file from its rows")
    args, base = cli.parse(parser)
    if args.table_from:
        path = pathlib.Path(args.table_from)
        record = json.loads(path.read_text())
        path.with_suffix(".md").write_text(markdown(record["card"], record["rows"], record["command"]))
        print(path.with_suffix(".md").read_text())
        return
    card = jax.devices()[0].device_kind
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for spec in args.rows:
        scale, batch, reuse, groups = spec.split(":")
        rows.append(measure(row_config(base, float(scale), int(batch), float(reuse), int(groups)), args.rounds,
                            args.steps))
        print(json.dumps(rows[-1]), flush=True)
        # After every row, so that a run stopped early keeps what it measured.
        out.with_suffix(".json").write_text(json.dumps({"card": card, "command": command, "rows": rows}, indent=2))
        out.with_suffix(".md").write_text(markdown(card, rows, command))
    print(markdown(card, rows, command))


if __name__ == "__main__":
    main()
