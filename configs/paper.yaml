# The paper's main experiment (Table II, Fig. 6) at GPU scale: DET-MPH, DET-SPH and ResNet18+MLP on M8/M6/M4.
#
#   GPU (one H100 or H200), two calls on one warm machine (experiments/gpu/paper_run.sh says how to stage):
#                   bash experiments/gpu/paper_run.sh train det_mph det_sph resnet_mlp   (data, then 3 trainings at once)
#                   bash experiments/gpu/paper_run.sh eval det_mph det_sph resnet_mlp    (3 evaluations at once)
#   Any machine:    python experiments/reproduce.py configs/paper.yaml [--only POINT ...]   (after collect.py)
#
# Machine: one H200 and its 16 CPU cores (session 5; the H100 of session 4 gave similar times).
# Measured: data 1.9 min (300 groups, 4 processes; one process: 3.6 min); training incl. 1.7 min of compile:
# DET-MPH alone 4.6 min, DET-SPH and ResNet18+MLP side by side 4.0 and 2.4 min; evaluation (300 trials, 15
# worker processes per model): one model 2.4 min, two side by side 2.3-3.6 min. So the train call needs
# ~7-8 min for three models and the eval call ~4-5 min. Result (results/paper/table2.md, 100 trials per screw
# per model): SR 34-77%, CE 2.8-4.1 mm for all three models, against the paper's 93-100% / 0.8-1.3 mm for
# DET-MPH; results/paper/estimation_error.md says where the precision goes.
# Departures from the paper, and why: images 320x240 (half of 640x480: at full size one training alone
# would outlast a 10-minute call); no pretrained backbone can be downloaded here, so the ResNet18s train
# from scratch, which overfits the paper's 120 groups (session-1 run: train / val error 3.3 / 12.7 mm after
# 125 epochs). So: 2.5 times the groups and 25 epochs (on the CPU probe, 4x the groups at equal steps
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
  compute_dtype: bfloat16
train:
  epochs: 25                 # paper: 125 (on a third of the groups)
  batch_size: 32
  lr: 0.0001                 # paper: 1e-5 (their backbone was likely pretrained; ours trains from scratch)
  schedule: cosine
  warmup_steps: 100
  shift_pixels: 8            # random translation of each training image, pixels (4% of the width)
  checkpoint_every: 2        # a checkpoint of 30M parameters + AdamW state takes ~1 s to write
eval:
  # Session 5's Table II (results/paper/) was evaluated before the tool could touch the screw: the servo could
  # push the tip into the head or the plate (results/paper/estimation_error.md). Pinned so that those results
  # keep their key; the next GPU session should delete this line, train the three models again (checkpoints
  # do not come back from the device) and evaluate them with contacts.
  tool_contacts: false
  trials: 100                # paper
  workers: 15                # the GPU machine's 16 cores
  batch: 5                   # trials a worker steps at once; its finished rows are saved after each batch
  gif_trials: 3
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
