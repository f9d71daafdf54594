"""Numbers reported in the paper (Xue et al.), quoted for side-by-side comparison only.

Table II: success rate (%) and convergence error (mm, mean +- std) over 100 real-robot trials.
"""

TABLE2 = {  # model -> screw -> (SR %, CE mean mm, CE std mm)
    "det_mph": {"M8": (100, 1.3, 0.6), "M6": (100, 1.0, 0.4), "M4": (93, 0.8, 0.5)},
    "det_sph": {"M8": (85, 1.5, 0.6), "M6": (89, 1.3, 0.6), "M4": (71, 1.3, 0.5)},
    "resnet_mlp": {"M8": (57, 2.4, 1.3), "M6": (50, 2.4, 0.6), "M4": (44, 2.0, 1.0)},
}
# Fig. 6b: DET-MPH reaches < 1 mm close-range error within 8 epochs, DET-SPH in about 20; at convergence
# DET-SPH's close-range error is about 1.6x DET-MPH's.
FIG6_EPOCHS_TO_1MM = {"det_mph": 8, "det_sph": 20}
FIG6_SPH_OVER_MPH = 1.6
