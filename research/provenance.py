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


def _cpuinfo(field: str) -> str | None:
    """The first value of `field` in /proc/cpuinfo (Linux), or None."""
    try:
        lines = pathlib.Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return None
    return next((line.split(":", 1)[1].strip() for line in lines if line.split(":")[0].strip() == field), None)


def cpu_model() -> str:
    """The processor's model name. XLA compiles its CPU code for the processor it runs on, so float results
    can differ in their last bits between processors."""
    return _cpuinfo("model name") or platform.processor() or "unknown"


def cpu_vector_extensions() -> str:
    """The processor's vector instruction sets (SSE4, AVX, AVX2, FMA, AVX-512, AMX), which XLA's CPU code is
    compiled for: a virtual machine's model name may not tell them apart ('unknown' off Linux)."""
    flags = _cpuinfo("flags")
    return " ".join(f for f in flags.split() if f.startswith(("sse4", "avx", "fma", "amx"))) if flags else "unknown"


def machine() -> dict[str, str]:
    """What this ran on: host, processor model and vector extensions, cores, accelerator devices."""
    info = {"host": platform.node(), "platform": platform.platform(), "python": sys.version.split()[0],
            "cpu_model": cpu_model(), "cpu_vector_extensions": cpu_vector_extensions(),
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
