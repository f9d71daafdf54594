# Ablation: weight k of the distance loss against the confidence loss (paper: k unspecified; we use 1).
#
#   python experiments/sweep.py configs/ablation_loss_k.yaml && python experiments/plot.py ablation configs/ablation_loss_k.yaml
#
# Machine: 2 CPU cores. Expected time: ~3 x 7 min (k = 1 adopts the CPU default's DET-MPH training).
# Last result: results/ablations/ablation_loss_k.png. Open-loop test error for |d| < 16 mm
# 5.7 / 5.1 / 4.4 mm and over all distances 20.8 / 16.4 / 14.0 mm for k = 0.3 / 1 / 3; converged 6 / 12 / 55
# and SR 1 / 2 / 7 of 90: k = 3 is best at every range and the only point whose trials mostly converge.
base: cpu_ablation.yaml
name: ablation_loss_k
sweep:
  k0.3: [train.loss_k=0.3]
  k1: [train.loss_k=1.0]
  k3: [train.loss_k=3.0]
