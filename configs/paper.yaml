# The paper's main experiment (Table II, Fig. 6) at GPU scale: DET-MPH, DET-SPH and ResNet18+MLP on M8/M6/M4.
#
#   GPU (one H100), one model at a time (a call cut short is resumed by the next on the same warm machine):
#                   bash experiments/gpu/paper_run.sh all det_mph      (then det_sph, resnet_mlp)
#   Any machine:    python experiments/reproduce.py configs/paper.yaml [--only POINT ...]   (after collect.py)
#
# Machine: one H100 and its 16 CPU cores. Measured there (session 4, DET-MPH): data 3.6 min (300 groups, one
# process), compile 1.7 min, 25 epochs 2.7 min (~900 samples/s, batch 32), 300 trials on 15 workers ~3.7 min:
# ~11.7 min for the first model, more than one 10-minute call (the next call on the warm machine resumes),
# ~8 min for each further one (the dataset is cached). Result: results/paper/table2.md, 100 trials per screw
# per model, beside the paper's numbers.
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
  # Session 4's DET-MPH run (results/paper/) was evaluated before trial starts had to be in view: a quarter of
  # its starts had the tip or the slot outside a camera's view, and those produced every CE > 20 mm
  # (results/paper/table2_in_view.md splits them). Pinned so that run keeps its key; the next GPU session
  # should delete this line and run all three models (det_mph included) with in-view starts.
  start_in_view: false
  trials: 100                # paper
  workers: 15                # the GPU machine's 16 cores
  batch: 5                   # trials a worker steps at once; its finished rows are saved after each batch
  gif_trials: 3
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
