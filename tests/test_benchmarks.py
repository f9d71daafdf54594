"""experiments/benchmarks/: every script imports (only `common`, beside it, and the library), and the shared
trace reading attributes kernels as the profiles' tables say."""

import importlib
import pathlib

import numpy as np
import pytest

FOLDER = pathlib.Path(__file__).resolve().parent.parent / "experiments" / "benchmarks"
SCRIPTS = sorted(p.stem for p in FOLDER.glob("*.py") if p.stem != "common")


@pytest.fixture
def benchmarks(monkeypatch):
    """Import a module of experiments/benchmarks/ as its scripts see each other (their folder on sys.path)."""
    monkeypatch.syspath_prepend(str(FOLDER))
    return importlib.import_module


def test_the_benchmarks_folder_holds_the_scripts_it_documents():
    readme = (FOLDER / "README.md").read_text()
    jobs = FOLDER.parent
    assert SCRIPTS and not [p.name for pattern in ("bench_*.py", "profile_*.py") for p in jobs.glob(pattern)]
    for name in SCRIPTS:
        assert f"experiments/benchmarks/{name}.py" in readme, name


@pytest.mark.parametrize("name", SCRIPTS)
def test_every_script_imports_and_its_docstring_gives_its_command(benchmarks, name):
    module = benchmarks(name)
    assert callable(module.main) and f"python experiments/benchmarks/{name}.py" in module.__doc__


def test_busy_seconds_counts_overlapping_kernels_once(benchmarks):
    common = benchmarks("common")
    ev = lambda start_ms, ms: common.Event("k", "", "", ms * 1e-3, int(start_ms * 1e6))  # noqa: E731
    # [0, 2] and [1, 3] overlap (3 ms together), [2.5, 2.8] lies inside them, [5, 6] is apart: 4 ms busy.
    events = [ev(1, 2), ev(0, 2), ev(2.5, 0.3), ev(5, 1)]
    assert common.busy_seconds(events) == pytest.approx(4e-3)
    assert common.busy_seconds([]) == 0


def test_hlo_index_reads_kinds_and_source_ops_of_compiled_instructions(benchmarks):
    common = benchmarks("common")
    text = "\n".join([
        '  %fusion.3 = bf16[8,60,80,64]{3,2,1,0} fusion(%p0, %p1), kind=kLoop, calls=%fused_computation.3, '
        'metadata={op_name="jit(train)/jvp(backbone_head)/stem/max_pool"}',
        '  %cudnn-conv.1 = (bf16[8,30,40,64]{3,2,1,0}, u8[0]{0}) custom-call(%a, %b), '
        'custom_call_target="__cudnn$convForward", metadata={op_name="jit(train)/backbone_torso/stage2/conv"}',
        "  ROOT %tuple.9 = (f32[], f32[3]{0}) tuple(%x, %y)",
        "HloModule jit_train, entry_computation_layout={()->f32[]}",
    ])
    index = common.hlo_index(text)
    assert index["fusion.3"] == ("fusion loop", "jit(train)/jvp(backbone_head)/stem/max_pool")
    assert index["cudnn-conv.1"] == ("custom-call __cudnn$convForward", "jit(train)/backbone_torso/stage2/conv")
    assert index["tuple.9"] == ("tuple", "")
    assert len(index) == 3


@pytest.mark.parametrize("op_name, part", [
    ("jit(train)/jvp(backbone_head)/stem/conv", ("backbone_head/stem", "forward")),
    ("jit(train)/transpose(jvp(backbone_torso))/stage3/conv", ("backbone_torso/stage3", "backward")),
    ("jit(train)/transpose(jvp(encoder))/layer0/dot_general", ("encoder", "backward")),
    ("jit(train)/optimizer/adamw/mul", ("optimizer", "update")),
    ("jit(forward)/heads/dense", ("heads", "forward")),
    ("jit(train)/convert_element_type", ("other", "forward")),
])
def test_part_of_names_the_network_part_and_direction(benchmarks, op_name, part):
    assert benchmarks("common").part_of(op_name) == part


def test_tables_and_random_batches(benchmarks):
    common = benchmarks("common")
    assert common.table([("a", 1), ("b", 2.5)], ("name", "value")) == \
        "| name | value |\n|---|---|\n| a | 1 |\n| b | 2.5 |"
    batch = common.random_batch(3, (6, 8), np.random.default_rng(0))
    assert batch["head"].shape == batch["torso"].shape == (3, 6, 8, 3) and batch["head"].dtype == np.uint8
    assert batch["head_angles"].shape == (3, 2) and batch["label"].shape == (3, 3) and batch["weight"].sum() == 3
    again = common.random_batch(3, (6, 8), np.random.default_rng(0))
    assert all(np.array_equal(batch[k], again[k]) for k in batch)


def test_determinism_flags_are_written_as_xla_reads_them(benchmarks):
    flags = benchmarks("bench_determinism").xla_flags
    assert flags("none") == ""
    assert flags("xla_gpu_deterministic_ops=true") == "--xla_gpu_deterministic_ops=true"
    assert flags("a=1, b=2") == "--a=1 --b=2"
