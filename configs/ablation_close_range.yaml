# Ablation: how densely the data covers the close range. Default: equal shares of the bands 0-16-32-64-128 mm,
# so ~3% of the points lie within 2 mm of the slot; dense4 adds an edge at 4 mm (~10% within 2 mm), dense2
# edges at 2, 4 and 8 mm (~14% within 2 mm). Each dense point has its own dataset (val and test included):
# compare the estimation-error table per distance bin and the closed loop, not the |d| < 16 mm mean.
#   python experiments/sweep.py configs/ablation_close_range.yaml && python experiments/plot.py ablation configs/ablation_close_range.yaml
# Machine: 2 CPU cores. Time: ~2 x 12 min (bands adopts the CPU default's DET-MPH).
# Last result (results/ablations/ablation_close_range*): open-loop median error at 0-2 mm 1.52 / 1.22 / 1.33 mm,
# 2-4 mm 2.58 / 2.20 / 2.18 (bands / dense4 / dense2), worse beyond 32 mm; closed loop unchanged (SR 0-2 of 90:
# the servo stops 5-7 mm off, a bias the denser close range does not remove at this scale).
base: cpu_ablation.yaml
name: ablation_close_range
sweep:
  bands: []
  dense4: ["data.band_edges=[0.0,0.004,0.016,0.032,0.064,0.128]"]
  dense2: ["data.band_edges=[0.0,0.002,0.004,0.008,0.016,0.032,0.064,0.128]"]
