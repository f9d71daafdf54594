# The CPU default's DET-MPH trained 10 epochs instead of 3 (the same cosine schedule stretched over them).
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml   (after the main job: the same dataset)
# Machine: 2 CPU cores. Time: ~50 min (~4 min per epoch, 90 closed-loop trials ~5 min), after the main job.
# Expected result (results/cpu_learning_curve/): validation error for |d| < 16 mm falls to ~3.2-3.4 mm (predicting
# zero: 6.5), slowly from epoch 6 while the training error keeps falling; SR 10-13 / 13-20 / 30-37% for M4 / M6 / M8.
base: cpu_default.yaml
name: cpu_learning_curve
train:
  epochs: 10
sweep:
  det_mph: [model.name=det_mph]
