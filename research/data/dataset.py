"""Reading and writing dataset files (schema in `research.data.schema`), and seeded batches.

Writing is atomic: samples go to `<path>.partial`, which is renamed to `<path>` only once complete;
an interrupted writer leaves only the `.partial` file, which `DatasetWriter(resume=True)` continues when
it was begun with the same config (seed, scene and data entries but those of `SPEED_ONLY` and the path).
A file is marked complete only after it reads back: every group written, every array of the same length, and
the CRC-32 of the arrays as read equal to the one kept while writing (attribute `checksum`). A write that fails
(a full disk, a file-size limit), even where HDF5 reports it only as an ignored exception, stops the writer with
one line and leaves the `.partial` with the groups counted done before it.
"""

from __future__ import annotations

import hashlib
import io
import os
import pathlib
import queue
import shutil
import sys
import threading
import zlib
from contextlib import contextmanager
from typing import Any, Iterator

import h5py
import numpy as np
from omegaconf import OmegaConf

try:  # registers HDF5's Bitshuffle filter (`data.image_compression: bitshuffle`) with h5py
    import hdf5plugin
except ImportError:  # e.g. the GPU machine's staged packages: 'bitshuffle' files can then not be made or read
    hdf5plugin = None

from research import files
from research.data.config import SPEED_ONLY
from research.data.schema import ATTRS, FOVEA_INPUTS, SCHEMA_VERSION, SPLITS, datasets, is_image, trailing_shape
from research.errors import Refusal


class DatasetError(Refusal, RuntimeError):
    """A dataset file is missing, truncated, incomplete or not in our format."""


class DatasetWriteError(DatasetError):
    """Writing a dataset file failed (full disk, file-size limit, I/O error) or it did not read back as written."""

    exit_at_once = True  # a file whose writes failed is left open (`_write_errors`), and HDF5 crashes closing it


# Free space the writer keeps beyond the next group's expected size, bytes: HDF5's metadata and chunk index grow
# with the file, and a disk that fills mid-group can leave the file's metadata unreadable.
FREE_SPACE_MARGIN = 64 * 2**20


def group_checksum(crc: int, samples: dict[str, np.ndarray], names: dict[str, tuple[type, tuple | str]]) -> int:
    """CRC-32 `crc` continued over one group's arrays, in schema order, as they are stored (dtype-cast bytes)."""
    for name, (dtype, _) in names.items():
        crc = zlib.crc32(np.ascontiguousarray(samples[name], dtype=dtype).tobytes(), crc)
    return crc


@contextmanager
def _write_errors(writer: "DatasetWriter", groups_done: int) -> Iterator[None]:
    """Turn a failed write to `writer`'s file, which held `groups_done` groups before the block, into one
    `DatasetWriteError`: an error HDF5 raises inside the block, or one that h5py can only report as an ignored
    exception (a chunk written when its handle is freed; its traceback, which h5py prints, is kept back too). The
    writer is then marked failed: HDF5 crashes when it closes a file whose writes failed, so the file is left to
    the process's end (`research.errors.Refusal.exit_at_once`)."""
    ignored: list[BaseException] = []
    default_hook, stderr = sys.unraisablehook, sys.stderr

    def keep(unraisable) -> None:
        if isinstance(unraisable.exc_value, (OSError, RuntimeError)):
            ignored.append(unraisable.exc_value)
        else:
            default_hook(unraisable)

    sys.unraisablehook, sys.stderr = keep, io.StringIO()
    try:
        yield
    except (OSError, RuntimeError) as err:  # h5py raises RuntimeError where HDF5 fails to flush
        ignored.insert(0, err)
    finally:
        held, sys.unraisablehook, sys.stderr = sys.stderr.getvalue(), default_hook, stderr
    if not ignored:
        sys.stderr.write(held)
        return
    writer.failed = True
    raise DatasetWriteError(f"writing {writer.tmp} failed ({files.os_reason(ignored[0])}); the groups written before "
                            f"may be lost with it: make room, then resume (--resume; {groups_done} groups were "
                            "counted done) or, where that is refused as unreadable, start afresh (--fresh)")


def partial_path(path: str | os.PathLike) -> pathlib.Path:
    """Where an unfinished file lives while it is being written."""
    path = pathlib.Path(path)
    return path.with_name(path.name + ".partial")


# HDF5 filters the images may be stored with (`data.image_compression`), as h5py's create_dataset arguments.
# The other arrays are small and stored plain. 'bitshuffle' is the Bitshuffle filter (HDF5 filter 32008, block
# size automatic, LZ4; registered by `import hdf5plugin`, as most HDF5 tools that read detector data do).
BITSHUFFLE_FILTER = 32008
IMAGE_COMPRESSION = {"lzf": {"compression": "lzf"}, "gzip": {"compression": "gzip", "compression_opts": 1},
                     "bitshuffle": {"compression": BITSHUFFLE_FILTER, "compression_opts": (0, 2)}, "none": {}}


class DatasetWriter:
    """Appends whole measurement groups to `<path>.partial`; `finish()` renames it to `path`.

    `image_compression` (a key of `IMAGE_COMPRESSION`) picks the images' filter for a new file: LZF (h5py's
    own filter), gzip level 1 (read by every HDF5 tool), Bitshuffle + LZ4 (needs hdf5plugin) or none. Sensor
    noise defeats byte-wise compressors: on 160x120 views LZF saves 7.5% of the images' size and gzip-1 27.5%
    at 1.5x LZF's time; Bitshuffle, which compresses the bit planes apart, saves 15-23% at a seventh of LZF's
    time and reads 4x faster (results/bench/cpu_write.md). A resumed file keeps the filter it was created with."""

    def __init__(self, path: str | os.PathLike, height: int, width: int, attrs: dict, resume: bool = False,
                 image_compression: str = "lzf"):
        if image_compression not in IMAGE_COMPRESSION:
            raise ValueError(f"image_compression must be one of {sorted(IMAGE_COMPRESSION)}, got {image_compression!r}")
        if image_compression == "bitshuffle" and hdf5plugin is None:
            raise ValueError("image_compression 'bitshuffle' needs the hdf5plugin package (pip install hdf5plugin)")
        self.image_compression = image_compression
        self.path = pathlib.Path(path)
        self.tmp = partial_path(self.path)
        check_writable(self.path, attrs if resume else None)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._group_bytes = 0  # the most bytes one group has added to the file
        self.failed = False  # a write failed: the file is not closed (`_write_errors`)
        if resume and self.tmp.exists():
            self.file = h5py.File(self.tmp, "a")
            self._truncate_to_done_groups()
        else:
            self.file = h5py.File(self.tmp, "w")
            self._create(height, width, attrs)

    @property
    def groups_done(self) -> int:
        return int(self.file.attrs["groups_done"])

    @property
    def names(self) -> dict[str, tuple[type, tuple | str]]:
        """The file's arrays (with the fovea's where it has one)."""
        return datasets(file_fovea_size(self.file))

    def _create(self, height: int, width: int, attrs: dict) -> None:
        fovea_size = int(attrs.get("fovea_size", 0))
        for name, (dtype, _) in datasets(fovea_size).items():
            shape = trailing_shape(name, height, width, fovea_size)
            image = is_image(name)
            self.file.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape), dtype=dtype,
                                     chunks=(1 if image else 1024, *shape),
                                     **(IMAGE_COMPRESSION[self.image_compression] if image else {}))
        base = {"schema_version": SCHEMA_VERSION, "image_height": height, "image_width": width,
                "groups_done": 0, "checksum": zlib.crc32(b""), "complete": False}
        for key, value in {**attrs, **base}.items():
            self.file.attrs[key] = value

    def _truncate_to_done_groups(self) -> None:
        """Drop samples of a group that was being written when the writer stopped."""
        done = self.groups_done
        starts = group_starts(self.file["group"][:])
        keep = int(starts[done])
        for name in self.names:
            self.file[name].resize(keep, axis=0)

    def append_group(self, samples: dict[str, np.ndarray]) -> None:
        """Append all samples of one group (arrays keyed as in the schema), then count it done."""
        n = len(samples["label"])
        names = self.names
        missing = set(names) - set(samples)
        if missing:
            raise DatasetError(f"append_group: missing arrays {sorted(missing)}")
        self._check_free_space()
        before = self.tmp.stat().st_size
        stored = {name: np.ascontiguousarray(samples[name], dtype=dtype) for name, (dtype, _) in names.items()}
        done, crc = self.groups_done, group_checksum(int(self.file.attrs["checksum"]), stored, names)
        for step in (lambda: self._append_rows(stored, n), self.file.flush,  # each checked before the next
                     lambda: self._count_group(done + 1, crc), self.file.flush):
            with _write_errors(self, done):
                step()
        self._group_bytes = max(self._group_bytes, self.tmp.stat().st_size - before)

    def _append_rows(self, stored: dict[str, np.ndarray], n: int) -> None:
        """Append `n` rows to every array (`stored`: the schema's dtypes; a function of its own, so that the
        datasets' handles, whose release may write a chunk, are released inside `_write_errors`)."""
        for name, rows in stored.items():
            ds = self.file[name]
            start = ds.shape[0]
            ds.resize(start + n, axis=0)
            ds[start:] = rows

    def _count_group(self, groups_done: int, checksum: int) -> None:
        self.file.attrs["checksum"] = checksum
        self.file.attrs["groups_done"] = groups_done

    def _check_free_space(self) -> None:
        """Stop, with the file intact, before a group that would not fit the disk (the largest group so far,
        plus `FREE_SPACE_MARGIN`)."""
        free = shutil.disk_usage(self.tmp.parent).free
        need = self._group_bytes + FREE_SPACE_MARGIN
        if free < need:
            raise DatasetWriteError(f"{self.tmp.parent} has {free / 2**20:.0f} MiB free, and the next group of "
                                    f"{self.tmp.name} needs about {need / 2**20:.0f} MiB: it keeps its "
                                    f"{self.groups_done} groups; make room and resume generation (--resume)")

    def finish(self) -> pathlib.Path:
        """Check that the file reads back as written (`verify_partial`), mark it complete, and rename it into
        place. Returns the final path."""
        done = self.groups_done
        with _write_errors(self, done):
            self.file.close()
        verify_partial(self.tmp)
        with _write_errors(self, done):
            with h5py.File(self.tmp, "a") as file:
                file.attrs["complete"] = True
        os.replace(self.tmp, self.path)
        return self.path

    def close(self) -> None:
        """Close the file, unless a write to it failed (closing it then crashes HDF5)."""
        if self.file.id.valid and not self.failed:
            self.file.close()


CONTENT = ("scene", "data")  # the sections of a dataset's config (attribute config_yaml) its arrays depend on,
#                               with the seed (attribute seed)


def content_entries(config_yaml: str) -> dict[str, Any]:
    """The dotted entries of a stored config that determine a dataset's arrays besides the seed (`CONTENT`,
    less the data entries of `SPEED_ONLY` and the file's path), as plain values."""
    tree = OmegaConf.to_container(OmegaConf.create(config_yaml or "{}"))
    sections = {part: tree.get(part) or {} for part in CONTENT} if isinstance(tree, dict) else {}
    return {f"{part}.{k}": v for part, section in sections.items() for k, v in section.items()
            if not (part == "data" and k in (*SPEED_ONLY, "path"))}


def check_writable(path: str | os.PathLike, resume_attrs: dict | None = None) -> None:
    """Raise `DatasetError` unless a dataset can be written to `path` (not a directory) and, when
    `resume_attrs` (the new file's attributes: config_yaml and seed) are given, an existing `.partial` file
    there was begun with the same config: what `DatasetWriter` checks first, callable before the work that
    makes the samples."""
    path = pathlib.Path(path)
    if path.is_dir():
        raise DatasetError(f"dataset path {path} is a directory: give a file name (e.g. {path / 'data.h5'})")
    if resume_attrs is not None and partial_path(path).exists():
        with _open_file(partial_path(path)) as begun:
            _check_schema(begun, partial_path(path), require_complete=False)
            _check_same_content(begun.attrs, resume_attrs, partial_path(path))


def group_starts(group: np.ndarray) -> np.ndarray:
    """The first row of each group of a file's `group` column (groups in increasing order), then its length."""
    firsts = np.flatnonzero(np.diff(group, prepend=group[:1] - 1)) if len(group) else np.zeros(0, int)
    return np.append(firsts, len(group))


def _open_file(path: pathlib.Path) -> h5py.File:
    """`path` opened read-only; `DatasetError` where it is no readable HDF5 file."""
    try:
        return h5py.File(path, "r")
    except OSError as err:
        hint = " (an unfinished file: delete it, or generate with --fresh)" if path.suffix == ".partial" else ""
        raise DatasetError(f"{path} is not a readable HDF5 file ({' '.join(str(err).split())}){hint}") from None


def verify_partial(path: pathlib.Path) -> None:
    """Raise `DatasetWriteError` unless the unfinished file at `path` reads back whole: every group of
    `groups_total` counted done, every array as long as the others, the groups in order, and the CRC-32 of the
    arrays as read equal to the attribute `checksum` kept while writing."""
    with _open_file(path) as file:
        _check_schema(file, path, require_complete=False)
        done, total = int(file.attrs["groups_done"]), int(file.attrs["groups_total"])
        if done != total:
            raise DatasetWriteError(f"{path} holds {done} of {total} groups: resume generation (--resume)")
        names = datasets(file_fovea_size(file))
        group = file["group"][:]
        bounds = group_starts(group)
        if np.any(np.diff(group) < 0) or len(bounds) != total + 1:
            raise DatasetWriteError(f"{path}: its 'group' column is not {total} groups in increasing order")
        crc = zlib.crc32(b"")
        for g in range(total):
            rows = slice(int(bounds[g]), int(bounds[g + 1]))
            crc = group_checksum(crc, {name: file[name][rows] for name in names}, names)
        if crc != int(file.attrs["checksum"]):
            raise DatasetWriteError(f"{path} does not read back as it was written (CRC-32 {crc:08x}, written "
                                    f"{int(file.attrs['checksum']):08x}): the disk lost writes; generate it "
                                    "afresh (--fresh)")


def _check_same_content(begun: h5py.AttributeManager, attrs: dict, path: pathlib.Path) -> None:
    """Refuse to resume `path` with a config (`attrs`) other than the one it was begun with, naming the
    first entries that differ."""
    old = {"seed": begun["seed"].item(), **content_entries(str(begun["config_yaml"]))}
    new = {"seed": attrs["seed"], **content_entries(str(attrs["config_yaml"]))}
    differ = [f"{key} {old.get(key, '(absent)')} -> {new.get(key, '(absent)')}" for key in {**old, **new}
              if old.get(key) != new.get(key)]
    if differ:
        more = f" and {len(differ) - 5} more" if len(differ) > 5 else ""
        raise DatasetError(f"{path} ({int(begun['groups_done'])}/{int(begun['groups_total'])} groups) was begun "
                           f"with another config ({', '.join(differ[:5])}{more}): resume it with the config it was "
                           "begun with, or delete it (generate.py --fresh) to start afresh")


def file_fovea_size(file: h5py.File) -> int:
    """The side of a file's fovea windows, pixels (0: the file has none)."""
    return int(file.attrs.get("fovea_size", 0))


def filter_ids(ds: h5py.Dataset) -> list[int]:
    """The HDF5 filter ids of a dataset's pipeline, in order (e.g. 32000 LZF, 1 deflate, 32008 Bitshuffle)."""
    plist = ds.id.get_create_plist()
    return [plist.get_filter(i)[0] for i in range(plist.get_nfilters())]


def _check_schema(file: h5py.File, path: pathlib.Path, require_complete: bool = True) -> None:
    missing = [a for a in ATTRS if a not in file.attrs]
    if missing:
        raise DatasetError(f"{path} is not a dataset of this project (attributes missing: {missing})")
    if int(file.attrs["schema_version"]) != SCHEMA_VERSION:
        raise DatasetError(f"{path} has schema version {file.attrs['schema_version']}, expected {SCHEMA_VERSION}")
    done, total = int(file.attrs["groups_done"]), int(file.attrs["groups_total"])
    if require_complete and not bool(file.attrs["complete"]):
        raise DatasetError(f"{path} is incomplete ({done}/{total} groups): the writer stopped; re-run generation "
                           "with --resume")
    if require_complete and done != total:
        raise DatasetError(f"{path} is marked complete but holds {done} of {total} groups: generate it afresh")
    if hdf5plugin is None and "images/head" in file and BITSHUFFLE_FILTER in filter_ids(file["images/head"]):
        raise DatasetError(f"{path} stores its images with the Bitshuffle filter: install hdf5plugin to read it "
                           "(pip install hdf5plugin)")
    h, w, fovea_size = int(file.attrs["image_height"]), int(file.attrs["image_width"]), file_fovea_size(file)
    n = None
    for name, (dtype, _) in datasets(fovea_size).items():
        if name not in file:
            raise DatasetError(f"{path} lacks dataset '{name}'")
        ds = file[name]
        want = trailing_shape(name, h, w, fovea_size)
        if ds.dtype != np.dtype(dtype) or ds.shape[1:] != want:
            raise DatasetError(f"{path}: '{name}' is {ds.dtype}{ds.shape[1:]}, expected {np.dtype(dtype)}{want}")
        if n is None:
            n = ds.shape[0]
        elif ds.shape[0] != n:
            raise DatasetError(f"{path}: '{name}' has {ds.shape[0]} rows, others {n} (truncated file?)")


def _check_finite(file: h5py.File, path: pathlib.Path) -> None:
    """Refuse a file whose float arrays (labels, joint readings, angles) hold NaN or inf."""
    for name, (dtype, _) in datasets(file_fovea_size(file)).items():
        if np.issubdtype(dtype, np.floating):
            values = read_rows(file[name], np.arange(len(file[name])))
            bad = np.flatnonzero(~np.isfinite(values.reshape(len(values), -1)).all(axis=1))
            if len(bad):
                raise DatasetError(f"{path}: '{name}' holds NaN or inf in {len(bad)} rows (the first: {bad[0]}): "
                                   "the generator failed or the file was altered; generate it afresh")


class Dataset:
    """A complete dataset file, read into memory split by split (network inputs only)."""

    def __init__(self, path: pathlib.Path, file: h5py.File):
        self.path = path
        self._file = file
        self.attrs = {k: file.attrs[k] for k in file.attrs}
        self.image_shape = (int(self.attrs["image_height"]), int(self.attrs["image_width"]))
        self.fovea_size = file_fovea_size(file)  # side of the fovea windows, px (0: none)
        self.split = file["split"][:]
        self._cache: dict[str, dict[str, np.ndarray]] = {}

    @classmethod
    def open(cls, path: str | os.PathLike) -> "Dataset":
        """Open and check a dataset file; `DatasetError` says what is wrong with it."""
        path = pathlib.Path(path)
        if not path.exists():
            hint = f" (an unfinished {partial_path(path).name} exists: resume generation)" \
                if partial_path(path).exists() else ""
            raise DatasetError(f"dataset file not found: {path}{hint}")
        file = _open_file(path)
        _check_schema(file, path)
        _check_finite(file, path)
        return cls(path, file)

    def __len__(self) -> int:
        return len(self.split)

    def fingerprint(self) -> str:
        """A short hash of the file's arrays: the image size, every array but the images, and the images of
        the first and the last sample. Two files of one config and seed made on one machine share it; any
        other config or seed changes the draws (labels, joint angles) or every image's look, and so it."""
        digest = hashlib.sha1(repr(self.image_shape).encode())
        for name in datasets(self.fovea_size):
            data = self._file[name]
            rows = np.array([0, len(data) - 1]) if is_image(name) and len(data) else np.arange(len(data))
            digest.update(np.ascontiguousarray(read_rows(data, rows)).tobytes())
        return digest.hexdigest()[:16]

    def indices(self, split: str) -> np.ndarray:
        """Sample indices of one split ('train', 'val' or 'test'), sorted."""
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; known: {list(SPLITS)}")
        return np.flatnonzero(self.split == SPLITS[split])

    def array(self, name: str, split: str | None = None) -> np.ndarray:
        """One dataset (all rows, or one split's rows) as a numpy array."""
        data = self._file[name]
        return read_rows(data, np.arange(len(data)) if split is None else self.indices(split))

    def _split_arrays(self, split: str) -> dict[str, np.ndarray]:
        if split not in self._cache:
            idx = self.indices(split)
            names = {"head": "images/head", "torso": "images/torso", "head_angles": "head_angles", "label": "label",
                     "screw": "screw", **(FOVEA_INPUTS if self.fovea_size else {})}
            self._cache[split] = {key: read_rows(self._file[name], idx) for key, name in names.items()}
        return self._cache[split]

    def batches(self, split: str, batch_size: int, seed: int = 0, epoch: int = 0, shuffle: bool = True,
                drop_last: bool | None = None) -> Iterator[dict[str, np.ndarray]]:
        """Batches of one split: dicts of head, torso (uint8 B,H,W,3), head_angles (B,2), label (B,3) m, screw,
        and with a fovea the `FOVEA_INPUTS`.

        The order is a pure function of (seed, epoch) when shuffling. `drop_last` defaults to `shuffle`
        (training drops the ragged tail, evaluation keeps it).
        """
        from research.seeding import stream

        arrays = self._split_arrays(split)
        n = len(arrays["label"])
        order = stream(seed, "shuffle", epoch).permutation(n) if shuffle else np.arange(n)
        drop = shuffle if drop_last is None else drop_last
        stop = (n // batch_size) * batch_size if drop else n
        for start in range(0, stop, batch_size):
            rows = order[start:start + batch_size]
            yield {key: value[rows] for key, value in arrays.items()}

    def close(self) -> None:
        self._file.close()


def read_rows(data: h5py.Dataset, rows: np.ndarray) -> np.ndarray:
    """`data[rows]` for sorted row indices, read as contiguous slices: a split is made of whole groups,
    so its rows come in runs, and h5py reads a slice ~10x faster than the same rows as a point list."""
    if len(rows) == 0:
        return np.zeros((0, *data.shape[1:]), data.dtype)
    runs = np.split(rows, np.flatnonzero(np.diff(rows) != 1) + 1)
    try:
        return np.concatenate([data[run[0]:run[-1] + 1] for run in runs])
    except OSError as err:  # a damaged chunk (HDF5 cannot read or decompress it)
        raise DatasetError(f"{data.file.filename}: '{data.name.lstrip('/')}' cannot be read in rows "
                           f"{rows[0]}-{rows[-1]} ({' '.join(str(err).split())[:200]}): the file is damaged; "
                           "generate it afresh") from None


def prefetch(iterator: Iterator, size: int = 2) -> Iterator:
    """Run `iterator` in a background thread, keeping up to `size` items ready."""
    if size <= 0:
        yield from iterator
        return
    items: queue.Queue = queue.Queue(maxsize=size)
    done = object()

    def work() -> None:
        try:
            for item in iterator:
                items.put(item)
        except BaseException as err:  # re-raised in the consumer
            items.put(err)
        items.put(done)

    threading.Thread(target=work, daemon=True).start()
    while (item := items.get()) is not done:
        if isinstance(item, BaseException):
            raise item
        yield item

