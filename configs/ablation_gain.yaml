# Ablation: output gain. DET-SPH with gain 10, 20 (paper), 40 1/m; DET-MPH with per-head gains 1/mu (paper)
# against one shared gain of 20 1/m for every head.
#   python experiments/sweep.py configs/ablation_gain.yaml && python experiments/plot.py ablation configs/ablation_gain.yaml
# Machine: 2 CPU cores. Time: ~37 min (sph_gain20 and mph_inverse_mu adopt the CPU default's trainings).
# Last result (results/ablations/ablation_gain.*): per-head gains 1/mu beat one shared gain for DET-MPH (5.1
# against 5.8 mm test close-range error); DET-SPH (7.1 / 6.4 / 6.6 mm at gain 10 / 20 / 40) does not beat
# predicting zero (6.4) at any gain at this scale; SR 0-5 of 90 everywhere (most trials time out).
base: cpu_ablation.yaml
name: ablation_gain
sweep:
  sph_gain10: [model.name=det_sph, model.single_head_gain=10]
  sph_gain20: [model.name=det_sph, model.single_head_gain=20]
  sph_gain40: [model.name=det_sph, model.single_head_gain=40]
  mph_inverse_mu: [model.head_gain=inverse_mu]
  mph_shared20: [model.head_gain=shared, model.single_head_gain=20]
