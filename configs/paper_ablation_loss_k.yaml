# Ablation at paper scale: the weight k of the distance loss against the confidence loss (the paper does not give
# it; paper.yaml uses 3, the best of paper_online.yaml and of the CPU ablation).
#   SERIAL=1 bash experiments/gpu/campaign.sh start configs/paper_ablation_loss_k.yaml k1 k0.3 (k3 is
#   paper_ablation.yaml's DET-MPH, trained with the heads), then back here python experiments/sweep.py
#   configs/paper_ablation_loss_k.yaml run_root=results/ablations_paper/runs --collect (it adopts the finished
#   points, runs nothing) and python experiments/plot.py ablation configs/paper_ablation_loss_k.yaml
#   run_root=results/ablations_paper/runs results_dir=results/ablations_paper
# Machine: one H100 or H200. Time: ~2 x 7 min (the unablated point: adopted).
# Expected result (H100, one training a point, 30 trials per screw; results/ablations_paper/README.md): k = 1 / 3 SR
#   83 / 90 / 97% and 87 / 93 / 100%, CE median 1.03-1.22 and 0.75-0.96 mm, test error |d| < 16 mm 0.71 / 0.57 mm;
#   k = 0.3 not yet run. At the CPU scale (results/ablations/ablation_loss_k.*) 5.7 / 5.1 / 4.4 mm for 0.3 / 1 / 3.
base: paper_ablation.yaml
name: paper_ablation_loss_k
sweep:
  k3: []
  k1: [train.loss_k=1.0]
  k0.3: [train.loss_k=0.3]
