# Do the benchmark samples (tool on the slot, label exactly 0) teach DET-MPH to snap to zero? cpu_learning_curve's
# DET-MPH setting with their loss weight 0 (train.benchmark_weight), on the same dataset, every trial recorded whole.
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml; python experiments/reproduce.py configs/cpu_nobench.yaml
# Machine: 2 CPU cores. Time: ~50 min after the learning-curve run (10 epochs, 90 trials to the time limit).
# Compare: experiments/eval_table.py --trials runs/cpu_learning_curve-det_mph/eval/trials.csv
#   runs/cpu_nobench-main/eval/trials.csv --labels weight1 weight0 (and stop_rules.py on both recordings).
base: cpu_learning_curve.yaml
name: cpu_nobench
train:
  benchmark_weight: 0.0
eval:
  record_whole_trials: true
