# Ablation: how densely the data covers the close range. Default: equal shares of the bands 0-16-32-64-128 mm,
# so ~3% of the points lie within 2 mm of the slot; dense4 adds an edge at 4 mm (~10% within 2 mm), dense2
# edges at 2, 4 and 8 mm (~14% within 2 mm). Each dense point has its own dataset (val and test included):
# compare the estimation-error table per distance bin and the closed loop, not the |d| < 16 mm mean.
#   python experiments/sweep.py configs/ablation_close_range.yaml && python experiments/plot.py ablation configs/ablation_close_range.yaml
# Machine: 2 CPU cores. Time: ~2 x 12 min (bands adopts the CPU default's DET-MPH).
base: cpu_ablation.yaml
name: ablation_close_range
sweep:
  bands: []
  dense4: ["data.band_edges=[0.0,0.004,0.016,0.032,0.064,0.128]"]
  dense2: ["data.band_edges=[0.0,0.002,0.004,0.008,0.016,0.032,0.064,0.128]"]
