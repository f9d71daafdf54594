# The paper's main experiment (Table II, Fig. 6) at GPU scale: DET-MPH, DET-SPH and ResNet18+MLP on M8/M6/M4.
#
#   GPU (one H100), one call per model (robust: nothing needs to survive between calls):
#                   bash experiments/gpu/paper_run.sh all det_mph      (then det_sph, resnet_mlp)
#   or, on a machine that stays up for two calls, all three models at once:
#                   bash experiments/gpu/paper_run.sh train det_mph det_sph resnet_mlp
#                   bash experiments/gpu/paper_run.sh eval det_mph det_sph resnet_mlp
#   Any machine:    python experiments/reproduce.py configs/paper.yaml   (after collect.py; see that script)
#
# Machine: one H100 and its 16 CPU cores. Expected time for one model: data ~1 min, compile ~2 min,
# 125 epochs ~4.5-5.5 min (~1100 samples/s measured at batch 32, before checkpoints became sparse),
# 300 trials on 15 workers ~2 min: about 9.5 of a call's 10 minutes. Not yet run end to end.
# Expected result: results/paper/table2.md, 100 trials per screw per model, beside the paper's numbers.
# Resolution 320x240 (half the paper's 640x480): at 640x480 one training alone would outlast a call.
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
  checkpoint_every: 5        # a checkpoint of 30M parameters + AdamW state takes ~1 s to write
eval:
  trials: 100                # paper
  workers: 15                # the GPU machine's 16 cores (3 models evaluated at once share them)
  batch: 25
  gif_trials: 3
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
