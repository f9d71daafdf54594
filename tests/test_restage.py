"""experiments/gpu/restage.sh, which cuts `.device/` into stages that each fit one device call beside the working
tree: on a fake `.device/` of sparse pieces, every piece lands in one stage, each stage fits its call, and the last
stage has room for `.gl` and `.device_cache`, which ride with it."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
MIB = 1024 * 1024
CALL = 60 * MIB  # restage.sh's budget of one call, the working tree included
STAGE_SH = "#!/usr/bin/env bash\nset -euo pipefail\npython3 -m pip install --target /tmp/site \"$S\"/*.whl\n"


def sparse(path: pathlib.Path, size: int) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        f.truncate(size)


def fake_checkout(tmp_path: pathlib.Path, cache_bytes: int) -> pathlib.Path:
    """A git repository with a tracked file (and a tracked file deleted from the working tree), `.gl`,
    `.device_cache` and a `.device/` as pack.sh leaves it: pieces in stage folders, each with stage.sh."""
    repo = tmp_path / "repo"
    (repo / "experiments/gpu").mkdir(parents=True)
    shutil.copy(ROOT / "experiments/gpu/restage.sh", repo / "experiments/gpu/restage.sh")
    (repo / "tracked.txt").write_text("x" * 1000)
    (repo / "deleted.txt").write_text("gone")
    (repo / ".gitignore").write_text(".device/\n.gl/\n.device_cache/\n")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(repo)]
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    subprocess.run(git + ["add", "-A"], check=True)
    subprocess.run(git + ["commit", "-qm", "tree"], check=True)
    (repo / "deleted.txt").unlink()
    pieces = {"stage1": {"a.whl": 25 * MIB, "b.whl": 25 * MIB, "warp.so.xz.part00": 5 * MIB},
              "stage2": {"c.whl": 20 * MIB, "boost.whl": 65 * MIB, "warp_rest.tar.xz": 1 * MIB}}
    for stage, files in pieces.items():
        for name, size in files.items():
            sparse(repo / ".device" / stage / name, size)
        (repo / ".device" / stage / "stage.sh").write_text(STAGE_SH)
    (repo / ".device/STAGES").write_text("2\n")
    sparse(repo / ".gl/libgl.deb", 1 * MIB)
    sparse(repo / ".device_cache/device_cache.tar.gz", cache_bytes)
    return repo


def whole(name: str) -> str:
    """The piece a file of a stage is, or is a part of (boost.whl.part01 -> boost.whl)."""
    return name.split(".part")[0]


def stage_bytes(stage: pathlib.Path) -> int:
    return sum(p.stat().st_size for p in stage.iterdir() if p.name not in ("stage.sh", "MANIFEST"))


@pytest.mark.parametrize("cache_mib", [8, 45])
def test_every_stage_fits_its_call_and_the_last_carries_gl_and_the_cache(tmp_path, cache_mib):
    if shutil.which("git") is None:
        pytest.skip("no git")
    repo = fake_checkout(tmp_path, cache_mib * MIB)
    before = {whole(p.name): p.stat().st_size for p in (repo / ".device").glob("stage*/*") if p.name != "stage.sh"}
    subprocess.run(["bash", "experiments/gpu/restage.sh"], cwd=repo, check=True, capture_output=True,
                   env={**os.environ, "LC_ALL": "C"})
    count = int((repo / ".device/STAGES").read_text())
    stages = [repo / ".device" / f"stage{i}" for i in range(1, count + 1)]
    assert sorted(p.name for p in (repo / ".device").iterdir()) == sorted(["STAGES"] + [s.name for s in stages])
    tree = 1000 + len(".device/\n.gl/\n.device_cache/\n")  # tracked.txt and .gitignore; deleted.txt is not carried
    extras = (1 + cache_mib) * MIB
    for stage in stages:
        assert (stage / "stage.sh").exists() and (stage / "MANIFEST").exists()
        assert tree + stage_bytes(stage) + (extras if stage == stages[-1] else 0) <= CALL
    # and only the last is charged for them: the others fill the call (the cut boost wheel's first part does)
    assert max(tree + stage_bytes(stage) for stage in stages[:-1]) + extras > CALL
    # every piece of pack.sh's is there whole or in parts, each in one stage, and MANIFEST names them all
    placed: dict[str, int] = {}
    for stage in stages:
        for p in stage.iterdir():
            if p.name not in ("stage.sh", "MANIFEST"):
                placed[whole(p.name)] = placed.get(whole(p.name), 0) + p.stat().st_size
    assert placed == before
    manifest = {line.split()[1] for line in (stages[0] / "MANIFEST").read_text().splitlines()}
    assert manifest == {p.name for s in stages for p in s.iterdir() if p.name not in ("stage.sh", "MANIFEST")}
    assert any(p.name == "boost.whl.part01" for s in stages for p in s.iterdir())  # larger than a stage: cut
    assert "restage.sh" in (stages[0] / "stage.sh").read_text()  # joins the wheels it cut before pip installs
