# Old base of the CPU-scale ablations, kept for those not yet re-run on `cpu_ablation.yaml` (gain,
# realism, resolution): their committed results in results/ablations/ came from it. Their train keys no
# longer match (train.shift_pixels was added later), so `sweep.py` would train them again: on the new base,
# once they are switched to it.
# Shorter training and fewer trials than the CPU default; not run by itself.
base: cpu_default.yaml
# The ablations ran (session 2) on the CPU default of that time: 240 groups, a base-width-16 DET with 2 + 2
# Transformer layers, in a world whose fixture showed all three screws (scene.other_screws, default off since
# session 4), with trial starts not required in view (eval.start_in_view, default on since session 4), and with
# the tool passing through the screw (eval.tool_contacts, default on since session 5). Pinned here so that their
# results stay reproducible (same stage keys).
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
  tool_contacts: false
  trials: 10
  gif_trials: 0
