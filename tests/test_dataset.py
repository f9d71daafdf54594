"""The dataset file: atomic writes, resume, schema checks with clear errors, seeded batches."""

import h5py
import numpy as np
import pytest

from research.data.dataset import (Dataset, DatasetError, DatasetWriteError, DatasetWriter, filter_ids, partial_path,
                                   read_rows)
from synthetic import write_synthetic


def test_synthetic_round_trip_and_splits(tmp_path):
    path = write_synthetic(tmp_path / "d.h5", groups=5, points=6, seed=1)
    ds = Dataset.open(path)
    assert ds.image_shape == (24, 32) and len(ds) == 30
    groups = ds.array("group")
    for a, b in (("train", "val"), ("train", "test"), ("val", "test")):
        assert not set(groups[ds.indices(a)]) & set(groups[ds.indices(b)])
    batch = next(ds.batches("train", 4, seed=0, epoch=0))
    assert batch["head"].shape == (4, 24, 32, 3) and batch["head"].dtype == np.uint8
    assert batch["label"].shape == (4, 3) and batch["head_angles"].shape == (4, 2)


def test_batches_are_a_function_of_seed_and_epoch(tmp_path):
    ds = Dataset.open(write_synthetic(tmp_path / "d.h5", groups=6, points=8))
    first = [b["label"] for b in ds.batches("train", 5, seed=3, epoch=2)]
    again = [b["label"] for b in ds.batches("train", 5, seed=3, epoch=2)]
    other = [b["label"] for b in ds.batches("train", 5, seed=3, epoch=3)]
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
    assert not all(np.array_equal(a, b) for a, b in zip(first, other))


def test_same_seed_gives_byte_identical_file_contents(tmp_path):
    a = Dataset.open(write_synthetic(tmp_path / "a.h5", seed=4))
    b = Dataset.open(write_synthetic(tmp_path / "b.h5", seed=4))
    for name in ("images/head", "label", "q_arm"):
        assert a.array(name).tobytes() == b.array(name).tobytes()


def test_missing_file_names_the_path(tmp_path):
    with pytest.raises(DatasetError, match="not found"):
        Dataset.open(tmp_path / "nope.h5")


def test_foreign_and_truncated_files_are_refused(tmp_path):
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(DatasetError, match="not a dataset of this project"):
        Dataset.open(foreign)
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not hdf5 at all")
    with pytest.raises(DatasetError, match="not a readable HDF5"):
        Dataset.open(garbage)
    path = write_synthetic(tmp_path / "t.h5")
    with h5py.File(path, "a") as f:
        f["label"].resize(3, axis=0)
    with pytest.raises(DatasetError, match="'label' has 3 rows"):
        Dataset.open(path)


def test_interrupted_writer_leaves_no_whole_looking_file_and_resumes(tmp_path):
    path = tmp_path / "r.h5"
    attrs = {"config_yaml": "", "seed": 0, "provenance_json": "{}", "nominal_mjcf": "", "ee_frame": "ee",
             "preprocessing": "", "groups_total": 2}
    group = {"images/head": np.zeros((3, 4, 5, 3)), "images/torso": np.zeros((3, 4, 5, 3)),
             "head_angles": np.zeros((3, 2)), "q_arm": np.zeros((3, 7)), "q_arm_bench": np.zeros((3, 7)),
             "label": np.zeros((3, 3)), "true_offset": np.zeros((3, 3)), "screw": np.full(3, 4),
             "split": np.zeros(3)}
    writer = DatasetWriter(path, 4, 5, attrs)
    writer.append_group({**group, "group": np.zeros(3)})
    writer.close()  # killed here
    assert not path.exists() and partial_path(path).exists()
    with pytest.raises(DatasetError, match="resume"):
        Dataset.open(path)
    writer = DatasetWriter(path, 4, 5, attrs, resume=True)
    assert writer.groups_done == 1
    writer.append_group({**group, "group": np.ones(3)})
    ds = Dataset.open(writer.finish())
    assert len(ds) == 6 and not partial_path(path).exists()


def test_read_rows_equals_point_selection(tmp_path):
    """Rows read as contiguous runs equal h5py's own selection of the same sorted rows (and none)."""
    with h5py.File(tmp_path / "rows.h5", "w") as f:
        data = f.create_dataset("x", data=np.arange(40 * 3).reshape(40, 3), chunks=(4, 3), compression="lzf")
        for rows in ([0, 1, 2, 7, 8, 20, 39], [5], list(range(40)), []):
            rows = np.array(rows, dtype=int)
            expected = data[rows] if len(rows) else np.zeros((0, 3), data.dtype)
            assert np.array_equal(read_rows(data, rows), expected)


@pytest.mark.parametrize("compression, filters", [("lzf", [32000]), ("gzip", [1]), ("bitshuffle", [32008]), ("none", [])])
def test_image_compression_changes_the_filter_not_the_arrays(tmp_path, compression, filters):
    rng = np.random.default_rng(0)
    attrs = {"config_yaml": "", "seed": 0, "provenance_json": "{}", "nominal_mjcf": "", "ee_frame": "ee",
             "preprocessing": "", "groups_total": 1}
    group = {"images/head": rng.integers(0, 256, (3, 4, 5, 3)), "images/torso": rng.integers(0, 256, (3, 4, 5, 3)),
             "head_angles": np.zeros((3, 2)), "q_arm": np.zeros((3, 7)), "q_arm_bench": np.zeros((3, 7)),
             "label": rng.normal(size=(3, 3)), "true_offset": np.zeros((3, 3)), "screw": np.full(3, 4),
             "split": np.zeros(3), "group": np.zeros(3)}
    writer = DatasetWriter(tmp_path / "c.h5", 4, 5, attrs, image_compression=compression)
    writer.append_group(group)
    path = writer.finish()
    with h5py.File(path) as file:
        assert filter_ids(file["images/head"]) == filters and filter_ids(file["label"]) == []
    ds = Dataset.open(path)
    np.testing.assert_array_equal(ds.array("images/head"), group["images/head"])
    np.testing.assert_array_equal(ds.array("label"), group["label"].astype(np.float32))


def test_bitshuffle_without_hdf5plugin_says_what_to_install(tmp_path, monkeypatch):
    """Where hdf5plugin is missing (the GPU machine's staged packages), a Bitshuffle file is neither begun nor
    read: both name the package, and nothing is written."""
    from research.data import dataset

    attrs = {"config_yaml": "", "seed": 0, "provenance_json": "{}", "nominal_mjcf": "", "ee_frame": "ee",
             "preprocessing": "", "groups_total": 1}
    made = DatasetWriter(tmp_path / "b.h5", 4, 5, attrs, image_compression="bitshuffle")
    made.close()
    monkeypatch.setattr(dataset, "hdf5plugin", None)
    with pytest.raises(ValueError, match="hdf5plugin"):
        DatasetWriter(tmp_path / "x.h5", 4, 5, {}, image_compression="bitshuffle")
    assert not (tmp_path / "x.h5.partial").exists()
    with pytest.raises(DatasetError, match="install hdf5plugin"):
        dataset._check_schema(h5py.File(partial_path(tmp_path / "b.h5")), tmp_path / "b.h5", require_complete=False)


def test_unknown_image_compression_is_refused_before_a_file_is_made(tmp_path):
    with pytest.raises(ValueError, match="image_compression"):
        DatasetWriter(tmp_path / "x.h5", 4, 5, {}, image_compression="zstd")
    assert not any(tmp_path.iterdir())


def _begin(path, overrides, groups_done=1):
    """A partial file begun with the generator's attributes for `overrides` (the config as the generator
    stores it), `groups_done` of 4 groups written, as a killed generation leaves it."""
    from research.config import load_config, to_yaml

    config = load_config(None, overrides)
    attrs = {"config_yaml": to_yaml(config), "seed": config.seed, "provenance_json": "{}", "nominal_mjcf": "",
             "ee_frame": "ee", "preprocessing": "", "groups_total": 4}
    writer = DatasetWriter(path, 4, 5, attrs)
    for g in range(groups_done):
        writer.append_group(_group(g))
    writer.close()
    return attrs


def _group(g):
    return {"images/head": np.full((3, 4, 5, 3), g), "images/torso": np.zeros((3, 4, 5, 3)),
            "head_angles": np.zeros((3, 2)), "q_arm": np.zeros((3, 7)), "q_arm_bench": np.zeros((3, 7)),
            "label": np.zeros((3, 3)), "true_offset": np.zeros((3, 3)), "screw": np.full(3, 4),
            "split": np.zeros(3), "group": np.full(3, g)}


def test_resume_refuses_a_partial_begun_with_another_config_and_leaves_it(tmp_path):
    """A generation killed at seed 0 and resumed at seed 1 (or another data entry) would append the other
    config's groups under the first one's attributes: refused, naming what differs; the partial is untouched."""
    path = tmp_path / "d.h5"
    _begin(path, ["seed=0"])
    before = partial_path(path).read_bytes()
    for overrides, named in ((["seed=1"], "seed 0 -> 1"), (["data.groups=8"], "data.groups 120 -> 8"),
                             (["scene.image_scale=0.5"], "scene.image_scale 0.25 -> 0.5")):
        attrs = _begin(tmp_path / "new.h5", overrides)  # the attributes a generator of that config writes
        with pytest.raises(DatasetError, match=f"begun with another config \\({named}\\).*delete it"):
            DatasetWriter(path, 4, 5, attrs, resume=True)
        assert partial_path(path).read_bytes() == before


def test_resume_takes_a_partial_whose_config_differs_only_in_speed_path_or_other_stages(tmp_path):
    path = tmp_path / "d.h5"
    _begin(path, ["seed=0"], groups_done=2)
    attrs = _begin(tmp_path / "new.h5", ["data.workers=2", "data.render_batch=8", "data.image_compression=gzip",
                                         "data.path=elsewhere.h5", "train.lr=0.001", "model.name=det_sph",
                                         "name=other"])
    writer = DatasetWriter(path, 4, 5, attrs, resume=True)
    assert writer.groups_done == 2
    writer.close()


def test_a_directory_as_the_dataset_path_is_refused_before_any_work(tmp_path):
    with pytest.raises(DatasetError, match="is a directory: give a file name"):
        DatasetWriter(tmp_path, 4, 5, {})
    assert not partial_path(tmp_path).exists()


def test_fingerprint_follows_the_arrays_not_the_file(tmp_path):
    a = Dataset.open(write_synthetic(tmp_path / "a.h5", seed=0))
    same = Dataset.open(write_synthetic(tmp_path / "same.h5", seed=0))
    other = Dataset.open(write_synthetic(tmp_path / "other.h5", seed=1))
    assert a.fingerprint() == same.fingerprint() != other.fingerprint()


ATTRS = {"config_yaml": "", "seed": 0, "provenance_json": "{}", "nominal_mjcf": "", "ee_frame": "ee",
         "preprocessing": "", "groups_total": 3}


def test_a_failed_write_stops_the_writer_in_one_line_and_the_groups_before_resume(tmp_path, monkeypatch):
    path = tmp_path / "w.h5"
    writer = DatasetWriter(path, 4, 5, ATTRS)
    writer.append_group(_group(0))
    write_rows = DatasetWriter._append_rows

    def disk_full(self, *args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(DatasetWriter, "_append_rows", disk_full)
    with pytest.raises(DatasetWriteError, match=r"\[Errno 28\] No space left on device.*1 groups were counted"):
        writer.append_group(_group(1))
    assert writer.failed and not path.exists()
    writer.file.close()  # the process's end (nothing failed on the disk here)
    monkeypatch.setattr(DatasetWriter, "_append_rows", write_rows)
    writer = DatasetWriter(path, 4, 5, ATTRS, resume=True)
    assert writer.groups_done == 1
    writer.append_group(_group(1))
    writer.append_group(_group(2))
    ds = Dataset.open(writer.finish())
    assert np.array_equal(ds.array("group"), np.repeat([0, 1, 2], 3))


def test_a_disk_too_full_for_the_next_group_stops_before_writing_it(tmp_path, monkeypatch):
    import collections
    import research.data.dataset as dataset

    path = tmp_path / "f.h5"
    writer = DatasetWriter(path, 4, 5, ATTRS)
    writer.append_group(_group(0))
    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(dataset.shutil, "disk_usage", lambda _: usage(2**30, 2**30 - 2**20, 2**20))
    with pytest.raises(DatasetWriteError, match="1 MiB free.*keeps its 1 groups"):
        writer.append_group(_group(1))
    assert not writer.failed and writer.groups_done == 1
    writer.close()
    with h5py.File(partial_path(path), "r") as f:
        assert f["label"].shape[0] == 3


def test_a_file_that_does_not_read_back_as_written_is_not_marked_complete(tmp_path):
    path = tmp_path / "l.h5"
    writer = DatasetWriter(path, 4, 5, ATTRS)
    for g in range(3):
        writer.append_group(_group(g))
    writer.file["images/head"][4] = 0  # a write the disk lost
    with pytest.raises(DatasetWriteError, match="does not read back as it was written"):
        writer.finish()
    assert not path.exists()
    with h5py.File(partial_path(path), "r") as f:
        assert not f.attrs["complete"]


def test_a_file_marked_complete_with_groups_missing_is_refused(tmp_path):
    path = write_synthetic(tmp_path / "c.h5", groups=4)
    with h5py.File(path, "a") as f:
        f.attrs["groups_done"] = 3
    with pytest.raises(DatasetError, match="marked complete but holds 3 of 4 groups"):
        Dataset.open(path)


def test_a_damaged_image_chunk_names_the_file_and_the_array(tmp_path):
    path = write_synthetic(tmp_path / "d.h5", groups=4, points=8)
    with h5py.File(path, "r") as f:
        chunk = f["images/head"].id.get_chunk_info(5)
    with open(path, "r+b") as raw:
        raw.seek(chunk.byte_offset)
        raw.write(b"\xff" * chunk.size)
    ds = Dataset.open(path)
    with pytest.raises(DatasetError, match=r"d\.h5: 'images/head' cannot be read in rows 0-.*damaged"):
        next(ds.batches("train", 4))


def test_a_label_that_is_not_finite_is_named_when_the_file_is_opened(tmp_path):
    path = write_synthetic(tmp_path / "n.h5")
    with h5py.File(path, "a") as f:
        f["label"][5, 1] = np.nan
    with pytest.raises(DatasetError, match=r"'label' holds NaN or inf in 1 rows \(the first: 5\)"):
        Dataset.open(path)
