"""Results files. Writing one so that it is never left half-written: the text goes to `<path>.tmp`, then replaces
`path` in one rename (a full disk or a killed job leaves the old file, or none, and at worst a stray .tmp). A
write that fails is one `WriteError` naming the file and the operating system's reason. Reading a CSV file from
its plain or its gzip copy (results commit their large CSV files, the trajectories, compressed)."""

from __future__ import annotations

import csv
import gzip
import os
import pathlib
import re

from research.errors import Refusal


class WriteError(Refusal, OSError):
    """A file could not be written (full disk, file-size limit, permissions); what was there before is kept."""


def os_reason(err: BaseException) -> str:
    """The operating system's reason for a failed write ('[Errno 28] No space left on device'), found in the
    error's errno or in the text HDF5 and tensorstore give; else the text's start."""
    code = getattr(err, "errno", None) or next(iter(re.findall(r"errno\s*=\s*(\d+)", str(err))), None)
    return f"[Errno {code}] {os.strerror(int(code))}" if code else " ".join(str(err).split())[:200]


def write_text(path: str | os.PathLike, text: str) -> pathlib.Path:
    """Write `text` to `path` atomically; returns the path."""
    path = pathlib.Path(path)
    temporary = path.with_name(path.name + ".tmp")
    try:
        with open(temporary, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    except OSError as err:
        temporary.unlink(missing_ok=True)
        kept = "its previous content is kept" if path.exists() else "nothing was written"
        raise WriteError(f"writing {path} failed ({os_reason(err)}): {kept}") from None
    temporary.replace(path)
    return path


def csv_file(path: str | os.PathLike) -> pathlib.Path:
    """`path`, or its gzip copy `<path>.gz` where only that exists (`experiments/gpu/collect.py` compresses the
    trajectories it brings back)."""
    path = pathlib.Path(path)
    packed = path.with_name(path.name + ".gz")
    return packed if not path.exists() and packed.exists() else path


def plain_bytes(path: str | os.PathLike) -> bytes:
    """The bytes of `path` or, where only that exists, the decompressed bytes of its `.gz` copy: the same for
    either copy of one file."""
    found = csv_file(path)
    return gzip.decompress(found.read_bytes()) if found.suffix == ".gz" else found.read_bytes()


def read_csv(path: str | os.PathLike) -> list[dict]:
    """The rows of a CSV file (a trajectories.csv, a summary), values as text; `path` or its `.gz` copy."""
    path = csv_file(path)
    with (gzip.open(path, "rt", newline="") if path.suffix == ".gz" else path.open(newline="")) as f:
        return list(csv.DictReader(f))
