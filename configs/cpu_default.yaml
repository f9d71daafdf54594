# CPU default: the README's main job, the whole pipeline at a scale 2 CPU cores finish in ~30 minutes.
#   python experiments/reproduce.py configs/cpu_default.yaml
# Machine: 2 CPU cores, no GPU (like CI). Time: ~25-30 min including the set-up (dataset of 960 groups ~1-2 min,
# three trainings of 3 epochs, 3 x 3 x 30 closed-loop trials with tool contacts ~3 min per model).
# Expected result (results/cpu_default/): the close range only partly learnt at 160x120 with a slim network
# (DET-MPH's validation error for |d| < 16 mm ~4.7-4.9 mm against 6.5 for predicting zero; the figure depends on
# the processor's vector instructions, README "What reproduces where"), few trials converge, SR 0-7% (30 trials per
# screw, a timeout fails). Many groups and few epochs: at equal steps 960 groups instead of
# 240 halved the close-range error; the networks overfit the scenes of a small dataset.
name: cpu_default
seed: 0
scene:
  image_scale: 0.25          # 160x120 network input (paper: 640x480)
data:
  groups: 960                # 320 per screw size, ~20 points each (paper: 40 groups per screw)
  batch_groups: 48
  image_compression: bitshuffle  # Bitshuffle + LZ4 (hdf5plugin): 14% smaller than LZF, 7x faster to write: 220 -> 254
  workers: 2                 # generating processes (speed only, the arrays are the same): 4.4 -> 2.5 min
model:                       # a slim DET: a three-stage ResNet with one block per stage, base width 8
  stage_sizes: [1, 1, 1]     # three stages: stride-16 feature maps (10x8 tokens per camera at 160x120)
  base_width: 8
  d_model: 64
  num_heads: 4
  enc_layers: 1
  dec_layers: 1
  ff_dim: 128
  mlp_hidden: 64
  dropout: 0.0
train:
  epochs: 3
  batch_size: 32
  lr: 0.0005                 # paper: 1e-5 for the full-size network over 125 epochs
  schedule: cosine
  warmup_steps: 50
eval:
  trials: 30                 # per screw (paper: 100)
  workers: 2
  gif_trials: 3
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
