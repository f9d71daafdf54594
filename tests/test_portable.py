"""A trained network travels as one file and comes back as the same function (research/train/portable.py)."""

import os
import pathlib
import shutil

import numpy as np
import pytest
from flax import nnx

from research import files
from research.config import load_config, to_yaml
from research.model import registry
from research.model.config import TINY
from research.train.checkpoints import CheckpointError, save_best
from research.train.portable import NetworkFileError, export_network, import_network
from research.train.predictor import Predictor


def initialised_run(run_dir, *overrides):
    """A run directory holding an initialised (untrained) tiny network as its best checkpoint."""
    config = load_config(None, ["scene.image_scale=0.125", *TINY, *overrides])
    run_dir.mkdir(parents=True)
    files.write_text(run_dir / "config.yaml", to_yaml(config))
    net = registry.build(config.model, (60, 80), registry.init_rngs(3), fovea=config.scene.fovea.size > 0)
    save_best(run_dir, nnx.state(net, nnx.Param), {"epoch": 2, "step": 10, "best_score": 1.5, "image_shape": [60, 80]})
    return config


def outputs(run_dir, seed=1):
    rng = np.random.default_rng(seed)
    head, torso = (rng.integers(0, 256, (3, 60, 80, 3), dtype=np.uint8) for _ in range(2))
    return Predictor.load(run_dir).predict_full(head, torso, rng.uniform(-0.3, 0.3, (3, 2)))


@pytest.mark.parametrize("dtype", ["bfloat16", "float32"])
def test_a_network_comes_back_as_the_same_function(tmp_path, dtype):
    """Exported and imported into another run directory, the network's every output is bit-identical, and the
    file is the size of its float32 parameters."""
    initialised_run(tmp_path / "a", "model.name=det_mph", f"model.compute_dtype={dtype}")
    meta = export_network(tmp_path / "a", tmp_path / "net.npz")
    assert meta["epoch"] == 2 and not (tmp_path / "net.npz.partial").exists()
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "config.yaml").write_text((tmp_path / "a" / "config.yaml").read_text())
    assert import_network(tmp_path / "net.npz", tmp_path / "b") == meta
    before, after = outputs(tmp_path / "a"), outputs(tmp_path / "b")
    for key in before:
        np.testing.assert_array_equal(before[key], after[key])
    float32_bytes = sum(p.nbytes for p in Predictor.load(tmp_path / "a")._forward.args[0])
    assert float32_bytes < (tmp_path / "net.npz").stat().st_size < float32_bytes + 200_000  # + keys and meta


def test_a_file_of_another_network_or_a_damaged_file_is_refused_and_nothing_is_written(tmp_path):
    initialised_run(tmp_path / "mph", "model.name=det_mph")
    export_network(tmp_path / "mph", tmp_path / "mph.npz")
    (tmp_path / "sph").mkdir()
    files.write_text(tmp_path / "sph" / "config.yaml", to_yaml(load_config(None, ["model.name=det_sph", *TINY])))
    with pytest.raises(NetworkFileError, match="holds a 'det_mph' network.*builds 'det_sph'"):
        import_network(tmp_path / "mph.npz", tmp_path / "sph")
    (tmp_path / "broken.npz").write_bytes((tmp_path / "mph.npz").read_bytes()[:5000])
    with pytest.raises(NetworkFileError, match="not a network file"):
        import_network(tmp_path / "broken.npz", tmp_path / "sph")
    assert not (tmp_path / "sph" / "checkpoints").exists()
    with pytest.raises(CheckpointError, match="already holds a best checkpoint"):
        import_network(tmp_path / "mph.npz", tmp_path / "mph")


def test_collect_joins_a_networks_parts_over_two_calls_and_puts_it_back_into_its_run(tmp_path):
    """Parts of a network (as campaign.sh splits them) come back over two calls: after the first, collect waits;
    after the second, the network is checked, kept whole and restored into its collected run directory, the same
    function as the one exported."""
    import hashlib
    import subprocess
    import sys
    import tarfile

    root = pathlib.Path(__file__).resolve().parent.parent
    initialised_run(tmp_path / "made" / "demo-det_mph", "model.name=det_mph")
    export_network(tmp_path / "made" / "demo-det_mph", tmp_path / "demo-det_mph.npz")
    data = (tmp_path / "demo-det_mph.npz").read_bytes()
    calls = [tmp_path / "call1", tmp_path / "call2"]
    for call in calls:
        call.mkdir()
        with tarfile.open(call / "campaign.tar.gz", "w:gz") as tar:
            tar.add(tmp_path / "made" / "demo-det_mph" / "config.yaml", arcname="demo-det_mph/config.yaml")
    half = len(data) // 2
    (calls[0] / "demo-det_mph.npz.sha256").write_text(f"{hashlib.sha256(data).hexdigest()}  demo-det_mph.npz  2\n")
    (calls[0] / "demo-det_mph.npz.part00").write_bytes(data[:half])
    (calls[1] / "demo-det_mph.npz.part01").write_bytes(data[half:])

    def collect(call):
        return subprocess.run([sys.executable, str(root / "experiments" / "gpu" / "collect.py"),
                               str(call / "campaign.tar.gz"), "--run-root", str(tmp_path / "runs"),
                               "--networks", str(tmp_path / "networks")], capture_output=True, text=True,
                              timeout=300, cwd=tmp_path)

    first = collect(calls[0])
    assert first.returncode == 0, first.stderr
    assert "1 of 2 parts here" in first.stdout and not (tmp_path / "runs" / "demo-det_mph" / "checkpoints").exists()
    second = collect(calls[1])
    assert second.returncode == 0, second.stderr
    assert (tmp_path / "networks" / "demo-det_mph.npz").read_bytes() == data
    assert not list((tmp_path / "networks").glob("*.part*"))
    before, after = outputs(tmp_path / "made" / "demo-det_mph"), outputs(tmp_path / "runs" / "demo-det_mph")
    for key in before:
        np.testing.assert_array_equal(before[key], after[key])


def test_staged_networks_go_up_piece_by_piece_and_land_trained_in_the_runs_folder(tmp_path):
    """stage_networks.py splits a run's network and small files into stages; network_stage.sh, run from each stage
    in turn on the (stand-in) device, waits until the last, then puts the run into runs/ with its network, the
    same function as the one staged; a corrupt piece is refused."""
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parent.parent
    run = tmp_path / "made" / "demo-det_mph"
    initialised_run(run, "model.name=det_mph")
    (run / "train_done.json").write_text('{"config_key": "k"}')
    made = subprocess.run([sys.executable, str(root / "experiments" / "gpu" / "stage_networks.py"), str(run),
                           "--networks", str(tmp_path / "networks"), "--out", str(tmp_path / "stages"),
                           "--piece-bytes", "150000"], capture_output=True, text=True, timeout=300, cwd=root)
    assert made.returncode == 0, made.stderr
    stages = sorted((tmp_path / "stages").iterdir(), key=lambda d: int(d.name[5:]))
    assert len(stages) >= 2
    device = tmp_path / "device"
    (device / "experiments" / "gpu").mkdir(parents=True)
    (device / "experiments" / "gpu" / "env.sh").write_text("")
    shutil.copy(root / "experiments" / "network_file.py", device / "experiments")
    (tmp_path / "site").mkdir()
    (tmp_path / "site" / ".ready").write_text("")
    env = {**os.environ, "NETSTAGE": str(tmp_path / "waiting"), "SITE": str(tmp_path / "site"),
           "PATH": f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}"}

    def stage(folder):
        return subprocess.run(["bash", str(folder / "stage.sh")], cwd=device, env=env, capture_output=True,
                              text=True, timeout=300)

    first = stage(stages[0])
    assert first.returncode == 0 and f"1 of {len(stages)} pieces" in first.stdout, first.stderr
    for folder in stages[1:]:
        done = stage(folder)
        assert done.returncode == 0, done.stderr
    landed = device / "runs" / "demo-det_mph"
    assert (landed / "train_done.json").read_text() == '{"config_key": "k"}'
    before, after = outputs(run), outputs(landed)
    for key in before:
        np.testing.assert_array_equal(before[key], after[key])
    (tmp_path / "waiting" / "payload.tar.part00").write_bytes(b"corrupt")
    refused = stage(stages[-1])
    assert refused.returncode == 1 and "do not match MANIFEST" in refused.stderr
