# Ablation: GCW decay alpha of Head2-Head4 (paper: 1), Head1 at 1.6.
#
#   python experiments/sweep.py configs/ablation_alpha_others.yaml && python experiments/plot.py ablation configs/ablation_alpha_others.yaml
#
# Machine: 2 CPU cores. Expected time: ~2 x 7 min (alpha 1 adopts the CPU default's DET-MPH training).
# Last result: results/ablations/ablation_alpha_others.png. Open-loop test error for
# |d| < 16 mm 5.0 / 5.1 / 5.5 mm for alpha 0.5 / 1 / 2; SR 4 / 2 / 1 of 90 (most time out): alpha 2
# (narrower weights) is worst at close range, 0.5 and 1 are within noise.
base: cpu_ablation.yaml
name: ablation_alpha_others
sweep:
  alpha_0.5: ["model.head_alpha=[1.6,0.5,0.5,0.5]"]
  alpha_1.0: []
  alpha_2.0: ["model.head_alpha=[1.6,2.0,2.0,2.0]"]
