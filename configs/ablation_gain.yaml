# Ablation: output gain. DET-SPH with gain 10, 20 (paper), 40 1/m; DET-MPH with per-head gains 1/mu (paper)
# versus one shared gain of 20 1/m for every head.
#
#   python experiments/sweep.py configs/ablation_gain.yaml && python experiments/plot.py ablation configs/ablation_gain.yaml
#
# Machine: 2 CPU cores. Expected time: ~37 min (session 6: sph_gain20 and mph_inverse_mu adopt the CPU default's
# DET-SPH and DET-MPH; each other point ~12 min). Result (session 6, results/ablations/ablation_gain.png):
# per-head gains 1/mu beat one shared gain for DET-MPH (test error for |d| < 16 mm 4.9 against 5.9 mm; SR
# 17-30% against 10-20%), as the paper designs it; DET-SPH does not beat predicting zero (6.4 mm) at any
# gain at this scale (7.9 / 6.9 / 6.4 mm for 10 / 20 / 40 1/m; SR 0-23%).
base: cpu_ablation.yaml
name: ablation_gain
sweep:
  sph_gain10: [model.name=det_sph, model.single_head_gain=10]
  sph_gain20: [model.name=det_sph, model.single_head_gain=20]
  sph_gain40: [model.name=det_sph, model.single_head_gain=40]
  mph_inverse_mu: [model.head_gain=inverse_mu]
  mph_shared20: [model.head_gain=shared, model.single_head_gain=20]
