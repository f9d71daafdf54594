# Do the benchmark samples (tool on the slot, label exactly 0) teach DET-MPH to snap to zero? cpu_learning_curve's
# DET-MPH setting with their loss weight 0 (train.benchmark_weight), on the same dataset, every trial recorded whole.
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml; python experiments/reproduce.py configs/cpu_nobench.yaml
# Machine: 2 CPU cores. Time: ~32 min after the learning-curve run (10 epochs, 90 trials to the time limit).
# Expected result (results/cpu_nobench/README.md, its commands): val error |d| < 16 mm 3.58 mm against 3.35; SR
# 0 / 3 / 3% against 10 / 20 / 30% under 0.5 mm x5 (27-28 of 30 time out), but 20-57% under 1-2 mm thresholds.
base: cpu_learning_curve.yaml
name: cpu_nobench
train:
  benchmark_weight: 0.0
eval:
  record_whole_trials: true
