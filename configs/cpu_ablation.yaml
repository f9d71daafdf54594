# Shared base of the CPU-scale ablations: the CPU default world, data and network, shorter training and
# fewer trials so that a whole ablation finishes in under an hour on 2 cores. Not run by itself.
# Each ablation config names this file under `base:` and adds a `sweep:`.
base: cpu_default.yaml
# The ablations ran (session 2) on the CPU default of that time: 240 groups, a base-width-16 DET with 2 + 2
# Transformer layers, in a world whose fixture showed all three screws (scene.other_screws, default off since
# session 4), with trial starts not required in view (eval.start_in_view, default on since session 4).
# Pinned here so that their results stay reproducible (same stage keys).
scene:
  other_screws: true
data:
  groups: 240
model:
  name: det_mph
  base_width: 16
  enc_layers: 2
  dec_layers: 2
train:
  epochs: 6
eval:
  start_in_view: false
  trials: 10
  gif_trials: 0
