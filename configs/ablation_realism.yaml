# Ablation: the realism knobs the paper's labels must survive: joint zero-point calibration error
# (0, 3 mrad default, 10 mrad) and encoder resolution (12, 14 default, 18 bits). Each point has its own
# dataset (the labels change); trials use the same seeds.
#
#   python experiments/sweep.py configs/ablation_realism.yaml && python experiments/plot.py ablation configs/ablation_realism.yaml
#
# Machine: 2 CPU cores. Expected time: ~5 x 10 min. Expected result: results/ablations/ablation_realism.png;
# label error grows with encoder coarseness, hardly with calibration error (the paper's second-order claim).
base: cpu_ablation_session2.yaml
name: ablation_realism
sweep:
  calib0: [scene.calibration_std=0.0]
  calib3mrad: []
  calib10mrad: [scene.calibration_std=0.01]
  bits12: [scene.encoder_bits=12]
  bits18: [scene.encoder_bits=18]
