"""What a result was made with: package versions, the git commit and the machine."""

from __future__ import annotations

import os
import pathlib
import platform
import subprocess
import sys
from importlib import metadata

PACKAGES = ("jax", "jaxlib", "flax", "optax", "orbax-checkpoint", "mujoco", "mujoco-mjx", "warp-lang", "pin",
            "nlopt", "opencv-python-headless", "numpy", "h5py", "omegaconf")


def package_versions() -> dict[str, str]:
    """Installed versions of the packages the results depend on."""
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def git_commit() -> str:
    """The repository's HEAD commit, with '+dirty' when the tree has changes; 'unknown' outside git."""
    root = pathlib.Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> dict[str, str]:
    """What this ran on: host, processor, cores, accelerator devices."""
    info = {"host": platform.node(), "platform": platform.platform(), "python": sys.version.split()[0],
            "cpus": str(os.cpu_count())}
    try:
        import jax

        info["jax_devices"] = ", ".join(sorted({d.device_kind for d in jax.devices()}))
        info["jax_device_count"] = str(jax.device_count())
    except Exception as err:  # jax absent or broken: record it, never fail a run for it
        info["jax_devices"] = f"unavailable ({err})"
    return info


def provenance() -> dict:
    """Versions, commit and machine, as stored beside every run and in every dataset file."""
    return {"packages": package_versions(), "git_commit": git_commit(), "machine": machine()}
