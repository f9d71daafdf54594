# Ablation: GCW decay alpha of Head2-Head4 (paper: 1), Head1 at 1.6.
#
#   python experiments/sweep.py configs/ablation_alpha_others.yaml && python experiments/plot.py ablation configs/ablation_alpha_others.yaml
#
# Machine: 2 CPU cores. Expected time: ~3 x 8 min. Expected result: results/ablations/ablation_alpha_others.png.
base: cpu_ablation.yaml
name: ablation_alpha_others
sweep:
  alpha_0.5: ["model.head_alpha=[1.6,0.5,0.5,0.5]"]
  alpha_1.0: []
  alpha_2.0: ["model.head_alpha=[1.6,2.0,2.0,2.0]"]
