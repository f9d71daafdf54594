"""A trained network as one portable file: plain arrays, readable by any NumPy, where an orbax checkpoint is a
folder whose format follows the orbax version (the GPU machine's and this one's differ).

    export_network(run_dir, "net.npz")     # the best checkpoint's parameters and meta
    import_network("net.npz", run_dir)     # back into run_dir/checkpoints/best/ (run_dir holds its config.yaml)

The file is a NumPy .npz: one float32 array per parameter, keyed by its path in the network, plus `__meta__` (JSON:
the checkpoint's meta and the config's model name). Nothing is rounded: the imported network is the same function.
DET-MPH at paper scale: 116 MiB. (Storing its matrices as bfloat16, which its bfloat16 computation casts them to,
would halve that, but XLA may keep excess precision and skip the cast: the outputs would change.)
"""

from __future__ import annotations

import json
import pathlib
import zipfile

import jax
import numpy as np

from research import files
from research.config import load_config
from research.errors import Refusal
from research.train.checkpoints import restore_params, save_best
from research.train.predictor import network_shapes

META = "__meta__"
FORMAT = 1


class NetworkFileError(Refusal, ValueError):
    """A network file that is not one this project wrote, or does not fit the run directory's network."""


def export_network(run_dir: pathlib.Path, path: pathlib.Path) -> dict:
    """Write `run_dir`'s best checkpoint to `path` (.npz, written whole or not at all); returns its meta."""
    run_dir, path = pathlib.Path(run_dir), pathlib.Path(path)
    config = load_config(run_dir / "config.yaml")
    _, shapes = network_shapes(config)
    params, meta = restore_params(run_dir, shapes, "best")
    arrays = _flat(params)
    info = {"format": FORMAT, "model": config.model.name, "meta": meta}
    arrays[META] = np.frombuffer(json.dumps(info).encode(), dtype=np.uint8)
    partial = path.with_name(path.name + ".partial")
    with open(partial, "wb") as f:
        np.savez(f, **arrays)
    partial.replace(path)
    return meta


def import_network(path: pathlib.Path, run_dir: pathlib.Path) -> dict:
    """Write the network of file `path` as `run_dir`'s best checkpoint (run_dir/config.yaml names the network it
    must fit); returns its meta. `NetworkFileError` if the file is damaged or another network's."""
    path, run_dir = pathlib.Path(path), pathlib.Path(run_dir)
    config = load_config(run_dir / "config.yaml")
    _, shapes = network_shapes(config)
    try:
        with np.load(path) as npz:
            info = json.loads(bytes(npz[META]).decode())
            stored = {k: npz[k] for k in npz.files if k != META}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:  # JSONDecodeError is a ValueError
        raise NetworkFileError(f"{path} is not a network file this project wrote ({files.os_reason(err)})") from err
    if info.get("format") != FORMAT or info.get("model") != config.model.name:
        raise NetworkFileError(f"{path} holds a {info.get('model')!r} network (format {info.get('format')}), but "
                               f"{run_dir}/config.yaml builds {config.model.name!r} (format {FORMAT})")
    expected = _flat(shapes)
    mismatched = sorted(k for k in expected.keys() | stored.keys()
                        if k not in expected or k not in stored or expected[k].shape != stored[k].shape)
    if mismatched:
        raise NetworkFileError(f"{path} does not fit the network of {run_dir}/config.yaml: {len(mismatched)} "
                               f"parameters differ in name or shape (first: {mismatched[0]})")
    save_best(run_dir, _unflat(shapes, {k: stored[k].astype(expected[k].dtype) for k in expected}), info["meta"])
    return info["meta"]


def _flat(tree) -> dict[str, np.ndarray]:
    """{path: array} of a parameter tree (arrays on the host; abstract leaves keep their shape and dtype)."""
    leaves = jax.tree_util.tree_flatten_with_path(tree)[0]
    return {jax.tree_util.keystr(path): (leaf if isinstance(leaf, jax.ShapeDtypeStruct) else np.asarray(leaf))
            for path, leaf in leaves}


def _unflat(tree, values: dict[str, np.ndarray]):
    """`tree` with each leaf replaced by `values[its path]`."""
    paths, treedef = jax.tree_util.tree_flatten_with_path(tree)
    return jax.tree_util.tree_unflatten(treedef, [values[jax.tree_util.keystr(path)] for path, _ in paths])
