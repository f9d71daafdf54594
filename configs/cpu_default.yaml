# CPU default: the README's main job, the whole pipeline at a scale 2 CPU cores finish in ~30 minutes.
#
#   python experiments/reproduce.py configs/cpu_default.yaml
#
# Machine: 2 CPU cores, no GPU (like CI). Measured 2026-12-14 (session 6, fresh clone, README's first command,
# data.workers 2): 28.6 min including the set-up, 27.7 min for this command (dataset of 960 groups 2.5 min,
# three trainings, 3 x 3 x 30 closed-loop trials with tool contacts ~2.7 min per model). With one generating
# process the same job took 31.7 min (dataset 4.4 min, trainings 7.2 / 6.6 / 4.5 min); at the 30-min limit:
# keep any addition cheap. A second run gave the same table. Session 8 (fresh clone of 9ae6537, README's first
# command): 24.0 min including the set-up, dataset 2.0 min (153 samples/s), and table2.md and every training
# metric byte-identical to the committed ones. Session 9 (commit d1b4802, this command in the working
# checkout) with the generator's speed knobs below (a new dataset, key 839a8e6bf3d5): 27.1 min, dataset 1.8 min
# (175 samples/s). Session 10 (commits a61b8ba-e3e31c8, the same code; this command in the working checkout) with
# the IK's analytic Jacobian and Bitshuffle images (a new dataset, key 9cc5b8534495): 26.2 min, dataset 1.2 min (260 samples/s).
# Session 14 (commit 15fb1f2, working checkout, a VM with 7-50% CPU steal): 66.6 min; trials, table and
# training metrics the same as session 10's; metrics.jsonl now also logs val/zero_err_mm_close (6.52 mm).
# Result: results/cpu_default/ with table2.md, fig5/fig6/error-vs-distance/servo-trajectory/engagement figures
# and estimation_error.md. At this scale (160x120 images, a slim ResNet, 3 epochs) the close range is only
# partly learnt (DET-MPH's test error for |d| < 16 mm is 5.6 mm against 6.4 mm for predicting zero; session 9:
# 5.2) and the servo succeeds in one trial of six (session 10: SR 10-23% for DET-MPH, 10-30% DET-SPH, 0-17%
# ResNet+MLP, 30 trials per screw; session 9: 17-23%, 3-23%, 0-10%); the paper-scale numbers come from configs/paper.yaml
# on the GPU. Run-to-run spread:
# session 5's dataset differed from session 6's in 15 encoder readings (one step each) and some pixels by one
# grey level (the generator's IK batches changed), and DET-MPH moved from 4.9 to 5.1 mm and from SR 17 / 20 /
# 30% to 23 / 27 / 17% (M4 / M6 / M8): differences of 10 points at 30 trials are noise.
# Why many groups and few epochs: at equal steps, 960 groups instead of 240 halved the close-range
# validation error of a probe (9.4 -> 4.9 mm); the networks overfit the scenes of a small dataset.
name: cpu_default
seed: 0
scene:
  image_scale: 0.25          # 160x120 network input (paper: 640x480)
data:
  groups: 960                # 320 per screw size, ~20 points each (paper: 40 groups per screw)
  batch_groups: 48
  image_compression: bitshuffle  # Bitshuffle + LZ4 (hdf5plugin): 14% smaller than LZF, 7x faster to write: 220 -> 254
  workers: 2                 # generating processes (speed only, the file is the same): 4.4 -> 2.5 min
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
