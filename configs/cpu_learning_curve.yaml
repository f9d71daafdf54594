# The CPU default's DET-MPH trained longer (10 epochs instead of 3, the same cosine schedule stretched over
# them): how far the slim CPU network's close-range error falls below predicting zero when epochs are not cut
# to fit the main job's 30 minutes, and whether the servo gains from it.
#
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml
#
# Machine: 2 CPU cores, no GPU. Expected time: ~30 min at the ~130 samples/s of sessions 6-10 (the CPU
# default's dataset, cached by content, or 1.2 min to make it; ~2.2 min per epoch; 90 closed-loop trials ~3 min).
# Session 14 (commit 15fb1f2, a VM with 7-50% CPU steal, ~55 samples/s, the dataset cached): 51.5 min.
# Result (session 14): results/cpu_learning_curve/. Validation error for |d| < 16 mm 6.57 mm after epoch 1,
# 4.18 after 3 (the CPU default's 3-epoch run: 4.81, its schedule ends there), 3.52 after 5, 3.30 after 9-10,
# against 6.52 for predicting zero; it is flat from epoch 5 while the training error keeps falling (2.88 at
# epoch 10). Test split: 3.77 mm against 6.36 (the CPU default: 5.63). SR 23 / 13 / 47% for M4 / M6 / M8 (30
# trials per screw; the CPU default's DET-MPH 13 / 23 / 10%): only M8's gain is outside the intervals.
base: cpu_default.yaml
name: cpu_learning_curve
train:
  epochs: 10
sweep:
  det_mph: [model.name=det_mph]
