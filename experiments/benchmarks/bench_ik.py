"""Benchmark the controller's SLSQP IK on the simulated humanoid's right arm.

    python experiments/benchmarks/bench_ik.py [CONFIG.yaml] [key=value ...] [--solves N] [--out FILE.md]

Start poses: the tool placed above the screws as in evaluation trials; targets: the end effector moved
by a 50 Hz servo step (1 mm), a 10 Hz-sized jump (1 cm) and a large one (5 cm), orientation held.
Prints a Markdown table of solve time (median, p95, ms), position residual (median, max, m), the share of
solves within `control.ik_tolerance` and the mean number of SLSQP attempts (restarts included). One process on one core.
"""

from research.env import configure

configure()

import time  # noqa: E402

import numpy as np  # noqa: E402

from common import machine_line, table_header, table_row  # noqa: E402
from research import cli  # noqa: E402
from research.config import Config  # noqa: E402
from research.control.ik import IKSolver  # noqa: E402
from research.control.kinematics import Kinematics  # noqa: E402
from research.evaluate.plant import setup_trial  # noqa: E402
from research.evaluate.trial import trial_specs  # noqa: E402
from research.sim import world  # noqa: E402

STEPS_M = {"50 Hz step (1 mm)": 0.001, "jump (1 cm)": 0.01, "jump (5 cm)": 0.05}


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--solves", type=int, default=500, help="solves per row")
    p.add_argument("--out", default=None, help="also write the table to this file (e.g. results/bench/...md)")
    args, config = cli.parse(p)
    if args.solves < 1:
        p.error(f"--solves must be >= 1, got {args.solves}")
    with cli.tee(args.out):
        _run(args.solves, config)


def _run(solves: int, config: Config) -> None:
    scene = world.build(config.scene)
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    c = config.control
    ik = IKSolver(kin, tolerance=c.ik_tolerance, restarts=c.ik_restarts, rotation_weight=c.ik_rotation_weight,
                  restart_spread=c.ik_restart_spread)
    specs = trial_specs(config.eval, list(config.scene.screws))[:20]
    starts = [setup_trial(scene, config, spec, kin).servo.q_command for spec in specs]
    rng = np.random.default_rng(0)
    print(machine_line() + "\n")
    print(table_header("targets", "solves", "median ms", "p95 ms", "median residual m", "max residual m",
                       "within tolerance %", "mean attempts"))
    for name, size in STEPS_M.items():
        times, residuals, tries = [], [], []
        for k in range(solves):
            q0 = starts[k % len(starts)]
            p0, r0 = kin.pose(q0)
            direction = rng.normal(size=3)
            target = p0 + size * direction / np.linalg.norm(direction)
            t = time.perf_counter()
            result = ik.solve(target, r0, q0)
            times.append(time.perf_counter() - t)
            residuals.append(result.position_error)
            tries.append(result.attempts)
        ms = np.array(times) * 1e3
        res = np.array(residuals)
        print(table_row(name, len(ms), f"{np.median(ms):.3f}", f"{np.percentile(ms, 95):.3f}", f"{np.median(res):.2e}",
                        f"{res.max():.2e}", f"{100 * np.mean(res <= c.ik_tolerance):.1f}", f"{np.mean(tries):.2f}"),
              flush=True)


if __name__ == "__main__":
    main()
