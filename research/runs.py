"""Run directories: `runs/<name>/` holding the resolved config, the machine record, logs and metrics."""

from __future__ import annotations

import json
import logging
import pathlib

from research.config import Config, to_yaml
from research.provenance import provenance


def trained_on(run_dir: pathlib.Path) -> str:
    """The machine a run directory's training ran on, in words ('' if it has no provenance)."""
    path = run_dir / "train_provenance.json"
    if not path.exists():
        return ""
    machine = json.loads(path.read_text())["machine"]
    return f"{machine['host']}, {machine['cpus']} CPUs, jax on {machine['jax_devices']}"


def run_dir(config: Config, job: str) -> pathlib.Path:
    """Create `runs/<name>/` and write `config.yaml` and `<job>_provenance.json` into it."""
    path = pathlib.Path(config.run_root) / config.name
    path.mkdir(parents=True, exist_ok=True)
    (path / "config.yaml").write_text(to_yaml(config))
    (path / f"{job}_provenance.json").write_text(json.dumps(provenance(), indent=2))
    return path


def job_logger(path: pathlib.Path, job: str) -> logging.Logger:
    """A logger writing to `<path>/<job>.log` and to stderr."""
    logger = logging.getLogger(f"research.{job}.{path}")
    if not logger.handlers:
        logger.setLevel(logging.INFO)
        fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s")
        for handler in (logging.FileHandler(path / f"{job}.log"), logging.StreamHandler()):
            handler.setFormatter(fmt)
            logger.addHandler(handler)
        logger.propagate = False
    return logger
