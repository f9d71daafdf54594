"""Which backend and devices jax (and MuJoCo Warp) see on this machine: the check after a GPU install.

    EXTRAS=cuda bash scripts/setup.sh && .venv/bin/python experiments/gpu/check_cuda.py

Prints the versions of jax, jaxlib and jax's CUDA plugin, jax's default backend and devices, the result of one
matrix product on the first device, and the CUDA devices Warp sees (its renderer, `data.renderer=warp`).
Exits with status 1, saying why, unless jax's backend is a GPU.
"""

from research.env import configure

configure()

import sys  # noqa: E402
from importlib import metadata  # noqa: E402

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

PACKAGES = ("jax", "jaxlib", "jax-cuda12-plugin", "jax-cuda12-pjrt")


def version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def main() -> None:
    print("; ".join(f"{name} {version(name)}" for name in PACKAGES))
    backend = jax.default_backend()
    print(f"jax backend: {backend}; devices: {jax.devices()}")
    x = jnp.ones((256, 256), jnp.float32)
    product = (x @ x).block_until_ready()
    print(f"256x256 matrix product on {sorted(product.devices(), key=str)}: {float(product[0, 0]):.0f} (256 expected)")
    import warp

    print(f"warp {warp.__version__}: {warp.get_cuda_device_count()} CUDA devices")
    if backend != "gpu":
        sys.exit(f"error: jax's backend is '{backend}', not 'gpu': install jax's CUDA build with "
                 "`EXTRAS=cuda bash scripts/setup.sh` on a machine whose NVIDIA driver works (nvidia-smi)")


if __name__ == "__main__":
    main()
