# Shared base of the CPU-scale ablations: the CPU default world, data and network, shorter training and
# fewer trials so that a whole ablation finishes in under an hour on 2 cores. Not run by itself.
# Each ablation config names this file under `base:` and adds a `sweep:`.
base: cpu_default.yaml
model:
  name: det_mph
train:
  epochs: 6
eval:
  trials: 10
  gif_trials: 0
