"""Writing a results file so that it is never left half-written: the text goes to `<path>.tmp`, then replaces
`path` in one rename (a full disk or a killed job leaves the old file, or none, and at worst a stray .tmp). A
write that fails is one `WriteError` naming the file and the operating system's reason."""

from __future__ import annotations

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
