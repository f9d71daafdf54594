"""Unpack what GPU calls brought back (`<config name>.tar.gz` from run_points.py) into the run root.

    python experiments/gpu/collect.py FILE.tar.gz [...] [--run-root runs] [--route CONFIG=DIR ...]
    python experiments/gpu/collect.py --bench bench_train.md bench_generate.md [--tag h200]   (tables of bench_run.sh)
    python experiments/gpu/collect.py --bench A.md B.md --combine bench_generate_device --tag h200   (one file, A then B)

Afterwards `python experiments/reproduce.py configs/paper.yaml` finds every point finished and writes
results/paper/ from these files (it trains and evaluates nothing again). The trajectories (trajectories.csv, 2-6 MB
a point) are kept gzipped (trajectories.csv.gz; the readers take either), an evaluation's with 6 significant digits
(`rounded_csv`: a fifth of the size in all): results travel with every device call, which carries at most 64 MiB.
A finished evaluation replaces the eval/partial/ rows an earlier call brought while it ran; an earlier campaign's
campaign/ folder (its driver log, logs and suite reports) is kept as campaign.N/ when another campaign's arrives. --route sends the run
directories of a config (CONFIG-<point>/) to their own run root, for a campaign over several configs (e.g. paper_ablation_heads=results/ablations_paper/runs).
The device_cache.tar.gz.partNN files beside an archive (campaign.sh's compile caches) are joined into
.device_cache/device_cache.tar.gz, for the next machine's last stage call. Network parts beside an archive (campaign.sh's NETWORKS=1: RUN.npz.partNN
and RUN.npz.sha256) are kept in --networks (.networks/) until every part of a network is there; it is then checked against its
checksum, kept whole there as RUN.npz (for experiments/gpu/stage_networks.py) and put back as the best checkpoint
of its run directory (collected from an archive first) under its run root: evaluable here.
"""

import argparse
import csv
import gzip
import hashlib
import io
import pathlib
import re
import shutil
import sys
import tarfile


# Log noise between the tables: absl/XLA lines (e.g. CUDA timer warnings) and Warp's start-up banner.
LOG_LINE = re.compile(r"^([WIEF]\d{4} \d\d:\d\d:\d\d|Warp \d|Module |\s+\S)")
DEVICE_CACHE = pathlib.Path(".device_cache/device_cache.tar.gz")  # where env.sh looks for it on the device


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("archives", nargs="+")
    p.add_argument("--run-root", default="runs")
    p.add_argument("--route", nargs="+", default=[], metavar="CONFIG=DIR",
                   help="the run directories CONFIG-<point>/ go to DIR instead of --run-root")
    p.add_argument("--bench", action="store_true", help="the files are benchmark tables: copy them to results/bench/")
    p.add_argument("--tag", default="", help="with --bench: gpu_<name>_<tag>.md, beside the tables of other cards")
    p.add_argument("--networks", default=".networks", type=pathlib.Path,
                   help="where network parts wait until each network is whole, and the whole files stay")
    p.add_argument("--combine", default="", help="with --bench: write all the tables, in order, to gpu_<this>_<tag>.md")
    args = p.parse_args()
    if args.bench:
        out = pathlib.Path("results/bench")
        out.mkdir(parents=True, exist_ok=True)
        suffix = f"{'_' + args.tag if args.tag else ''}.md"
        tables = {table: out / f"gpu_{args.combine or pathlib.Path(table).stem}{suffix}" for table in args.archives}
        texts: dict[pathlib.Path, list[str]] = {}
        for table, target in tables.items():
            lines = pathlib.Path(table).read_text().splitlines(keepends=True)
            texts.setdefault(target, []).append("".join(line for line in lines if not LOG_LINE.match(line)))
            print(f"{table} -> {target}")
        for target, parts in texts.items():
            target.write_text("\n".join(parts))
        return
    routes = parse_routes(args.route)
    for archive in args.archives:
        with tarfile.open(archive) as tar:
            members = tar.getmembers()
            for root, chosen in destinations(members, pathlib.Path(args.run_root), routes).items():
                root.mkdir(parents=True, exist_ok=True)
                keep_earlier_campaign(root, tar, chosen)
                tar.extractall(root, members=chosen, filter="data")
                for member in chosen:
                    path = pathlib.PurePosixPath(member.name)
                    if path.name == "trajectories.csv":
                        compress(root / member.name, rounded=path.parent.name == "eval")
                drop_stale_partials(root, chosen)
                print(f"{archive} -> {root}")
        keep_device_cache(sorted(pathlib.Path(archive).parent.glob(DEVICE_CACHE.name + ".part*")))
        keep_network_parts(pathlib.Path(archive).parent, args.networks)
    restore_networks(args.networks, pathlib.Path(args.run_root), routes)


def parse_routes(routes: list[str]) -> dict[str, pathlib.Path]:
    """--route's CONFIG=DIR pairs as {config name: run root}."""
    parsed = {}
    for route in routes:
        name, sep, folder = route.partition("=")
        if not (sep and name and folder):
            raise SystemExit(f"error: --route {route!r}: write CONFIG=DIR, "
                             "e.g. paper_ablation_heads=results/ablations_paper/runs")
        parsed[name] = pathlib.Path(folder)
    return parsed


def destinations(members: list[tarfile.TarInfo], run_root: pathlib.Path,
                 routes: dict[str, pathlib.Path]) -> dict[pathlib.Path, list[tarfile.TarInfo]]:
    """The archive's members by the run root each goes to: a run directory CONFIG-<point>/ to its config's route,
    everything else (campaign/, unrouted configs' runs) to `run_root`. Lock files stay behind: they marked a job
    running on the device and mean nothing here."""
    chosen: dict[pathlib.Path, list[tarfile.TarInfo]] = {}
    for member in members:
        if member.name.endswith(".lock"):
            continue
        chosen.setdefault(root_of(pathlib.PurePosixPath(member.name).parts[0], run_root, routes), []).append(member)
    return chosen


def root_of(top: str, run_root: pathlib.Path, routes: dict[str, pathlib.Path]) -> pathlib.Path:
    """The run root of a run directory named `top` (CONFIG-<point>...): its config's route, else
    `run_root`."""
    return next((folder for name, folder in routes.items() if top.startswith(f"{name}-")), run_root)


def keep_earlier_campaign(root: pathlib.Path, tar: tarfile.TarFile, members: list[tarfile.TarInfo]) -> None:
    """Move `root`/campaign/ (an earlier campaign's driver log, logs and suite reports) aside to campaign.N/ (the
    next free N) when this archive brings another campaign's, told by the driver log's first line (the command
    and its start time); a later call of the same campaign replaces it in place."""
    log = root / "campaign" / "driver.log"
    incoming = next((m for m in members if m.name == "campaign/driver.log"), None)
    if incoming is None or not log.is_file():
        return
    first = lambda text: text.splitlines()[0] if text.strip() else ""  # noqa: E731
    if first(tar.extractfile(incoming).read().decode()) == first(log.read_text()):
        return
    n = 1
    while (root / f"campaign.{n}").exists():
        n += 1
    (root / "campaign").rename(root / f"campaign.{n}")
    print(f"{root / 'campaign'}: an earlier campaign's, kept as {root / f'campaign.{n}'}")


def drop_stale_partials(root: pathlib.Path, members: list[tarfile.TarInfo]) -> None:
    """Remove eval/partial/ (the per-worker rows of a closed loop still running when an earlier call packed it)
    from each run directory under `root` whose finished evaluation (eval_done.json) this archive brings."""
    for member in members:
        path = pathlib.PurePosixPath(member.name)
        if len(path.parts) == 2 and path.name == "eval_done.json":
            stale = root / path.parts[0] / "eval" / "partial"
            if stale.is_dir() and not any(m.name.startswith(f"{path.parts[0]}/eval/partial/") for m in members):
                shutil.rmtree(stale)


def keep_network_parts(folder: pathlib.Path, networks: pathlib.Path) -> None:
    """Copy the network parts and checksums in `folder` (a device call's files) into `networks`."""
    for part in sorted(folder.glob("*.npz.sha256")) + sorted(folder.glob("*.npz.part[0-9]*")):
        networks.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(part, networks / part.name)


def restore_networks(networks: pathlib.Path, run_root: pathlib.Path, routes: dict[str, pathlib.Path]) -> None:
    """Each network in `networks` whose parts are all there: joined, checked against its checksum, kept whole, its
    parts removed; then each whole network not yet in its run directory goes in as its best checkpoint."""
    for sums in sorted(networks.glob("*.npz.sha256")):
        digest, name, count = sums.read_text().split()
        whole, parts = networks / name, sorted(networks.glob(f"{name}.part[0-9]*"))
        if not whole.is_file() and len(parts) < int(count):
            print(f"network {name}: {len(parts)} of {count} parts here; the next waits bring the rest")
            continue
        if not whole.is_file():
            joined = b"".join(part.read_bytes() for part in parts)
            if hashlib.sha256(joined).hexdigest() != digest:
                print(f"network {name}: its {count} parts do not match their checksum: send them again "
                      "(RESEND=1 bash experiments/gpu/campaign.sh wait 1)")
                continue
            whole.write_bytes(joined)
            for part in parts:
                part.unlink()
        run_dir = root_of(name, run_root, routes) / name.removesuffix(".npz")
        if (run_dir / "checkpoints" / "best").is_dir():
            continue
        if not (run_dir / "config.yaml").is_file():
            print(f"network {name}: no run directory {run_dir} to put it in (collect its campaign.tar.gz)")
            continue
        from research.env import configure

        configure()
        from research.train.portable import import_network

        meta = import_network(whole, run_dir)
        print(f"network {whole} -> {run_dir}/checkpoints/best (epoch {meta['epoch']})")


def compress(path: pathlib.Path, rounded: bool = False) -> None:
    """Replace `path` with `<path>.gz` (no timestamp inside: the same file gives the same bytes), its decimal
    values first written to `SIGNIFICANT` digits if `rounded`."""
    text = path.read_text()
    packed = path.with_name(path.name + ".gz")
    packed.write_bytes(gzip.compress((rounded_csv(text) if rounded else text).encode(), mtime=0))
    path.unlink()


SIGNIFICANT = 6  # an evaluation's trajectories: 0.1 um at 100 mm, finer nearer the slot; signs kept


def rounded_csv(text: str) -> str:
    """CSV text with every field that is a decimal number (a '.' or an exponent in it) written to SIGNIFICANT
    digits; names, integers and empty fields as they were. Gzipped, an evaluation's trajectories shrink to under
    half: the digits past these are noise to every table made from them, and each call carries at most 64 MiB."""
    def field(value: str) -> str:
        if not any(c in value for c in ".eE") or not value.lstrip("-")[:1].isdigit():
            return value
        try:
            return f"{float(value):.{SIGNIFICANT}g}"
        except ValueError:
            return value
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows([field(v) for v in row] for row in csv.reader(io.StringIO(text)))
    return out.getvalue()


def keep_device_cache(parts: list[pathlib.Path]) -> None:
    """Join a campaign's compile caches (`parts`, in order; none: nothing to do) into DEVICE_CACHE, replacing the
    older one only once the joined file reads as a whole archive; a larger one than before may no longer fit the
    last stage's call (restage.sh cut the stages for the old size)."""
    if not parts:
        return
    before = DEVICE_CACHE.stat().st_size if DEVICE_CACHE.is_file() else 0
    DEVICE_CACHE.parent.mkdir(exist_ok=True)
    joined = DEVICE_CACHE.with_name(DEVICE_CACHE.name + ".joining")
    with open(joined, "wb") as out:
        for part in parts:
            with open(part, "rb") as piece:
                shutil.copyfileobj(piece, out)
    try:
        with tarfile.open(joined) as archive:
            archive.getmembers()
    except (tarfile.TarError, EOFError, OSError) as err:
        joined.unlink()
        print(f"collect.py: the compile caches {[p.name for p in parts]} do not join into an archive ({err}): "
              f"{DEVICE_CACHE} is left as it was", file=sys.stderr)
        return
    joined.replace(DEVICE_CACHE)
    grown = DEVICE_CACHE.stat().st_size > before
    print(f"{len(parts)} parts of {parts[0].parent / DEVICE_CACHE.name} -> {DEVICE_CACHE} (carry .device_cache with "
          "the last stage" + ("; it grew: cut the stages again, bash experiments/gpu/restage.sh)" if grown else ")"))


if __name__ == "__main__":
    main()
