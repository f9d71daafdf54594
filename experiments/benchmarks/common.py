"""What the benchmarks share: timing, random batches of the trainer's layout, the trainer's own step ready to
time, Markdown tables, the machine line, and reading `jax.profiler` traces (which kernels ran on the device, for
how long, and where in the network their source was, through the compiled HLO's op metadata and the model's
`jax.named_scope`s).

Imported by the scripts beside it, which call `research.env.configure()` before importing it (it imports jax).
"""

import contextlib
import glob
import re
import statistics
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import jax
import numpy as np
from flax import nnx
from jax.profiler import ProfileData

from research.config import Config
from research.loss import head_spec
from research.model import registry
from research.provenance import machine
from research.seeding import jax_key
from research.train.optimizer import make_optimizer
from research.train.step import Steps, data_mesh


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median wall milliseconds of `repeats` calls of `fn`, each waited for on the device
    (`jax.block_until_ready` of its result), after one untimed call (which compiles)."""
    jax.block_until_ready(fn())
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def random_batch(batch: int, shape: tuple[int, int], rng: np.random.Generator, fovea_size: int = 0
                 ) -> dict[str, np.ndarray]:
    """A batch of the trainer's layout: uint8 images (batch, H, W, 3) of both cameras, head angles (rad),
    labels (m, the tool-to-slot offset) and unit weights; with `fovea_size` > 0 the fovea windows and centres."""
    image = lambda size: rng.integers(0, 256, (batch, *size, 3), dtype=np.uint8)  # noqa: E731
    out = {"head": image(shape), "torso": image(shape), "head_angles": rng.normal(0, 0.2, (batch, 2)).astype(np.float32),
           "label": rng.normal(0, 0.03, (batch, 3)).astype(np.float32), "weight": np.ones(batch, np.float32)}
    if fovea_size:
        window = (fovea_size, fovea_size)
        out.update(fovea_head=image(window), fovea_torso=image(window),
                   fovea_centre=rng.uniform(-1, 1, (batch, 4)).astype(np.float32))
    return out


class TrainSteps:
    """The trainer's jitted step for `config` (AdamW, the MPH loss, the config's augmentation and image shifts,
    data-parallel over all local devices) at image size `shape` (H, W) on one random batch, ready to run."""

    def __init__(self, config: Config, shape: tuple[int, int], batch: int):
        fovea = config.scene.fovea.size
        net = registry.build(config.model, shape, registry.init_rngs(config.seed), fovea=fovea > 0)
        self.graphdef, params = nnx.split(net)
        self.spec = head_spec(config.model)
        tx = make_optimizer(config.train, 1000)
        self.steps = Steps(self.graphdef, self.spec, tx, config.train.loss_k, config.train.augment,
                           jax_key(config.seed, "noise"), data_mesh(jax.local_devices()),
                           config.train.shift_pixels, micro_batches=config.train.micro_batches)
        self.state = {"params": self.steps.replicate(params), "opt": self.steps.replicate(tx.init(params))}
        self.data = self.steps.shard_batch(random_batch(batch, shape, np.random.default_rng(0), fovea))

    def run(self, count: int) -> None:
        """`count` steps dispatched back to back, as the trainer runs them, then one wait for the last."""
        for _ in range(count):
            self.state["params"], self.state["opt"], sums = self.steps.train(self.state["params"], self.state["opt"],
                                                                            self.data, np.int32(0))
        jax.block_until_ready(sums)

    def compiled(self):
        """The train step compiled for this batch (nothing run): its `as_text()`, `memory_analysis()`."""
        return self.steps.train.lower(self.state["params"], self.state["opt"], self.data, np.int32(0)).compile()

    def compiled_text(self) -> str:
        """The optimised HLO of the train step (instruction names as profiles show them)."""
        return self.compiled().as_text()


def table_header(*names: str) -> str:
    """The first two lines of a Markdown table."""
    return "| " + " | ".join(names) + " |\n|" + "---|" * len(names)


def table_row(*cells: object) -> str:
    """One line of a Markdown table (printed as soon as it is measured, so that a run cut off keeps it)."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def table(rows: Sequence[Sequence[object]], header: Sequence[str]) -> str:
    """A whole Markdown table."""
    return "\n".join([table_header(*header), *(table_row(*row) for row in rows)])


def machine_line() -> str:
    """What the numbers below it were measured on: host, CPU cores, jax's devices."""
    m = machine()
    return f"machine: {m['host']}, {m['cpus']} CPUs, jax devices: {m['jax_devices']}"


# Reading jax.profiler traces.
SCOPES = ("augment", "loss", "optimizer", "encoder", "decoder", "heads")
# `name = shape opcode(...)`, where the shape may be a tuple with spaces: `(bf16[2,3]{1,0}, u8[0]{0})`.
INSTRUCTION = re.compile(r"^\s*(?:ROOT\s+)?%?([\w.\-]+)\s*=\s*(?:\([^=]*?\)|\S+)\s+([\w\-]+)\(")


@dataclass(frozen=True)
class Event:
    """One event of the trace: a kernel or copy on a device stream (or, on the CPU, a host event)."""
    name: str        # kernel or event name as recorded
    hlo_op: str      # the HLO instruction it ran for ('' for kernels launched outside XLA, e.g. Warp's)
    hlo_module: str  # the HLO module ('' likewise)
    seconds: float
    start_ns: int


@contextlib.contextmanager
def traced() -> Iterator[list[tuple[str, list[Event]]]]:
    """Record a `jax.profiler` trace of the block; afterwards the yielded list holds, per plane of the trace
    ('/device:GPU:0', '/host:CPU', ...), its events."""
    planes: list[tuple[str, list[Event]]] = []
    with tempfile.TemporaryDirectory() as trace_dir:
        jax.profiler.start_trace(trace_dir)
        try:
            yield planes
        finally:
            jax.profiler.stop_trace()
        planes.extend(read_trace(trace_dir))


def read_trace(trace_dir: str) -> list[tuple[str, list[Event]]]:
    """[(plane name, its events)] of the newest trace under `trace_dir`."""
    path = sorted(glob.glob(f"{trace_dir}/**/*.xplane.pb", recursive=True))[-1]
    planes = []
    for plane in ProfileData.from_file(path).planes:
        if not plane.name.startswith(("/device:", "/host:")):
            continue
        events = []
        for line in plane.lines:
            for ev in line.events:
                stats = dict(iter(ev.stats))
                events.append(Event(ev.name, str(stats.get("hlo_op", "")), str(stats.get("hlo_module", "")),
                                    ev.duration_ns * 1e-9, int(ev.start_ns)))
        planes.append((plane.name, events))
    return planes


def device_events(planes: list[tuple[str, list[Event]]]) -> list[Event]:
    """Every event on a device plane (GPU streams: kernels, memcpys)."""
    return [ev for name, events in planes if name.startswith("/device:") for ev in events]


def xla_op_events(planes: list[tuple[str, list[Event]]], module: str) -> list[Event]:
    """Events that ran an HLO op of a module whose name contains `module`: on a device's streams, or on the
    CPU backend (no device plane holds any) the host events that name an op."""
    def of(events: list[Event]) -> list[Event]:
        return [ev for ev in events if ev.hlo_op and module in ev.hlo_module]

    on_device = of(device_events(planes))
    return on_device or of([ev for name, events in planes if name.startswith("/host:") for ev in events])


def busy_seconds(events: list[Event]) -> float:
    """Seconds in which at least one of `events` ran (overlapping events counted once)."""
    spans = sorted((ev.start_ns, ev.start_ns + int(ev.seconds * 1e9)) for ev in events)
    total, end = 0, None
    for start, stop in spans:
        if end is None or start > end:
            total += stop - start
            end = stop
        elif stop > end:
            total += stop - end
            end = stop
    return total * 1e-9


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
    """(part of the network, 'forward' | 'backward' | 'update') of an op from its source op_name."""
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
