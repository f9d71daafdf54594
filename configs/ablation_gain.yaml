# Ablation: output gain. DET-SPH with gain 10, 20 (paper), 40 1/m; DET-MPH with per-head gains 1/mu (paper)
# versus one shared gain of 20 1/m for every head.
#
#   python experiments/sweep.py configs/ablation_gain.yaml && python experiments/plot.py ablation configs/ablation_gain.yaml
#
# Machine: 2 CPU cores. Expected time: ~5 x 8 min. Expected result: results/ablations/ablation_gain.png.
base: cpu_ablation.yaml
name: ablation_gain
sweep:
  sph_gain10: [model.name=det_sph, model.single_head_gain=10]
  sph_gain20: [model.name=det_sph, model.single_head_gain=20]
  sph_gain40: [model.name=det_sph, model.single_head_gain=40]
  mph_inverse_mu: [model.head_gain=inverse_mu]
  mph_shared20: [model.head_gain=shared, model.single_head_gain=20]
