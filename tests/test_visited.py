"""A DAgger-like dataset: a share of the points goes where a closed loop went (`data.visited`), labelled by the
same kinematics; the other points keep their draws; bad trajectories files are refused naming the key."""

import gzip
import pathlib

import numpy as np
import pytest

from research.config import ConfigError, load_config
from research.data.generate import generate
from research.data.dataset import Dataset
from research.data.plan import CANDIDATES, Plan
from research.data import visited
from research.data.schema import is_benchmark
from research.pipeline import dataset_key

TINY = ["data.groups=6", "data.points_min=3", "data.points_max=4", "data.batch_groups=3",
        "data.val_fraction=0.2", "data.test_fraction=0.2", "scene.image_scale=0.125"]
# Where a "closed loop" went, mm, torso frame: over the slot, off to one side, beside the head below its top.
VISITED_MM = np.array([[0.0, 0.0, 3.0], [4.0, 2.0, 6.0], [8.0, 0.0, -1.0]])


def write_trajectories(path: pathlib.Path, screws=(4, 6, 8), rows_mm: np.ndarray = VISITED_MM) -> str:
    """A trajectories.csv as an evaluation writes it (only the columns the data reads, plus one it ignores)."""
    lines = ["screw,tick,true_x_mm,true_y_mm,true_z_mm"]
    lines += [f"{s},{t},{x},{y},{z}" for s in screws for t, (x, y, z) in enumerate(rows_mm)]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def plan_of(overrides: list[str]) -> Plan:
    config = load_config(overrides=[*TINY, *overrides])
    return Plan(config.scene, config.data, config.seed)


def test_visited_points_take_every_candidate_from_the_closed_loop_and_the_others_keep_their_draws(tmp_path):
    path = write_trajectories(tmp_path / "trajectories.csv")
    plain = plan_of([])
    mixed = plan_of([f"data.visited={path}", "data.visited_fraction=0.5"])
    visited_rows = 0
    for index in range(6):
        a, b = plain.draw(index), mixed.draw(index)
        np.testing.assert_array_equal(a.head_q, b.head_q)
        for p in range(b.points):
            rows = slice(1 + p * CANDIDATES, 1 + (p + 1) * CANDIDATES)
            if np.array_equal(a.offsets[rows], b.offsets[rows]):
                continue
            visited_rows += 1  # a visited point: each of its candidates is one of the visited offsets
            distance_to_visited = np.abs(b.offsets[rows, None, :] - VISITED_MM[None] / 1000).max(-1).min(-1)
            assert distance_to_visited.max() < 1e-12
    assert 0 < visited_rows < sum(plain.draw(i).points for i in range(6))


def test_a_dagger_dataset_puts_its_points_where_the_closed_loop_went(tmp_path):
    """All points visited: each sample's true tip-to-slot offset lies at one of the visited offsets, up to the
    benchmark's teleoperation error and the calibration error (well under the 4.5 mm between them)."""
    config = load_config(overrides=[*TINY, f"data.visited={write_trajectories(tmp_path / 't.csv')}",
                                    "data.visited_fraction=1"])
    ds = Dataset.open(generate(config.scene, config.data, config.seed, tmp_path / "d.h5", progress=False))
    points = ~is_benchmark(ds.array("label"))
    true_mm = ds.array("true_offset")[points] * 1000
    assert len(true_mm) >= 6
    nearest = np.linalg.norm(true_mm[:, None, :] - VISITED_MM[None], axis=-1).min(-1)
    assert nearest.max() < 1.5
    assert (true_mm[:, 2] < 0).any()  # the beside-the-head state, below the slot's plane, kept (the tool clear)


def test_the_dataset_key_follows_the_files_contents_not_its_path(tmp_path):
    a = write_trajectories(tmp_path / "a.csv")
    b = write_trajectories(tmp_path / "b.csv")
    c = write_trajectories(tmp_path / "c.csv", rows_mm=VISITED_MM + 1)
    key = lambda path: dataset_key(load_config(overrides=[*TINY, f"data.visited={path}",  # noqa: E731
                                                          "data.visited_fraction=0.5"]))
    assert key(a) == key(b) != key(c)
    packed = tmp_path / "d.csv.gz"  # results keep trajectories gzipped: named by the plain name, read the same
    packed.write_bytes(gzip.compress(pathlib.Path(a).read_bytes()))
    assert key(tmp_path / "d.csv") == key(a)
    assert all((visited.load(str(tmp_path / "d.csv"), (4, 6, 8), 0.2)[s] == visited.load(a, (4, 6, 8), 0.2)[s]).all()
               for s in (4, 6, 8))


def test_bad_trajectories_are_refused_naming_the_key(tmp_path):
    with pytest.raises(ConfigError, match="data.visited"):
        load_config(overrides=[*TINY, "data.visited_fraction=0.5"])
    with pytest.raises(ConfigError, match="data.visited.*no such file"):
        plan_of([f"data.visited={tmp_path / 'none.csv'}", "data.visited_fraction=0.5"])
    (tmp_path / "bad.csv").write_text("screw,x\n4,1\n")
    with pytest.raises(ConfigError, match="data.visited.*columns"):
        plan_of([f"data.visited={tmp_path / 'bad.csv'}", "data.visited_fraction=0.5"])
    with pytest.raises(ConfigError, match="data.visited.*M8"):
        plan_of([f"data.visited={write_trajectories(tmp_path / 'no8.csv', screws=(4, 6))}", "data.visited_fraction=0.5"])
    with pytest.raises(ConfigError, match="data.visited_fraction"):
        load_config(overrides=[*TINY, "data.visited=x.csv", "data.visited_fraction=1.5"])
