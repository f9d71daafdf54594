# A DAgger-like round at the CPU scale: cpu_learning_curve's DET-MPH setting, retrained from scratch on a dataset
# whose data points go, for 30% of them, where that network's own closed loop went (its eval/trajectories.csv).
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml; python experiments/reproduce.py configs/cpu_dagger.yaml
# Machine: 2 CPU cores. Time: ~45-60 min after the learning-curve run (data ~5 min, 10 epochs, 90 trials).
# Expected result (results/cpu_dagger/): SR 27 / 20 / 50% against the learning curve's 10 / 20 / 30% (McNemar p
# 0.18 / 1 / 0.15: eval_table.py --labels, against_learning_curve.md); its val and test splits hold visited points
# too, so compare the closed loop, not their errors. Another learning-curve network gives other visited states.
base: cpu_learning_curve.yaml
name: cpu_dagger
data:
  visited: runs/cpu_learning_curve-det_mph/eval/trajectories.csv
  visited_fraction: 0.3
