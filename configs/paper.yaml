# The paper's main experiment (Table II, Fig. 6) at GPU scale: DET-MPH, DET-SPH and ResNet18+MLP on M8/M6/M4.
#
#   GPU (one H100 or H200), two calls on one warm machine (experiments/gpu/paper_run.sh says how to stage):
#                   bash experiments/gpu/paper_run.sh train det_mph det_sph resnet_mlp   (data, then 3 trainings at once)
#                   bash experiments/gpu/paper_run.sh eval det_mph det_sph resnet_mlp    (3 evaluations at once)
#   Any machine:    python experiments/reproduce.py configs/paper.yaml [--only POINT ...]   (after collect.py)
#
# Machine: one H100 and its 16 CPU cores (session 7; session 5's H200 gave similar times).
# Measured (results/paper/logs/s7_*): data 2.9 min (300 groups, 12 processes; session 5: 1.9 min with 4, so
# keep 4); the three trainings side by side, 40 epochs incl. ~1.8 min of compile: ResNet18+MLP 4.5 min,
# DET-MPH and DET-SPH ~11 min (~770 samples/s each while sharing the card), so the train stage needs the
# first call and ~1.5 min of the second; the three evaluations side by side (300 trials each, 15 worker
# processes per model): 5.4 min. Device time of the whole run: ~18 min after staging.
# Result (results/paper/table2.md, 100 trials per screw per model): SR DET-MPH 39/63/72%, DET-SPH 58/86/89%,
# ResNet18+MLP 64/75/84% (M4/M6/M8), CE 2.0-4.6 mm, against the paper's 93-100% / 0.8-1.3 mm for DET-MPH;
# results/paper/estimation_error.md says where the precision goes.
# Departures from the paper, and why: images 320x240 (half of 640x480: at full size one training alone
# would outlast a 10-minute call); no pretrained backbone can be downloaded here, so the ResNet18s train
# from scratch, which overfits the paper's 120 groups (session-1 run: train / val error 3.3 / 12.7 mm after
# 125 epochs). So: 2.5 times the groups and 40 epochs (on the CPU probe, 4x the groups at equal steps
# halved the close-range validation error), random image shifts of up to 8 px (train.shift_pixels; on
# the CPU probe they cut validation error by 25% at equal steps), lr 1e-4 with cosine decay.
name: paper
seed: 0
scene:
  image_scale: 0.5
data:
  groups: 300                # paper: 40 measurement groups per screw (120), 15-25 points each
  batch_groups: 60
  workers: 4                 # generating processes (speed only; the GPU machine has 16 cores)
model:                       # ResNet18 per camera, d_model 256, 4 + 4 Transformer layers
  compute_dtype: bfloat16    # (model.stem=space_to_depth trains 6% faster on an H100; its results used 'conv')
train:
  epochs: 40                 # paper: 125 (on a third of the groups); session 5's 25 left train error falling
  batch_size: 32
  lr: 0.0001                 # paper: 1e-5 (their backbone was likely pretrained; ours trains from scratch)
  schedule: cosine
  warmup_steps: 100
  shift_pixels: 8            # random translation of each training image, pixels (4% of the width)
  checkpoint_every: 2        # a checkpoint of 30M parameters + AdamW state takes ~1 s to write
eval:
  trials: 100                # paper
  workers: 15                # the GPU machine's 16 cores
  batch: 5                   # trials a worker steps at once; its finished rows are saved after each batch
  gif_trials: 3
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
