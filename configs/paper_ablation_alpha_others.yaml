# Ablation at paper scale: the GCW decay alpha of Head2-Head4 (paper: 1), Head1 at 1.6.
#   SERIAL=1 bash experiments/gpu/campaign.sh start configs/paper_ablation_alpha_others.yaml alpha_0.5 alpha_2.0
#   (alpha_1.0 is paper_ablation.yaml's DET-MPH, trained with the heads), then back here python experiments/sweep.py
#   configs/paper_ablation_alpha_others.yaml run_root=results/ablations_paper/runs --collect (it adopts the finished
#   points, runs nothing) and python experiments/plot.py ablation configs/paper_ablation_alpha_others.yaml
#   run_root=results/ablations_paper/runs results_dir=results/ablations_paper
# Machine: one H100 or H200. Time: ~2 x 7 min (alpha_1.0 is paper_ablation.yaml's DET-MPH: adopted once trained).
# Expected result (H100, one training a point, 30 trials per screw; results/ablations_paper/README.md): SR 87 / 90 /
#   100%, 87 / 93 / 100%, 93 / 90 / 100% for 0.5 / 1 / 2, CE median 0.95-1.11, 0.75-0.96, 0.87-0.99 mm; test error
#   |d| < 16 mm 0.62 / 0.57 / 0.60 mm. At the CPU scale (results/ablations/ablation_alpha_others.*) 5.0 / 5.1 / 5.5 mm.
base: paper_ablation.yaml
name: paper_ablation_alpha_others
sweep:
  alpha_1.0: []
  alpha_0.5: ["model.head_alpha=[1.6,0.5,0.5,0.5]"]
  alpha_2.0: ["model.head_alpha=[1.6,2.0,2.0,2.0]"]
