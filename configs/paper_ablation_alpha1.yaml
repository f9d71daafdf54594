# Ablation at paper scale: the GCW decay alpha of Head1 (paper: 1.6), the other heads at 1.
#   SERIAL=1 bash experiments/gpu/campaign.sh start configs/paper_ablation_alpha1.yaml alpha1_1.0 alpha1_2.5
#   (alpha1_1.6 is paper_ablation.yaml's DET-MPH, trained with the heads), then back here python experiments/sweep.py
#   configs/paper_ablation_alpha1.yaml run_root=results/ablations_paper/runs --collect (it adopts the finished
#   points, runs nothing) and python experiments/plot.py ablation configs/paper_ablation_alpha1.yaml
#   run_root=results/ablations_paper/runs results_dir=results/ablations_paper
# Machine: one H100 or H200. Time: ~2 x 7 min (alpha1_1.6 is paper_ablation.yaml's DET-MPH: adopted once trained).
# Result (H100, one seed each, results/ablations_paper/): 1.0, 1.6 and 2.5 even: SR 87 / 90 / 100%, 87 / 93 / 100%,
#   90 / 90 / 100%; CE median 0.75-1.01, 0.75-0.96, 0.72-0.93 mm; val error |d| < 16 mm 0.63, 0.62, 0.60 mm. At the
#   CPU scale (results/ablations/ablation_alpha1.*) 5.0 / 5.1 / 5.3 mm test error |d| < 16 mm for 1.0 / 1.6 / 2.5.
base: paper_ablation.yaml
name: paper_ablation_alpha1
sweep:
  alpha1_1.6: []
  alpha1_1.0: ["model.head_alpha=[1.0,1.0,1.0,1.0]"]
  alpha1_2.5: ["model.head_alpha=[2.5,1.0,1.0,1.0]"]
