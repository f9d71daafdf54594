# Ablation at paper scale: the GCW decay alpha of Head2-Head4 (paper: 1), Head1 at 1.6.
#   SERIAL=1 bash experiments/gpu/campaign.sh start configs/paper_ablation_alpha_others.yaml alpha_0.5 alpha_2.0
#   (alpha_1.0 is paper_ablation.yaml's DET-MPH, trained with the heads), then back here python experiments/sweep.py
#   configs/paper_ablation_alpha_others.yaml run_root=results/ablations_paper/runs --collect (it adopts the finished
#   points, runs nothing) and python experiments/plot.py ablation configs/paper_ablation_alpha_others.yaml
#   run_root=results/ablations_paper/runs results_dir=results/ablations_paper
# Machine: one H100 or H200. Time: ~2 x 7 min (alpha_1.0 is paper_ablation.yaml's DET-MPH: adopted once trained).
# Expected result: not yet run. At the CPU scale (results/ablations/ablation_alpha_others.*) 5.0 / 5.1 / 5.5 mm test
#   error |d| < 16 mm for 0.5 / 1 / 2: the narrowest weights worst at close range.
base: paper_ablation.yaml
name: paper_ablation_alpha_others
sweep:
  alpha_1.0: []
  alpha_0.5: ["model.head_alpha=[1.6,0.5,0.5,0.5]"]
  alpha_2.0: ["model.head_alpha=[1.6,2.0,2.0,2.0]"]
