"""Reading `jax.profiler` traces: which kernels ran on the device, for how long, and where in the network
their source was (through the compiled HLO's op metadata and the model's `jax.named_scope`s). Used by
`profile_train_step.py`, `profile_inference.py` and `profile_device_samples.py`."""

import contextlib
import glob
import re
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass

import jax
from jax.profiler import ProfileData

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


def table(rows: list[tuple], header: tuple[str, ...]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
