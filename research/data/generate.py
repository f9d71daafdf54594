"""Write a dataset file of measurement groups (paper Sec. II-D) in simulation.

`generate(scene, data, seed, path)` builds the plan of the groups (`research.data.plan`), picks the
executor that `data.pipeline` names (`research.data.host` on the CPU, `research.data.device` on an
accelerator), runs it over batches of `data.batch_groups` of the file's groups (those of the splits
`data.splits` names), here or in `data.workers` processes, and appends each batch to the file in order. A batch
is a pure function of the seed and its group indices, so the file does not depend on the number of workers.
"""

from __future__ import annotations

import collections
import json
import multiprocessing
import pathlib
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from omegaconf import OmegaConf
from tqdm import tqdm

from research.data.config import DataConfig
from research.data.dataset import DatasetWriter
from research.data.device import DeviceExecutor, shared_executor
from research.data.host import HostExecutor
from research.data.plan import Plan
from research import locks
from research.provenance import provenance
from research.sim import cameras, world
from research.sim.config import SceneConfig

Executor = HostExecutor | DeviceExecutor


def executor(scene: SceneConfig, data: DataConfig, seed: int) -> Executor:
    """The executor `data.pipeline` names, of the plan of (scene, data, seed) (a device executor is built once per
    process: `device.shared_executor`)."""
    return shared_executor(scene, data, seed) if data.pipeline == "device" else HostExecutor(Plan(scene, data, seed))


def generate(scene: SceneConfig, data: DataConfig, seed: int, path: str | pathlib.Path, resume: bool = False,
             progress: bool = True) -> pathlib.Path:
    """Write the dataset of (scene, data, seed) to `path` (atomically; `resume` continues a `.partial` file),
    holding its lock (`research.locks`: another job writing it is refused)."""
    with locks.exclusive(path, "generate"):
        return _generate(scene, data, seed, path, resume, progress)


def _generate(scene: SceneConfig, data: DataConfig, seed: int, path: str | pathlib.Path, resume: bool,
              progress: bool) -> pathlib.Path:
    run = executor(scene, data, seed)
    writer = DatasetWriter(path, run.plan.height, run.plan.width, attrs(run.plan), resume=resume,
                           image_compression=data.image_compression)
    left = run.plan.file_groups[writer.groups_done:]  # the file's groups not yet written, in order
    batches = [left[a:a + data.batch_groups].tolist() for a in range(0, len(left), data.batch_groups)]
    try:
        with tqdm(total=len(run.plan.file_groups), initial=writer.groups_done, unit="group", desc="generate",
                  disable=not progress) as bar:
            for samples in _batches(run, batches):
                writer.append_group(samples)
                bar.update(1)
                bar.set_postfix(samples=writer.file["label"].shape[0])
        return writer.finish()
    finally:
        writer.close()
        run.close()


def attrs(plan: Plan) -> dict:
    """The file attributes of a dataset of `plan` (`research.data.schema.ATTRS`): the config sections it was
    made from (seed, scene, data) as YAML, provenance, the nominal model and the preprocessing."""
    config = OmegaConf.create({"seed": plan.seed, "scene": OmegaConf.structured(plan.scene),
                               "data": OmegaConf.structured(plan.data)})
    return {"config_yaml": OmegaConf.to_yaml(config), "seed": plan.seed, "provenance_json": json.dumps(provenance()),
            "nominal_mjcf": plan.world.kinematics_xml, "ee_frame": world.EE_SITE,
            "groups_total": len(plan.file_groups),
            "fovea_size": plan.scene.fovea.size,
            "preprocessing": f"resize {cameras.RESIZED} * {plan.scene.image_scale}, central crop "
                             f"{cameras.CROP} * {plan.scene.image_scale} (opencv), renderer {plan.data.renderer}"
                             + (f"; fovea windows {plan.scene.fovea.size} px square on the view at scale "
                                f"{plan.scene.fovea.scale}" if plan.scene.fovea.size else "")}


def _batches(run: Executor, batches: list[list[int]]) -> Iterator[dict[str, np.ndarray]]:
    """The groups of every batch of group indices, in order: made by `run`, or by `data.workers` processes (host
    pipeline only: the device executor has the accelerator to itself)."""
    data = run.plan.data
    workers = min(data.workers, len(batches)) if data.pipeline == "host" else 1
    if workers <= 1:
        for batch in batches:
            yield from run.groups_at(batch)
        return
    context = multiprocessing.get_context("spawn")  # a fresh interpreter: no forked JAX or OpenGL state
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker,
                             initargs=(run.plan.scene, data, run.plan.seed)) as pool:
        queue = collections.deque()
        for batch in batches:
            queue.append(pool.submit(_worker_batch, batch))
            if len(queue) > 2 * workers:  # a bounded number of batches in flight (their images are large)
                yield from queue.popleft().result()
        while queue:
            yield from queue.popleft().result()


_WORKER: Executor | None = None  # the executor of a worker process


def _start_worker(scene: SceneConfig, data: DataConfig, seed: int) -> None:
    """A generating process: the environment, its executor; it dies with the job."""
    from research.env import configure, die_with_parent

    configure()
    die_with_parent()
    global _WORKER
    _WORKER = executor(scene, data, seed)


def _worker_batch(batch: list[int]) -> list[dict[str, np.ndarray]]:
    return _WORKER.groups_at(batch)
