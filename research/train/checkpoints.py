"""Orbax checkpoints of a run: `<run_dir>/checkpoints/latest/<epoch>/` (parameters, optimiser state, meta;
for resume) and `<run_dir>/checkpoints/best/<epoch>/` (parameters, meta; for the predictor), one of each kept.

`meta` (JSON): epoch (epochs completed), step (optimiser steps done), best_score (mm, lower is better),
image_shape [H, W]. Orbax writes each checkpoint to a temporary folder and renames it when complete, so a
run killed mid-save keeps its previous checkpoint. A checkpoint that is missing or cannot be read (damaged
on disk) raises `CheckpointError`, naming its folder and epoch and the way to go on; so does a save that fails
(a full disk), which orbax reports at the next save or at the end (saves run in the background).
"""

from __future__ import annotations

import contextlib
import pathlib
from typing import Any, Iterator

import jax
import orbax.checkpoint as ocp

from research.errors import Refusal
from research.files import os_reason


class CheckpointError(Refusal, OSError):
    """A run directory's checkpoint is missing or cannot be read."""


def _manager(run_dir: pathlib.Path, which: str, create: bool = True) -> ocp.CheckpointManager:
    options = ocp.CheckpointManagerOptions(max_to_keep=1, create=create)
    return ocp.CheckpointManager((run_dir / "checkpoints" / which).resolve(), options=options)


def abstract(tree: Any) -> Any:
    """Shapes, dtypes and shardings of `tree`: the target that a restore fills in."""
    return jax.tree.map(ocp.utils.to_shape_dtype_struct, tree)


class Checkpoints:
    """The latest and best checkpoints of one run directory."""

    def __init__(self, run_dir: pathlib.Path):
        self.run_dir = run_dir
        self.latest = _manager(run_dir, "latest")
        self.best = _manager(run_dir, "best")

    def save(self, params: Any, opt_state: Any, meta: dict, best: tuple[Any, dict] | None = None) -> None:
        """Save the latest checkpoint for epoch `meta['epoch']` and, if given, `best` = (params, meta) as the
        best checkpoint for epoch `best[1]['epoch']`."""
        with self._saving(f"the latest checkpoint (epoch {meta['epoch']})"):
            self.latest.save(meta["epoch"], args=ocp.args.Composite(params=ocp.args.StandardSave(params),
                                                                    opt_state=ocp.args.StandardSave(opt_state),
                                                                    meta=ocp.args.JsonSave(meta)))
        if best is not None:
            best_params, best_meta = best
            with self._saving(f"the best checkpoint (epoch {best_meta['epoch']})"):
                self.best.save(best_meta["epoch"], args=ocp.args.Composite(
                    params=ocp.args.StandardSave(best_params), meta=ocp.args.JsonSave(best_meta)))

    @contextlib.contextmanager
    def _saving(self, what: str) -> Iterator[None]:
        """`CheckpointError` for a save that fails here or, in the background, since the last one."""
        try:
            yield
        except Exception as err:  # orbax and tensorstore raise their own kinds; the cause stays chained
            raise CheckpointError(f"saving {what} of {self.run_dir} failed, or one before it did "
                                  f"({os_reason(err)}): the checkpoints already saved are kept; make room and "
                                  "resume the run") from err

    def restore_latest(self, params: Any, opt_state: Any) -> tuple[Any, Any, dict] | None:
        """(params, opt_state, meta) of the latest checkpoint, shaped like the given trees; None if there is none."""
        epoch = self.latest.latest_step()
        if epoch is None:
            return None
        got = _restore(self.latest, self.run_dir, "latest", epoch, ocp.args.Composite(
            params=ocp.args.StandardRestore(abstract(params)), opt_state=ocp.args.StandardRestore(abstract(opt_state)),
            meta=ocp.args.JsonRestore()))
        return got["params"], got["opt_state"], dict(got["meta"])

    def close(self) -> None:
        """Wait for pending (asynchronous) saves and release the managers."""
        for which, manager in (("latest", self.latest), ("best", self.best)):
            with self._saving(f"the {which} checkpoint"):
                manager.wait_until_finished()
                manager.close()


def _restore(manager: ocp.CheckpointManager, run_dir: pathlib.Path, which: str, epoch: int, args: Any) -> Any:
    """`manager.restore(epoch, args)`, or `CheckpointError` saying which checkpoint is damaged and what to do."""
    try:
        return manager.restore(epoch, args=args)
    except Exception as err:  # orbax, tensorstore and json each raise their own kinds for a damaged file
        afresh = f"delete {run_dir} or train under another name="
        if which == "latest":
            way = f"a resume needs it, so start afresh ({afresh}); its best checkpoint may still be evaluated"
        else:
            way = (f"its latest checkpoint may still be read (Predictor.load(run_dir, 'latest')), or train afresh "
                   f"({afresh})")
        detail = (str(err).splitlines() or [""])[0].split(" See full TensorStore details")[0][:160]
        folder = run_dir / "checkpoints" / which / str(epoch)
        raise CheckpointError(f"the {which} checkpoint of {run_dir} (epoch {epoch}, {folder}) cannot be read "
                              f"({type(err).__name__}: {detail}): {way}") from err


def _saved_epoch(run_dir: pathlib.Path, which: str) -> int:
    """The epoch of a run's `which` checkpoint; `CheckpointError` if the run directory or checkpoint is missing."""
    run_dir = pathlib.Path(run_dir)
    if not run_dir.is_dir():
        raise CheckpointError(f"run directory {run_dir} " + ("is a file, not a directory" if run_dir.exists() else
                                                             "does not exist"))
    folder = run_dir / "checkpoints" / which
    epoch = _manager(run_dir, which, create=False).latest_step() if folder.is_dir() else None
    if epoch is None:
        raise CheckpointError(f"no {which} checkpoint under {folder}: {run_dir} holds no trained network "
                              "(train it first: experiments/train.py)")
    return epoch


def read_meta(run_dir: pathlib.Path, which: str = "best") -> dict:
    """The meta of a run's `which` checkpoint, read without its parameters (e.g. its image_shape [H, W])."""
    epoch = _saved_epoch(run_dir, which)
    manager = _manager(pathlib.Path(run_dir), which, create=False)
    got = _restore(manager, pathlib.Path(run_dir), which, epoch, ocp.args.Composite(meta=ocp.args.JsonRestore()))
    manager.close()
    return dict(got["meta"])


def save_best(run_dir: pathlib.Path, params: Any, meta: dict) -> None:
    """Write `params` as the best checkpoint of `run_dir` for epoch `meta['epoch']` (a network brought from
    elsewhere: `research.train.portable`); `CheckpointError` if the run already holds one."""
    if (pathlib.Path(run_dir) / "checkpoints" / "best").is_dir():
        raise CheckpointError(f"{run_dir} already holds a best checkpoint ({run_dir}/checkpoints/best): delete it "
                              "first to replace it")
    manager = _manager(pathlib.Path(run_dir), "best")
    try:
        manager.save(meta["epoch"], args=ocp.args.Composite(params=ocp.args.StandardSave(params),
                                                            meta=ocp.args.JsonSave(meta)))
        manager.wait_until_finished()
    except Exception as err:  # orbax and tensorstore raise their own kinds; the cause stays chained
        raise CheckpointError(f"saving the best checkpoint of {run_dir} failed ({os_reason(err)})") from err
    finally:
        manager.close()


def restore_params(run_dir: pathlib.Path, params: Any, which: str = "best") -> tuple[Any, dict]:
    """(params, meta) of a run's `which` ('best' or 'latest') checkpoint, shaped like `params`."""
    epoch = _saved_epoch(run_dir, which)
    manager = _manager(pathlib.Path(run_dir), which, create=False)
    got = _restore(manager, pathlib.Path(run_dir), which, epoch, ocp.args.Composite(
        params=ocp.args.StandardRestore(abstract(params)), meta=ocp.args.JsonRestore()))
    manager.close()
    return got["params"], dict(got["meta"])
