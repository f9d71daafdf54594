# Ablation: the realism the labels must survive: joint zero-point calibration error (0, 3 mrad default, 10 mrad)
# and encoder resolution (12, 14 default, 18 bits). Each point has its own dataset; trials use the same seeds.
#   python experiments/sweep.py configs/ablation_realism.yaml && python experiments/plot.py ablation configs/ablation_realism.yaml
# Machine: 2 CPU cores. Time: ~40 min (calib3mrad adopts the CPU default's DET-MPH).
# Last result (results/ablations/ablation_realism.*): no knob moves the close-range error (5.03-5.23 mm, zero 6.4);
# the labels' own errors (label_error.md: 0.02-0.4 mm at close range) are an order below the network's.
base: cpu_ablation.yaml
name: ablation_realism
sweep:
  calib0: [scene.calibration_std=0.0]
  calib3mrad: []
  calib10mrad: [scene.calibration_std=0.01]
  bits12: [scene.encoder_bits=12]
  bits18: [scene.encoder_bits=18]
