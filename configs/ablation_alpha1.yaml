# Ablation: GCW decay alpha of Head1 (paper: 1.6), the other heads at 1.
#
#   python experiments/sweep.py configs/ablation_alpha1.yaml && python experiments/plot.py ablation configs/ablation_alpha1.yaml
#
# Machine: 2 CPU cores. Expected time: ~3 x 7 min (alpha 1.6 adopts the CPU default's DET-MPH training).
# Last result: results/ablations/ablation_alpha1.png. Open-loop test error for |d| < 16 mm
# 5.0 / 5.1 / 5.3 mm for alpha1 1.0 / 1.6 / 2.5; SR 3 / 2 / 2 of 90 (most time out): differences within noise.
base: cpu_ablation.yaml
name: ablation_alpha1
sweep:
  alpha1_1.0: ["model.head_alpha=[1.0,1.0,1.0,1.0]"]
  alpha1_1.6: []
  alpha1_2.5: ["model.head_alpha=[2.5,1.0,1.0,1.0]"]
