# The training recipe at the card's rate: DET-MPH online at 320x240 with loss weight k = 3 (paper_online.yaml's
# online_40_k3), at batch 32 / 128 / 256 with the peak learning rate scaled by sqrt(batch / 32) after a 100-step
# warm-up, compared at equal samples (40 epochs of 60 fresh groups, ~200k samples seen); and the long run, 10x
# those samples at batch 256 (40 epochs of 600 fresh groups, ~2.0M samples), then its closed loop.
# GPU, after staging: bash experiments/gpu/recipe_campaign.sh start, then ... wait 580 until it says done (its
#   header); collect with python experiments/gpu/collect.py ... --run-root results/paper_recipe/runs.
# Here: python experiments/plot.py samples configs/paper_recipe.yaml run_root=results/paper_recipe/runs
# Machine: one H100. Time: data ~2 min, the online benchmark ~3 min, the four trainings side by side ~13 min,
#   30 trials/screw ~4 min.
base: paper_online.yaml
name: paper_recipe
train:
  loss_k: 3.0                   # the best lever of paper_online.yaml (val error 0.99 mm at |d| < 16 mm)
  lr_scaling: sqrt              # peak lr 1e-4 x sqrt(batch / 32): 1e-4 / 2e-4 / 2.8e-4 at batch 32 / 128 / 256
  lr_base_batch: 32
  epochs: 40
  checkpoint_every: 4
eval:
  record_whole_trials: false    # trials stop on paper.yaml's rule (median of 10 estimates < 0.5 mm): half the time
sweep:
  b32: [model.name=det_mph, train.source=online]                          # = paper_online.yaml's online_40_k3
  b128: [model.name=det_mph, train.source=online, train.batch_size=128]
  b256: [model.name=det_mph, train.source=online, train.batch_size=256]
  long256: [model.name=det_mph, train.source=online, train.batch_size=256, train.online.epoch_groups=600]
