"""The shared command line of every entry point: `SCRIPT [CONFIG.yaml] [dotted.key=value ...] [--flags]`."""

from __future__ import annotations

import argparse
import sys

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
