"""The shared command line of every entry point: `SCRIPT [CONFIG.yaml] [dotted.key=value ...] [--flags]`."""

from __future__ import annotations

import argparse
import contextlib
import datetime
import os
import pathlib
import re
import shlex
import sys
from types import TracebackType
from typing import Iterator

from research.config import Config, load_config
from research.errors import Refusal

TRACEBACK_VARIABLE = "RESEARCH_TRACEBACK"


def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser taking an optional config file and dotted overrides; add job flags to it."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("config", nargs="?", default=None, help="config file (configs/*.yaml); defaults if omitted")
    p.add_argument("overrides", nargs="*", help="dotted overrides, e.g. train.epochs=3 model.name=det_sph")
    add_traceback_flag(p)
    return p


def add_traceback_flag(p: argparse.ArgumentParser) -> None:
    """The --traceback flag that `one_line_refusals` reads (every entry point that loads a config has it)."""
    p.add_argument("--traceback", action="store_true",
                   help="on a refusal (a bad config key, dataset, run directory or checkpoint, a non-finite loss) "
                        "show the full traceback, not only the one line that names the cause; "
                        f"{TRACEBACK_VARIABLE}=1 does the same")


def one_line_refusals(args: argparse.Namespace) -> None:
    """From here on a refusal (`research.errors.Refusal`) that reaches the top ends the job with its one-line
    message and exit status 1, unless --traceback or RESEARCH_TRACEBACK=1 asks for the traceback."""
    if not (args.traceback or os.environ.get(TRACEBACK_VARIABLE, "") not in ("", "0")):
        sys.excepthook = refusal_in_one_line


def parse(p: argparse.ArgumentParser, argv: list[str] | None = None) -> tuple[argparse.Namespace, Config]:
    """Parse flags (refusals in one line from here on: `one_line_refusals`), load and validate the config."""
    args = p.parse_args(argv)
    one_line_refusals(args)
    if args.config is not None and "=" in args.config:  # no file given, only overrides
        args.overrides.insert(0, args.config)
        args.config = None
    return args, load_config(args.config, args.overrides)


def refusal_in_one_line(kind: type[BaseException], err: BaseException, tb: TracebackType | None) -> None:
    """`sys.excepthook`: 'error: <message>' on stderr for a refusal, the usual traceback for anything else."""
    if isinstance(err, Refusal):
        print(f"error: {err}", file=sys.stderr)
        if err.exit_at_once:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(1)
    else:
        sys.__excepthook__(kind, err, tb)


def image_size(text: str) -> tuple[int, int]:
    """argparse type of an image size 'HxW' (e.g. 240x320) -> (H, W) pixels."""
    match = re.fullmatch(r"([1-9]\d*)x([1-9]\d*)", text)
    if not match:
        raise argparse.ArgumentTypeError(f"an image size is HxW in pixels, e.g. 240x320, got {text!r}")
    return int(match.group(1)), int(match.group(2))


@contextlib.contextmanager
def tee(path: str | None) -> Iterator[None]:
    """Copy what the block prints to `path` too (if given), after a line naming the command and the date:
    how a benchmark's table becomes a file under results/ without being typed by hand."""
    if not path:
        yield
        return
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    stdout = sys.stdout

    class Both:
        def write(self, text: str) -> int:
            file.write(text)
            return stdout.write(text)

        def flush(self) -> None:
            file.flush()
            stdout.flush()

    with out.open("w") as file:
        command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])
        file.write(f"Made by `{command}` on {datetime.date.today().isoformat()}.\n\n")
        sys.stdout = Both()
        try:
            yield
        finally:
            sys.stdout = stdout
