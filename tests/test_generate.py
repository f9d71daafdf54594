"""Generated measurement groups: labels equal the nominal kinematics, same seed same bytes, clean splits,
every image shows both the tool tip and the screw, and the host and device executors keep the same points."""

import pathlib
import tempfile

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from research.sim import world

from research.config import Config, load_config
from research.data import generate as writer
from research.data.dataset import Dataset
from research.data.device import DeviceExecutor, shared_executor
from research.data.host import HostExecutor
from research.data.plan import Plan
from research.data.schema import is_benchmark

TINY = ["data.groups=6", "data.points_min=3", "data.points_max=4", "data.batch_groups=3",
        "data.val_fraction=0.2", "data.test_fraction=0.2", "scene.image_scale=0.125"]


def generate(config: Config, path: pathlib.Path, **kwargs) -> pathlib.Path:
    return writer.generate(config.scene, config.data, config.seed, path, progress=False, **kwargs)


@pytest.fixture(scope="module")
def dataset_pair(tmp_path_factory):
    root = tmp_path_factory.mktemp("gen")
    config = load_config(overrides=TINY)
    a = generate(config, root / "a.h5")
    b = generate(config, root / "b.h5")
    return Dataset.open(a), Dataset.open(b)


def test_same_seed_gives_byte_identical_arrays(dataset_pair):
    a, b = dataset_pair
    for name in ("images/head", "images/torso", "label", "q_arm", "true_offset", "head_angles"):
        assert a.array(name).tobytes() == b.array(name).tobytes(), name


def _labels_recomputed_with_pinocchio(ds: Dataset) -> np.ndarray:
    """ee(q_arm) - ee(q_arm_bench) of every sample, from the file's own nominal MJCF with pinocchio."""
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "nominal.xml"
        path.write_text(str(ds.attrs["nominal_mjcf"]))
        model = pin.buildModelFromMJCF(str(path))
    data = model.createData()
    frame = model.getFrameId(str(ds.attrs["ee_frame"]))
    arm = [model.joints[model.getJointId(f"r_{p}")].idx_q for p in
           ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "wrist_roll")]

    def ee(q_arm):
        q = pin.neutral(model)
        q[arm] = q_arm
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[frame].translation.copy()

    return np.array([ee(a) - ee(b) for a, b in zip(ds.array("q_arm"), ds.array("q_arm_bench"))])


def test_label_recomputed_with_pinocchio_from_the_stored_model(dataset_pair):
    ds, _ = dataset_pair
    assert np.abs(_labels_recomputed_with_pinocchio(ds) - ds.array("label")).max() < 1e-6


def test_the_benchmarks_are_the_samples_with_a_zero_label(dataset_pair):
    """`schema.is_benchmark` (label exactly 0) picks each group's benchmark, the sample whose joints are its
    benchmark's readings, and nothing else: at most one per group, and most groups have theirs."""
    ds, _ = dataset_pair
    bench = is_benchmark(ds.array("label"))
    assert np.array_equal(bench, np.all(ds.array("q_arm") == ds.array("q_arm_bench"), axis=1))
    per_group = np.bincount(ds.array("group")[bench], minlength=ds.array("group").max() + 1)
    assert per_group.max() == 1 and per_group.sum() >= len(per_group) // 2


def test_groups_never_cross_splits_and_points_per_group(dataset_pair):
    ds, _ = dataset_pair
    group, split = ds.array("group"), ds.array("split")
    for g in np.unique(group):
        assert len(np.unique(split[group == g])) == 1
    assert set(np.unique(split)) == {0, 1, 2}


def test_labels_track_the_truth_and_span_the_bands(dataset_pair):
    ds, _ = dataset_pair
    label, truth = ds.array("label"), ds.array("true_offset")
    err = np.linalg.norm(label - truth, axis=1)
    assert np.median(err) < 3e-3  # calibration leaves millimetres at most, not centimetres
    assert np.linalg.norm(label, axis=1).max() > 0.03


def test_every_image_shows_tip_and_screw():
    """Re-render the kept points with segmentation: the blade and the target screw's head are seen by both
    cameras in every sample (the generator keeps only points whose tip and slot project into both views)."""
    host = HostExecutor(Plan(*_sections(load_config(overrides=TINY))))
    try:
        for index, samples in enumerate(host.groups(0, 2)):
            _assert_blade_and_head_seen(host.plan, index, samples["q_true"])
    finally:
        host.close()


def _sections(config: Config) -> tuple:
    return config.scene, config.data, config.seed


def _assert_blade_and_head_seen(plan: Plan, index: int, q_trues: np.ndarray) -> None:
    """Group `index` of `plan` kept samples, and at each of their true joint vectors `q_trues` (N, nq) both
    cameras' segmentation (classic renderer, the group's world) shows the blade and the target screw's head."""
    from research.sim import render

    draw = plan.draw(index)
    assert len(q_trues) > 0, f"group {index} kept no sample: nothing to check"
    model = plan.group_model(draw)
    blade = model.geom("blade").id
    head = {model.geom(n).id for n in (f"head_M{draw.screw}", f"half_head_M{draw.screw}_a")}
    with render.ClassicRenderer(model) as renderer:
        data = mujoco.MjData(model)
        for q in q_trues:
            data.qpos[:] = q
            for cam in world.CAMERAS:
                seen = set(np.unique(renderer.segment(data, cam)))
                assert blade in seen and head & seen, (cam, index)


def test_warp_renderer_sees_the_same_samples(dataset_pair, tmp_path):
    """The MJX Warp batch path (chunks of 5 worlds, the last padded) yields the classic path's samples: the
    same labels and joints, and images of the same scene (Warp's shading differs, so images correlate)."""
    classic, _ = dataset_pair
    warp = Dataset.open(generate(load_config(overrides=[*TINY, "data.renderer=warp", "data.render_batch=5"]),
                                 tmp_path / "warp.h5"))
    for name in ("label", "q_arm", "true_offset", "head_angles", "group"):
        assert np.array_equal(classic.array(name), warp.array(name)), name
    for camera in ("head", "torso"):
        a = classic.array(f"images/{camera}").astype(float).mean(-1).reshape(len(warp), -1)
        b = warp.array(f"images/{camera}").astype(float).mean(-1).reshape(len(warp), -1)
        corr = [np.corrcoef(x, y)[0, 1] for x, y in zip(a, b)]
        print(f"{camera}: classic vs Warp grey-level correlation min {min(corr):.2f}, median {np.median(corr):.2f}")
        assert min(corr) > 0.5


FOUR_DEVICES = """
from research.env import configure
configure(host_devices=4)
import jax
assert jax.local_device_count() == 4, jax.devices()
from research.config import load_config
from research.data.generate import generate
config = load_config(overrides={overrides!r})
generate(config.scene, config.data, config.seed, {path!r}, progress=False)
"""


def test_four_devices_generate_the_one_device_dataset(dataset_pair, tmp_path):
    """The batched IK split over 4 (forced host) devices gives the same dataset: every quantised or
    planned array bit-identical; the float IK solution can differ in rounding (XLA compiles each shard
    size on its own), which moves the true offset by < 1e-6 m and a rare pixel by a grey level or two."""
    import subprocess
    import sys
    import textwrap

    path = tmp_path / "four.h5"
    code = textwrap.dedent(FOUR_DEVICES.format(overrides=TINY, path=str(path)))
    result = subprocess.run([sys.executable, "-c", code], cwd=pathlib.Path(__file__).parents[1],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    one, four = dataset_pair[0], Dataset.open(path)
    for name in ("label", "q_arm", "q_arm_bench", "head_angles", "group", "screw", "split"):
        assert np.array_equal(one.array(name), four.array(name)), name
    np.testing.assert_allclose(four.array("true_offset"), one.array("true_offset"), rtol=0, atol=1e-6)
    for camera in ("head", "torso"):
        diff = np.abs(one.array(f"images/{camera}").astype(int) - four.array(f"images/{camera}").astype(int))
        assert diff.max() <= 2 and np.mean(diff > 0) < 1e-3, camera


def test_two_worker_processes_write_the_one_process_file(dataset_pair, tmp_path):
    """`data.workers` changes who generates each batch of groups, not what is written."""
    path = generate(load_config(overrides=[*TINY, "data.workers=2"]), tmp_path / "two.h5")
    one, two = dataset_pair[0], Dataset.open(path)
    for name in ("label", "q_arm", "q_arm_bench", "head_angles", "true_offset", "group", "screw", "split",
                 "images/head", "images/torso"):
        assert np.array_equal(one.array(name), two.array(name)), name


def test_ik_batch_compiles_one_ik_program_and_moves_only_float_rounding(dataset_pair, monkeypatch):
    """`data.ik_batch` solves every IK target in calls of one size (one compiled program over every round and
    batch). The float32 solutions differ with the call's size only in rounding: the same groups keep the same
    points, encoders read at most one step apart and the true offsets agree to 1e-6 m."""
    host = HostExecutor(Plan(*_sections(load_config(overrides=[*TINY, "data.ik_batch=2"]))))
    calls, solve = [], host.ik._solve  # the jitted solver, shared by the process's plans of this world

    def recorded(*args):
        calls.append([(a.shape, a.dtype) for a in args])
        return solve(*args)

    monkeypatch.setattr(host.ik, "_solve", recorded)
    try:
        groups = host.groups(0, 3) + host.groups(3, 6)
    finally:
        host.close()
    assert len(calls) > 2 and all(call == calls[0] for call in calls)  # one signature: one compiled program
    assert calls[0][0][0] == (2, host.plan.model.nq)  # of data.ik_batch targets
    one = dataset_pair[0]
    assert np.array_equal(np.concatenate([g["group"] for g in groups]), one.array("group"))
    step = 2 * np.pi / 2 ** load_config(overrides=TINY).scene.encoder_bits
    q_arm = np.concatenate([g["q_arm"] for g in groups])
    assert np.abs(q_arm - one.array("q_arm")).max() <= 1.01 * step
    true_offset = np.concatenate([g["true_offset"] for g in groups])
    np.testing.assert_allclose(true_offset, one.array("true_offset"), rtol=0, atol=1e-6)


def test_beside_head_points_go_below_the_slot_plane_but_never_into_the_screw_or_plate(tmp_path):
    config = load_config(overrides=TINY + ["data.points_min=15", "data.points_max=20", "data.beyond_fraction=0",
                                           "data.band_edges=[0.0,0.016]", "data.beside_head=true"])
    ds = Dataset.open(generate(config, tmp_path / "beside.h5"))
    true = ds.array("true_offset")
    head = [world.ISO1207[int(s)] for s in ds.array("screw")]
    height, radius = np.array([h.k for h in head]), np.array([h.dk / 2 for h in head])
    slot_depth = np.array([h.t for h in head])
    below = true[:, 2] < 0
    assert below.sum() >= 5  # ~14% of the 0-16 mm points lie in the zone beside the head
    assert (true[:, 2] > -height).all()  # never into the plate the head stands on
    beneath_slot = true[:, 2] < -slot_depth  # deeper than the slot: only beside the head, not inside it
    assert (np.linalg.norm(true[beneath_slot, :2], axis=1) > radius[beneath_slot]).all()


DEVICE = [*TINY, "data.renderer=warp", "data.pipeline=device", "data.render_batch=8"]


@pytest.fixture(scope="module")
def device_dataset(tmp_path_factory):
    return Dataset.open(generate(load_config(overrides=DEVICE), tmp_path_factory.mktemp("dev") / "d.h5"))


@pytest.fixture(scope="module")
def device_executor():
    return shared_executor(*_sections(load_config(overrides=DEVICE)))  # the one that made device_dataset


def test_host_and_device_executors_keep_the_same_points(device_executor):
    """One plan, both executors, the same groups: the same samples per group (benchmark and points, in order)
    with the same joints, and labels, true offsets and readings equal to float32 (float64 MuJoCo against
    float32 JAX); only the images' noise generator differs, so their views are of the same scene."""
    on_host, on_device = _both_executors(device_executor, 3)
    assert sum(len(g["label"]) for g in on_host) > 3  # points kept beside the benchmarks
    _assert_same_samples(on_host, on_device)


def test_host_and_device_executors_keep_the_same_points_beside_the_head():
    """With `data.beside_head` both executors reject the candidates whose tool would be inside the screw or the
    fixture (the device one by the same host contact query) and keep the same points; within 4 mm of the slot
    that check decides which candidates are kept (without it the device executor keeps others)."""
    config = load_config(overrides=[*DEVICE, "data.band_edges=[0.0,0.004]", "data.beyond_fraction=0",
                                    "data.max_distance=0.004", "data.beside_head=true"])
    executor = shared_executor(*_sections(config))
    on_host, on_device = _both_executors(executor, 6)
    _assert_same_samples(on_host, on_device)
    clearance, executor.clearance = executor.clearance, None
    try:
        unchecked = _batches(executor, 6)
    finally:
        executor.clearance = clearance
    assert any(len(a["q_true"]) != len(b["q_true"]) or not np.allclose(a["q_true"], b["q_true"])
               for a, b in zip(on_device, unchecked))


def _both_executors(device_executor: DeviceExecutor, groups: int) -> tuple[list[dict], list[dict]]:
    """Groups 0..groups-1 of the device executor's plan, made by a host executor and by it."""
    host = HostExecutor(device_executor.plan)
    try:
        on_host = _batches(host, groups)
    finally:
        host.close()
    return on_host, _batches(device_executor, groups)


def _batches(executor: HostExecutor | DeviceExecutor, groups: int) -> list[dict]:
    """Groups 0..groups-1 of the executor's plan, in batches of data.batch_groups."""
    size = executor.plan.data.batch_groups
    return [g for a in range(0, groups, size) for g in executor.groups(a, min(groups, a + size))]


def _assert_same_samples(on_host: list[dict], on_device: list[dict]) -> None:
    for a, b in zip(on_host, on_device, strict=True):
        for name in ("group", "screw", "split"):
            assert np.array_equal(a[name], b[name]), name
        np.testing.assert_allclose(b["q_true"], a["q_true"], rtol=0, atol=2e-6)  # the same candidates
        for name in ("label", "true_offset", "q_arm", "q_arm_bench", "head_angles"):
            np.testing.assert_allclose(b[name], a[name], rtol=0, atol=1e-6, err_msg=name)
        for camera in ("head", "torso"):
            x, y = (g[f"images/{camera}"].astype(float).mean(-1).reshape(len(a["label"]), -1) for g in (a, b))
            assert min(np.corrcoef(u, v)[0, 1] for u, v in zip(x, y)) > 0.9, camera


def test_device_pipeline_labels_equal_the_stored_models_kinematics(device_dataset):
    assert np.abs(_labels_recomputed_with_pinocchio(device_dataset) - device_dataset.array("label")).max() < 1e-6


def test_device_pipeline_same_seed_same_bytes(device_dataset, device_executor):
    """A second executor of the same config (compiled anew) makes the file's first batch byte for byte."""
    batch = device_executor.groups(0, 3)
    n = sum(len(samples["label"]) for samples in batch)
    for name in ("images/head", "images/torso", "label", "q_arm", "true_offset", "head_angles"):
        again = np.concatenate([samples[name] for samples in batch]).astype(device_dataset.array(name).dtype)
        assert again.tobytes() == device_dataset.array(name)[:n].tobytes(), name


def test_device_pipeline_images_show_tip_and_screw(device_executor):
    """Segmentation re-renders (classic) of the device executor's kept joints: blade and target head in both views."""
    for index, samples in enumerate(device_executor.groups(0, 2)):
        _assert_blade_and_head_seen(device_executor.plan, index, samples["q_true"])


def test_device_pipeline_compiles_only_in_its_first_batch(device_executor):
    """Every shape of a batch is fixed (buffers, padding to the batch's capacity), so the next batch, with other
    sample counts, runs without compiling anything: on a GPU a compile per batch would cost more than the batch."""
    import jax.monitoring

    device_executor.samples(0, 3)  # compiles, unless an earlier test did
    compiles, listening = [], [True]
    jax.monitoring.register_event_duration_secs_listener(
        lambda event, seconds, **_: listening[0] and "backend_compile" in event and compiles.append(event))
    try:
        batch = device_executor.samples(3, 6)
    finally:
        listening[0] = False  # jax keeps listeners for the process
    assert sum(batch.group_sizes) > 0 and compiles == []


def test_device_pipeline_refuses_the_classic_renderer():
    from research.config import ConfigError

    with pytest.raises(ConfigError, match="data.renderer"):
        load_config(overrides=[*DEVICE, "data.renderer=classic"])


def test_a_file_of_some_splits_holds_those_groups_of_the_whole_file(dataset_pair, tmp_path):
    """data.splits=[val,test] (a file for online training) holds the whole file's val and test groups and
    nothing else: the same groups, screws and splits, the same draws (joint readings within the IK's float32
    rounding, an encoder step), and its own dataset key."""
    from research import pipeline

    whole = dataset_pair[0]
    config = load_config(overrides=[*TINY, "data.splits=[val,test]"])
    assert pipeline.dataset_key(config) != pipeline.dataset_key(load_config(overrides=TINY))
    part = Dataset.open(generate(config, tmp_path / "part.h5"))
    held = np.isin(whole.array("split"), [1, 2])
    assert 0 < held.sum() < len(held) and part.attrs["groups_total"] == len(np.unique(whole.array("group")[held]))
    for name in ("group", "screw", "split"):
        assert np.array_equal(part.array(name), whole.array(name)[held]), name
    step = 2 * np.pi / 2 ** config.scene.encoder_bits
    assert np.abs(part.array("q_arm_bench") - whole.array("q_arm_bench")[held]).max() <= 1.01 * step
    assert np.abs(part.array("label") - whole.array("label")[held]).max() < 1e-3


def test_a_training_on_a_file_without_training_groups_is_refused_by_its_key():
    from research.config import ConfigError
    from research.train.trainer import steps_per_epoch

    config = load_config(overrides=[*TINY, "data.splits=[val,test]", "train.source=file"])
    with pytest.raises(ConfigError, match="data.splits.*without training groups.*train online"):
        steps_per_epoch(config, None)
    with pytest.raises(ConfigError, match="data.splits"):
        load_config(overrides=[*TINY, "data.splits=[val,val]"])
