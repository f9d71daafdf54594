"""Label error of the kinematic labels against the simulator's truth, per realism setting.

    python experiments/label_error.py [CONFIG] [key=value ...] [--groups 30]

For each setting (calibration error size, encoder bits, alignment noise) a small dataset is generated
and |label - true_offset| is summarised for |d| < 16 mm and for all samples. This tests the paper's claim
that the zero-point calibration error cancels to second order in the labels. Writes
results/ablations/label_error.{csv,md}. Settings that only change labels need no training.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402

from research import cli  # noqa: E402
from research.config import replace  # noqa: E402
from research.data.dataset import Dataset  # noqa: E402
from research.data.generate import generate  # noqa: E402
from research.plots.dataset import label_error_stats  # noqa: E402
from research.sweep import write_table  # noqa: E402

SETTINGS = {  # name -> overrides
    "ideal (no calibration error, 24-bit encoders, no alignment noise)":
        ["scene.calibration_std=0.0", "scene.encoder_bits=24", "data.alignment_noise=0.0"],
    "calibration 3 mrad only": ["scene.encoder_bits=24", "data.alignment_noise=0.0"],
    "calibration 10 mrad only": ["scene.calibration_std=0.01", "scene.encoder_bits=24", "data.alignment_noise=0.0"],
    "14-bit encoders only": ["scene.calibration_std=0.0", "data.alignment_noise=0.0"],
    "12-bit encoders only": ["scene.calibration_std=0.0", "scene.encoder_bits=12", "data.alignment_noise=0.0"],
    "alignment noise 0.2 mm only": ["scene.calibration_std=0.0", "scene.encoder_bits=24"],
    "default realism (all of the above at defaults)": [],
}


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--groups", type=int, default=30)
    args, config = cli.parse(p)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, overrides) in enumerate(SETTINGS.items()):
            cfg = replace(config, [*overrides, f"data.groups={args.groups}", f"data.batch_groups={args.groups}"])
            ds = Dataset.open(generate(cfg.scene, cfg.data, cfg.seed, pathlib.Path(tmp) / f"{i}.h5", progress=False))
            for subset, s in label_error_stats(ds).items():
                rows.append({"setting": name, "subset": subset, "n": s["n"], "median_mm": s["median_mm"],
                             "p95_mm": s["p95_mm"], "max_mm": s["max_mm"]})
            print(rows[-2], rows[-1], flush=True)
    out = pathlib.Path("results/ablations/label_error")
    write_table(rows, out)
    md = out.with_suffix(".md")
    command = "python experiments/label_error.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    md.write_text(f"# Label error |label - true offset| (mm)\n\nMade by `{command}` ({args.groups} groups per "
                  "setting, seed of the config). Labels: nominal kinematics at encoder readings; truth: simulator.\n\n"
                  + md.read_text())
    print(md.read_text())


if __name__ == "__main__":
    main()
