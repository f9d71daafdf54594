# Shared base of the CPU-scale ablations (session 5): the CPU default exactly (world, 960 groups at 160x120,
# the slim DET-MPH, 3 epochs, 30 trials per screw), so that every ablation shares the CPU default's dataset
# and its unablated point is the CPU default's DET-MPH. Not run by itself: each ablation config names this
# file under `base:` and adds a `sweep:`.
#
# Machine: 2 CPU cores. A trained point ~6.5 min, its 90 trials ~2.7 min; the dataset (cached by content) is
# the CPU default's (4.7 min if absent).
# Expected result: at this scale the network beats predicting zero at close range only modestly (CPU default:
# 4.9 vs 6.4 mm) and 30 trials per screw give SR intervals of about +-15 points, so an ablation shows large
# effects only; the open-loop panel (test-split error) is the sharper measure.
base: cpu_default.yaml
model:
  name: det_mph
eval:
  gif_trials: 0
