"""What writing a dataset costs: appending a group with the images LZF-compressed (as `DatasetWriter` does)
and uncompressed, and how much LZF saves on the images of an existing dataset file; given one, also its
first images written again with each of h5py's built-in filters (LZF, gzip levels 1 and 4, with and without
the byte shuffle): seconds and size.

    python experiments/bench_write.py [--dataset runs/datasets/<key>.h5] [--groups 30] [--points 20]

The timed images are a grey level of 128 plus Gaussian noise of the scene's default camera_noise_std, which
is what defeats LZF on rendered views too. Prints Markdown tables.
"""

import argparse
import pathlib
import tempfile
import time

import h5py
import numpy as np

from research.runs import machine
from research.sim.cameras import crop_size
from research.sim.config import SceneConfig


def ms_per_group(height: int, width: int, compression: str | None, groups: int, points: int) -> float:
    """Milliseconds to append one group of `points` samples (two views each) to a chunked HDF5 file."""
    rng = np.random.default_rng(0)
    noise = SceneConfig().camera_noise_std
    views = np.clip(128 + rng.normal(0, noise, (points, height, width, 3)), 0, 255).astype(np.uint8)
    with tempfile.TemporaryDirectory() as tmp, h5py.File(pathlib.Path(tmp) / "bench.h5", "w") as file:
        sets = [file.create_dataset(name, shape=(0, height, width, 3), maxshape=(None, height, width, 3),
                                    dtype=np.uint8, chunks=(1, height, width, 3), compression=compression)
                for name in ("images/head", "images/torso")]
        start = time.perf_counter()
        for _ in range(groups):
            for ds in sets:
                ds.resize(ds.shape[0] + points, axis=0)
                ds[-points:] = views
            file.flush()
        return (time.perf_counter() - start) / groups * 1e3


def rewrite(views: np.ndarray, compression: str | None, level: int | None, shuffle: bool) -> tuple[float, float]:
    """(ms per view, stored size / raw size) of writing uint8 views (N, H, W, 3) in one-view chunks."""
    with tempfile.TemporaryDirectory() as tmp, h5py.File(pathlib.Path(tmp) / "bench.h5", "w") as file:
        start = time.perf_counter()
        ds = file.create_dataset("views", data=views, chunks=(1, *views.shape[1:]), compression=compression,
                                 compression_opts=level, shuffle=shuffle)
        file.flush()
        ms = (time.perf_counter() - start) / len(views) * 1e3
        return ms, ds.id.get_storage_size() / views.nbytes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--dataset", default=None, help="a dataset file whose image compression to report")
    p.add_argument("--groups", type=int, default=30)
    p.add_argument("--points", type=int, default=20)
    args = p.parse_args()
    m = machine()
    print(f"machine: {m['host']}, {m['cpus']} CPUs\n")
    print(f"| resolution | images | ms per group of {args.points} samples |")
    print("|---|---|---|")
    for scale in (0.25, 0.5, 1.0):
        width, height = crop_size(scale)
        for compression in ("lzf", None):
            ms = ms_per_group(height, width, compression, args.groups, args.points)
            print(f"| {width}x{height} | {compression or 'uncompressed'} | {ms:.1f} |", flush=True)
    if args.dataset:
        with h5py.File(args.dataset, "r") as file:
            views = file["images/head"][:args.groups * args.points]
        print(f"\n{len(views)} head views of {args.dataset}, written again:\n")
        print("| filter | ms per view | size / raw |")
        print("|---|---|---|")
        for compression, level, shuffle in (("lzf", None, False), ("gzip", 1, False), ("gzip", 1, True),
                                             ("gzip", 4, True), (None, None, False)):
            ms, ratio = rewrite(views, compression, level, shuffle)
            name = f"{compression or 'none'}{'' if level is None else f' {level}'}{' + shuffle' if shuffle else ''}"
            print(f"| {name} | {ms:.2f} | {ratio:.1%} |", flush=True)
        with h5py.File(args.dataset, "r") as file:
            for name in ("images/head", "images/torso"):
                ds = file[name]
                stored = ds.id.get_storage_size()
                print(f"\n{args.dataset} {name}: {ds.shape}, stored {stored / 1e6:.0f} MB of "
                      f"{ds.size / 1e6:.0f} MB raw ({1 - stored / ds.size:.1%} saved by {ds.compression})")


if __name__ == "__main__":
    main()
