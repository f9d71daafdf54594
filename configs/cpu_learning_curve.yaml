# The CPU default's DET-MPH trained longer (10 epochs instead of 3, the same cosine schedule stretched over
# them): how far the slim CPU network's close-range error falls below predicting zero when epochs are not cut
# to fit the main job's 30 minutes, and whether the servo gains from it.
#
#   python experiments/reproduce.py configs/cpu_learning_curve.yaml
#
# Machine: 2 CPU cores, no GPU. Expected time: ~30 min (the CPU default's dataset, cached by content, or
# 1.2 min to make it; training ~2.2 min per epoch at ~130 samples/s; 90 closed-loop trials ~3 min).
# Result: results/cpu_learning_curve/ (fig6_training.png with the predicting-zero level, training_summary.md,
# table2.md); the session that ran it wrote the numbers into the README's "Where things stand".
base: cpu_default.yaml
name: cpu_learning_curve
train:
  epochs: 10
sweep:
  det_mph: [model.name=det_mph]
