"""Local backbone weight files (.npz): no weights can be downloaded, but a user may bring their own.

A file holds one array per ResNet parameter, keyed by its path in the module ('blocks/0/conv1/kernel').
"""

from __future__ import annotations

import pathlib
import zipfile

import jax.numpy as jnp
import numpy as np
from flax import nnx


def _flat_params(module: nnx.Module) -> dict[str, nnx.Variable]:
    return {"/".join(map(str, path)): var for path, var in nnx.iter_graph(module)
            if isinstance(var, nnx.Param)}


def save_backbone(backbone: nnx.Module, path: str | pathlib.Path) -> None:
    """Write a backbone's parameters to an .npz file."""
    np.savez(path, **{key: np.asarray(var[...]) for key, var in _flat_params(backbone).items()})


def load_backbone(backbone: nnx.Module, path: str | pathlib.Path) -> None:
    """Overwrite a backbone's parameters from an .npz file; errors name the file and the bad entry."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model.pretrained_backbone: weights file not found: {path}")
    try:
        with np.load(path) as file:
            arrays = {key: file[key] for key in file.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
        raise ValueError(f"model.pretrained_backbone: {path} is not a readable .npz file ({err})") from None
    params = _flat_params(backbone)
    missing = sorted(set(params) - set(arrays))
    if missing:
        raise ValueError(f"model.pretrained_backbone: {path} lacks {len(missing)} parameters, e.g. {missing[0]!r}")
    for key, var in params.items():
        if arrays[key].shape != var.shape:
            raise ValueError(f"model.pretrained_backbone: {path} entry {key!r} has shape {arrays[key].shape}, "
                             f"the model needs {var.shape} (check model.stage_sizes / base_width)")
        var[...] = jnp.asarray(arrays[key], var.dtype)
