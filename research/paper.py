"""Numbers reported in the paper (Xue et al.), quoted for side-by-side comparison only.

Table II: success rate (%) and convergence error (mm, mean +- std) over 100 real-robot trials.
"""

from __future__ import annotations

TABLE2 = {  # model -> screw -> (SR %, CE mean mm, CE std mm)
    "det_mph": {"M8": (100, 1.3, 0.6), "M6": (100, 1.0, 0.4), "M4": (93, 0.8, 0.5)},
    "det_sph": {"M8": (85, 1.5, 0.6), "M6": (89, 1.3, 0.6), "M4": (71, 1.3, 0.5)},
    "resnet_mlp": {"M8": (57, 2.4, 1.3), "M6": (50, 2.4, 0.6), "M4": (44, 2.0, 1.0)},
}
# Fig. 6b: DET-MPH reaches < 1 mm close-range error within 8 epochs, DET-SPH in about 20; at convergence
# DET-SPH's close-range error is about 1.6x DET-MPH's.
FIG6_EPOCHS_TO_1MM = {"det_mph": 8, "det_sph": 20}
FIG6_SPH_OVER_MPH = 1.6


def implied_tolerance_mm(model: str, screw: str) -> float | None:
    """The tolerance on CE (mm) within which the paper's SR of `model` on `screw` ('M4') would fall if its CE
    were normal with the reported mean and std: mean + std * Phi^-1(SR). The paper states no tolerance (a
    trial succeeds if the tip engages the slot when pushed down); this is a reading of its Table II, not a
    number it gives. None where the SR is 100% (only a lower bound) or the table has no such entry."""
    from scipy.stats import norm

    entry = TABLE2.get(model, {}).get(screw)
    if entry is None or entry[0] >= 100:
        return None
    sr, mean, std = entry
    return float(mean + std * norm.ppf(sr / 100))
