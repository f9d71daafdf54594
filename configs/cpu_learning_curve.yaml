# The CPU default's DET-MPH trained 10 epochs instead of 3 (the same cosine schedule stretched over them).
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml   (after the main job: the same dataset)
# Machine: 2 CPU cores. Time: ~30 min (~2.2 min per epoch, 90 closed-loop trials ~3 min).
# Expected result (results/cpu_learning_curve/): validation error for |d| < 16 mm falls to ~3.3 mm (predicting
# zero: 6.5), flat from epoch 5 while the training error keeps falling; SR 17 / 13 / 40% for M4 / M6 / M8.
base: cpu_default.yaml
name: cpu_learning_curve
train:
  epochs: 10
sweep:
  det_mph: [model.name=det_mph]
