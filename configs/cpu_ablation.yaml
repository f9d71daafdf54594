# Shared base of the CPU-scale ablations: the CPU default exactly (960 groups at 160x120, the slim DET-MPH,
# 3 epochs, 30 trials per screw), so that every ablation shares its dataset and its unablated point is the CPU
# default's DET-MPH. Not run by itself: each ablation names this file under `base:` and adds a `sweep:`.
# Machine: 2 CPU cores. A trained point ~6.5 min, its 90 trials ~3 min.
# Expected result: the close range is learnt only modestly at this scale and 30 trials per screw give SR intervals
# of about +-15 points, so an ablation shows large effects only; its open-loop panel is the sharper measure.
base: cpu_default.yaml
model:
  name: det_mph
eval:
  gif_trials: 0
