# Ablation at paper scale: the output gain. DET-SPH at gain 10, 20 (paper), 40 1/m; DET-MPH with per-head gains 1/mu
# (paper) against one shared gain of 20 1/m for every head.
#   SERIAL=1 bash experiments/gpu/campaign.sh start configs/paper_ablation_gain.yaml mph_shared20 sph_gain20
#   sph_gain10 sph_gain40 (mph_inverse_mu is paper_ablation.yaml's DET-MPH, trained with the heads), then back here
#   python experiments/sweep.py configs/paper_ablation_gain.yaml run_root=results/ablations_paper/runs --collect (it
#   adopts the finished points, runs nothing) and python experiments/plot.py ablation
#   configs/paper_ablation_gain.yaml
#   run_root=results/ablations_paper/runs results_dir=results/ablations_paper
# Machine: one H100 or H200. Time: ~4 x 7 min (the unablated point: adopted).
# Expected result: not yet run. At the CPU scale (results/ablations/ablation_gain.*) per-head gains beat one shared
#   gain (5.1 against 5.8 mm test error |d| < 16 mm) and DET-SPH did not beat predicting zero at any gain.
base: paper_ablation.yaml
name: paper_ablation_gain
sweep:
  mph_inverse_mu: []
  mph_shared20: [model.head_gain=shared, model.single_head_gain=20]
  sph_gain20: [model.name=det_sph, model.single_head_gain=20]
  sph_gain10: [model.name=det_sph, model.single_head_gain=10]
  sph_gain40: [model.name=det_sph, model.single_head_gain=40]
