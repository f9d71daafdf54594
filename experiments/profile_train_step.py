"""Where one train step of the network spends its time (issue #5: 3,728-3,991 samples/s on an H100 at 240x320,
batch 256, against a target of 4,000; with model.stem=space_to_depth 4,150-4,240).

    python experiments/profile_train_step.py [CONFIG] [key=value ...] [--resolution 240x320] [--batch 256]
                                             [--steps 10] [--rounds 3] [--top 15] [--out FILE.md]

Builds the trainer's own jitted step (`bench_train.TrainSteps`: AdamW, the MPH loss, the config's
augmentation and image shifts) on one random batch, compiles it, times `--rounds` rounds of `--steps` steps
dispatched back to back (samples/s of each round), then records `--steps` steps with `jax.profiler` and adds
up the device time of every XLA op. Each op is attributed, through the compiled HLO's metadata, to the part of
the network its source ran in (the named scopes: backbone_head/stem, .../stage0-3, encoder, decoder, heads,
loss, augment, optimizer) and to forward or backward (ops under a JAX transpose). Prints Markdown: the
rounds, ms per step by part and direction, by kind of op, and the slowest ops. On the GPU, after staging:

    run(command="bash .device/stage5/stage.sh && source experiments/gpu/env.sh &&
        XLA_FLAGS=--xla_gpu_enable_command_buffer= python3 experiments/profile_train_step.py configs/paper.yaml
        --batch 256", carry=[".device/stage5", ".gl"])

The XLA flag turns off CUDA graphs (command buffers): inside one, the trace names only the graph, not its ops
(the step's speed is the same without them). Session 11's H100 profile is results/bench/gpu_profile_train.md:
the GPU is busy 100% of the step, cuDNN convolutions take 31% of it, the memory-bound fusions around them
(GroupNorm, ReLU, max-pool and their gradients) most of the rest, the stem alone 24% (max-pool's gradient,
select_and_scatter, 4.6 ms of 61.7).

On this CPU use a tiny network (`research.model.config.TINY`) and a small batch; CPU ops run on several
threads, so the summed op time there can exceed the wall time.
"""

from research.env import configure

configure()

import collections  # noqa: E402
import glob  # noqa: E402
import os  # noqa: E402
import re  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import jax  # noqa: E402
from jax.profiler import ProfileData  # noqa: E402

from bench_train import TrainSteps  # noqa: E402
from research import cli  # noqa: E402
from research.runs import machine  # noqa: E402

SCOPES = ("augment", "loss", "optimizer", "encoder", "decoder", "heads")
# `name = shape opcode(...)`, where the shape may be a tuple with spaces: `(bf16[2,3]{1,0}, u8[0]{0})`.
INSTRUCTION = re.compile(r"^\s*(?:ROOT\s+)?%?([\w.\-]+)\s*=\s*(?:\([^=]*?\)|\S+)\s+([\w\-]+)\(")


def hlo_index(text: str) -> dict[str, tuple[str, str]]:
    """{instruction name: (op kind, source op_name)} of an optimised HLO module's instructions."""
    index = {}
    for line in text.splitlines():
        m = INSTRUCTION.match(line)
        if not m:
            continue
        name, opcode = m.groups()
        kind = opcode
        if opcode == "fusion":
            fused = re.search(r"kind=(\w+)", line)
            kind = f"fusion {fused.group(1)[1:].lower()}" if fused else "fusion"
        elif opcode == "custom-call":
            target = re.search(r'custom_call_target="([^"]+)"', line)
            kind = f"custom-call {target.group(1)}" if target else opcode
        op_name = re.search(r'op_name="([^"]*)"', line)
        index[name] = (kind, op_name.group(1) if op_name else "")
    return index


def part_of(op_name: str) -> tuple[str, str]:
    """(part of the network, 'forward' | 'backward') of an op from its source op_name."""
    # Transformed scopes read 'jvp(backbone_head)' or 'transpose(jvp(encoder))': keep the innermost name.
    segments = [re.sub(r"^(?:[\w\-]+\()*|\)*$", "", seg) for seg in op_name.split("/")]
    direction = "backward" if "transpose(" in op_name else "forward"
    for i, seg in enumerate(segments):
        if seg.startswith("backbone_"):
            inner = next((s for s in segments[i + 1:] if s == "stem" or re.fullmatch(r"stage\d+", s)), "")
            return f"{seg}/{inner}" if inner else seg, direction
    for seg in segments:
        if seg in SCOPES:
            return seg, "update" if seg == "optimizer" else direction
    return "other", direction


def device_events(trace_dir: str) -> list[tuple[str, float]]:
    """(HLO op name, seconds) of every kernel of the train step the trace recorded on the devices (a GPU
    plane's stream lines; on the CPU, the host events that name an HLO op). Empty: prints what the trace
    holds instead."""
    path = sorted(glob.glob(f"{trace_dir}/**/*.xplane.pb", recursive=True))[-1]
    events, host, seen = [], [], []
    for plane in ProfileData.from_file(path).planes:
        if not plane.name.startswith(("/device:", "/host:")):
            continue
        found = events if plane.name.startswith("/device:") else host
        for line in plane.lines:
            line_events = list(line.events)
            first = line_events[0] if line_events else None
            seen.append((plane.name, line.name, len(line_events), first.name[:60] if first else "",
                         sorted(k for k, _ in first.stats)[:8] if first else []))
            for ev in line_events:
                stats = dict(iter(ev.stats))
                if "hlo_op" in stats and "train" in str(stats.get("hlo_module", "")):
                    # A GPU stream's kernels name their HLO op in a stat; an op may launch several kernels.
                    found.append((str(stats["hlo_op"]), ev.duration_ns * 1e-9))
    if not (events or host):
        print("The trace holds no XLA op events; its planes and lines (events, first event, its stats):")
        print(table(seen, ("plane", "line", "events", "first event", "stats")))
    return events or host


def table(rows: list[tuple], header: tuple[str, ...]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--resolution", default="240x320", help="HxW image size")
    p.add_argument("--batch", type=int, default=256, help="global train batch")
    p.add_argument("--steps", type=int, default=10, help="steps per timed round, and steps traced")
    p.add_argument("--rounds", type=int, default=3, help="timed rounds before the trace")
    p.add_argument("--top", type=int, default=15, help="slowest ops listed")
    p.add_argument("--out", default=None, help="also write the report to this file")
    args, config = cli.parse(p)
    if args.steps < 1 or args.rounds < 0:
        p.error("--steps must be >= 1 and --rounds >= 0")
    h, w = (int(v) for v in args.resolution.split("x"))
    with cli.tee(args.out):
        profile(config, (h, w), args)


def profile(config, shape: tuple[int, int], args) -> None:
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
    with tempfile.TemporaryDirectory() as trace_dir:
        jax.profiler.start_trace(trace_dir)
        start = time.perf_counter()
        train.run(args.steps)
        traced_s = (time.perf_counter() - start) / args.steps
        jax.profiler.stop_trace()
        events = device_events(trace_dir)
    m = machine()
    print(f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}")
    print(f"{config.model.name}, {config.model.compute_dtype}, model.stem {config.model.stem}, "
          f"{shape[0]}x{shape[1]}, batch {args.batch}, train.augment {config.train.augment}, "
          f"train.shift_pixels {config.train.shift_pixels}; {m['jax_devices']} on {m['host']} ({m['cpus']} CPUs)\n")
    print(f"compile + first step {compile_s:.1f} s; rounds of {args.steps} steps: "
          + ", ".join(f"{r:.0f}" for r in rates) + " samples/s"
          + f"; traced round {traced_s * 1e3:.1f} ms per step\n")
    if not events:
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
