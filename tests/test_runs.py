"""Run directories' records: the provenance names the processor and its vector extensions (XLA compiles
for them, so floats can differ between processors)."""

import json
import pathlib

from research.provenance import provenance
from research.runs import trained_card, trained_on


def test_provenance_records_the_cpu_model(tmp_path):
    machine = provenance()["machine"]
    cpuinfo = pathlib.Path("/proc/cpuinfo")
    names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
             if line.startswith("model name")] if cpuinfo.exists() else []
    assert machine["cpu_model"] and machine["cpu_model"] == (names[0] if names else machine["cpu_model"])
    assert machine["cpu_vector_extensions"]  # e.g. 'fma sse4_1 sse4_2 avx avx2': what XLA compiles for
    (tmp_path / "train_provenance.json").write_text(json.dumps(provenance()))
    assert f"({machine['cpu_model']})" in trained_on(tmp_path)


def test_the_card_of_a_training_is_its_accelerator_or_its_cpus(tmp_path):
    record = provenance()
    for devices, card in (("cpu", f"{record['machine']['cpus']} CPUs ({record['machine']['cpu_model']})"),
                          ("NVIDIA H100 80GB HBM3", "NVIDIA H100 80GB HBM3")):
        record["machine"]["jax_devices"] = devices
        (tmp_path / "train_provenance.json").write_text(json.dumps(record))
        assert trained_card(tmp_path) == card
    assert trained_card(tmp_path / "no_run") == ""
