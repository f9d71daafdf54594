# A DAgger-like round at the CPU scale: cpu_learning_curve's DET-MPH setting, retrained from scratch on a dataset
# whose data points go, for 30% of them, where that network's own closed loop went (its eval/trajectories.csv).
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml; python experiments/reproduce.py configs/cpu_dagger.yaml
# Machine: 2 CPU cores. Time: ~45 min after the learning-curve run (data ~5 min, 10 epochs, 90 trials).
# Expected result (results/cpu_dagger/): SR and CE against cpu_learning_curve's 13 / 13 / 37%; its validation
# split has visited points too, so compare the closed loop, not the validation error.
base: cpu_learning_curve.yaml
name: cpu_dagger
data:
  visited: runs/cpu_learning_curve-det_mph/eval/trajectories.csv
  visited_fraction: 0.3
