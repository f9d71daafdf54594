"""The shared command line of every entry point: `SCRIPT [CONFIG.yaml] [dotted.key=value ...] [--flags]`."""

from __future__ import annotations

import argparse
import contextlib
import datetime
import pathlib
import re
import shlex
import sys
from typing import Iterator

from research.config import Config, ConfigError, load_config


def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser taking an optional config file and dotted overrides; add job flags to it."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("config", nargs="?", default=None, help="config file (configs/*.yaml); defaults if omitted")
    p.add_argument("overrides", nargs="*", help="dotted overrides, e.g. train.epochs=3 model.name=det_sph")
    return p


def parse(p: argparse.ArgumentParser, argv: list[str] | None = None) -> tuple[argparse.Namespace, Config]:
    """Parse flags, load and validate the config; exit with the config error's message on bad input."""
    args = p.parse_args(argv)
    if args.config is not None and "=" in args.config:  # no file given, only overrides
        args.overrides.insert(0, args.config)
        args.config = None
    try:
        config = load_config(args.config, args.overrides)
    except ConfigError as err:
        sys.exit(f"error: {err}")
    return args, config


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
