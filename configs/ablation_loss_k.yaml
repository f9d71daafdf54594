# Ablation: weight k of the distance loss against the confidence loss (paper: k unspecified; we use 1).
#
#   python experiments/sweep.py configs/ablation_loss_k.yaml && python experiments/plot.py ablation configs/ablation_loss_k.yaml
#
# Machine: 2 CPU cores. Expected time: ~3 x 8 min. Expected result: results/ablations/ablation_loss_k.png.
base: cpu_ablation.yaml
name: ablation_loss_k
sweep:
  k0.3: [train.loss_k=0.3]
  k1: [train.loss_k=1.0]
  k3: [train.loss_k=3.0]
