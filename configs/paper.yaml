# The paper's main experiment (Table II, Fig. 6) at GPU scale: DET-MPH, DET-SPH and ResNet18+MLP on M8/M6/M4.
#
#   GPU (one H100): bash experiments/gpu/paper_run.sh <model>   (one call per model; see that script)
#   Any machine:    python experiments/reproduce.py configs/paper.yaml
#
# Machine: one H100 (about 5 min a model: data ~0.5 min, 125 epochs ~2-4 min, 300 trials ~2 min on 16 cores).
# Expected result: results/paper/table2.md, 100 trials per screw per model, beside the paper's numbers.
# Resolution 320x240 (half the paper's 640x480): the largest at which one model's data, 125 epochs and
# evaluation fit one 10-minute GPU call.
name: paper
seed: 0
scene:
  image_scale: 0.5
data:
  groups: 120                # paper: 40 measurement groups per screw, 15-25 points each
  batch_groups: 60
model:                       # ResNet18 per camera, d_model 256, 4 + 4 Transformer layers
  compute_dtype: bfloat16
train:
  epochs: 125                # paper
  batch_size: 32
  lr: 0.0001                 # paper: 1e-5 (their backbone was likely pretrained; ours trains from scratch)
eval:
  trials: 100                # paper
  workers: 14
  batch: 25
  gif_trials: 3
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
