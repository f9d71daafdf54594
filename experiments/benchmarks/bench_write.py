"""What writing a dataset costs: appending a group with the images stored with each `data.image_compression`
filter (`research.data.dataset.IMAGE_COMPRESSION`, as `DatasetWriter` stores them); a whole file written by
`DatasetWriter` at 320x240, its groups appended and then read back and checked by `finish()` (the checksum); and
how much the filter of an existing dataset file saves on its images; given one, also its first images written
again with each of those filters and gzip level 4 with the byte shuffle: seconds and size.

    python experiments/benchmarks/bench_write.py [--dataset runs/datasets/<key>.h5] [--groups 30] [--points 20]
        [--out FILE.md]

The timed images are a grey level of 128 plus Gaussian noise of the scene's default camera_noise_std, which
is what defeats LZF on rendered views too. Prints Markdown tables.
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import pathlib  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

from common import machine_line, table_header, table_row  # noqa: E402
from research.cli import tee  # noqa: E402
from research.data.dataset import IMAGE_COMPRESSION, DatasetWriter, filter_ids  # noqa: E402
from research.sim.cameras import crop_size  # noqa: E402
from research.sim.config import SceneConfig  # noqa: E402


def ms_per_group(height: int, width: int, compression: str, groups: int, points: int) -> float:
    """Milliseconds to append one group of `points` samples (two views each) to a chunked HDF5 file."""
    rng = np.random.default_rng(0)
    noise = SceneConfig().camera_noise_std
    views = np.clip(128 + rng.normal(0, noise, (points, height, width, 3)), 0, 255).astype(np.uint8)
    with tempfile.TemporaryDirectory() as tmp, h5py.File(pathlib.Path(tmp) / "bench.h5", "w") as file:
        sets = [file.create_dataset(name, shape=(0, height, width, 3), maxshape=(None, height, width, 3),
                                    dtype=np.uint8, chunks=(1, height, width, 3), **IMAGE_COMPRESSION[compression])
                for name in ("images/head", "images/torso")]
        start = time.perf_counter()
        for _ in range(groups):
            for ds in sets:
                ds.resize(ds.shape[0] + points, axis=0)
                ds[-points:] = views
            file.flush()
        return (time.perf_counter() - start) / groups * 1e3


def writer_ms_per_group(height: int, width: int, compression: str, groups: int, points: int) -> tuple[float, float]:
    """(ms per group to append, ms per group for `finish()` to read the file back and check it) of a file of
    `groups` groups of `points` samples written by `DatasetWriter`."""
    rng = np.random.default_rng(0)
    noise = SceneConfig().camera_noise_std
    views = np.clip(128 + rng.normal(0, noise, (points, height, width, 3)), 0, 255).astype(np.uint8)
    small = {name: np.zeros((points, size)) for name, size in
             (("head_angles", 2), ("q_arm", 7), ("q_arm_bench", 7), ("label", 3), ("true_offset", 3))}
    attrs = {"config_yaml": "", "seed": 0, "provenance_json": "{}", "nominal_mjcf": "", "ee_frame": "ee",
             "preprocessing": "bench", "groups_total": groups}
    with tempfile.TemporaryDirectory() as tmp:
        writer = DatasetWriter(pathlib.Path(tmp) / "bench.h5", height, width, attrs, image_compression=compression)
        start = time.perf_counter()
        for g in range(groups):
            writer.append_group({"images/head": views, "images/torso": views, **small, "screw": np.full(points, 4),
                                 "split": np.zeros(points), "group": np.full(points, g)})
        append = (time.perf_counter() - start) / groups * 1e3
        start = time.perf_counter()
        writer.finish()
        return append, (time.perf_counter() - start) / groups * 1e3


def rewrite(views: np.ndarray, filter_args: dict) -> tuple[float, float, float]:
    """(ms per view to write, ms per view to read back from the reopened file, stored size / raw size) of
    uint8 views (N, H, W, 3) in one-view chunks with h5py create_dataset's `filter_args`."""
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "bench.h5"
        with h5py.File(path, "w") as file:
            start = time.perf_counter()
            ds = file.create_dataset("views", data=views, chunks=(1, *views.shape[1:]), **filter_args)
            file.flush()
            write = (time.perf_counter() - start) / len(views) * 1e3
            ratio = ds.id.get_storage_size() / views.nbytes
        with h5py.File(path, "r") as file:
            start = time.perf_counter()
            back = file["views"][:]
            read = (time.perf_counter() - start) / len(views) * 1e3
        assert np.array_equal(back, views)
        return write, read, ratio


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--dataset", default=None, help="a dataset file whose image compression to report")
    p.add_argument("--groups", type=int, default=30)
    p.add_argument("--points", type=int, default=20)
    p.add_argument("--out", default=None, help="also write the tables to this file (e.g. results/bench/cpu_write.md)")
    args = p.parse_args()
    with tee(args.out):
        _run(args)


def _run(args: argparse.Namespace) -> None:
    print(machine_line() + "\n")
    print(table_header("resolution", "images", f"ms per group of {args.points} samples"))
    for scale in (0.25, 0.5, 1.0):
        width, height = crop_size(scale)
        for compression in IMAGE_COMPRESSION:
            ms = ms_per_group(height, width, compression, args.groups, args.points)
            print(table_row(f"{width}x{height}", compression, f"{ms:.1f}"), flush=True)
    width, height = crop_size(0.5)
    print(f"\nDatasetWriter, {args.groups} groups of {args.points} samples at {width}x{height}:\n")
    print(table_header("images", "ms per group, append", "ms per group, read back and check (finish)"))
    for compression in IMAGE_COMPRESSION:
        append, check = writer_ms_per_group(height, width, compression, args.groups, args.points)
        print(table_row(compression, f"{append:.1f}", f"{check:.1f}"), flush=True)
    if args.dataset:
        with h5py.File(args.dataset, "r") as file:
            views = file["images/head"][:args.groups * args.points]
        print(f"\n{len(views)} head views of {args.dataset}, written again:\n")
        print(table_header("filter", "ms per view, write", "ms per view, read", "size / raw"))
        gzip_shuffle = {"compression": "gzip", "compression_opts": 4, "shuffle": True}
        filters = {**IMAGE_COMPRESSION, "gzip 4 + shuffle": gzip_shuffle}
        for name, filter_args in filters.items():
            write, read, ratio = rewrite(views, filter_args)
            print(table_row(name, f"{write:.2f}", f"{read:.2f}", f"{ratio:.1%}"), flush=True)
        with h5py.File(args.dataset, "r") as file:
            for name in ("images/head", "images/torso"):
                ds = file[name]
                stored = ds.id.get_storage_size()
                print(f"\n{args.dataset} {name}: {ds.shape}, stored {stored / 1e6:.0f} MB of "
                      f"{ds.size / 1e6:.0f} MB raw ({1 - stored / ds.size:.1%} saved by HDF5 filters {filter_ids(ds)})")


if __name__ == "__main__":
    main()
