# The training recipe at the card's rate: DET-MPH online at 320x240 with loss weight k = 3 (paper_online.yaml's
# online_40_k3), at batch 32 / 128 / 256 with the peak learning rate scaled by sqrt(batch / 32) after a 100-step
# warm-up, compared at equal samples (40 epochs of 60 fresh groups, ~200k samples seen); and the long run, 10x
# those samples at batch 256 (40 epochs of 600 fresh groups, ~2.0M samples), then its closed loop.
# GPU, after staging: BENCH_ROWS="0.5:256:4:60 0.5:128:4:60 0.5:32:4:60 0.5:256:1:60 0.5:128:1:60 0.5:32:1:60"
#   bash experiments/gpu/campaign.sh start configs/paper_recipe.yaml b32 long256 b128 b256, then ... wait 580 until
#   it says done (its header); collect with python experiments/gpu/collect.py ... --run-root results/paper_recipe/runs.
# Here: python experiments/plot.py samples configs/paper_recipe.yaml run_root=results/paper_recipe/runs
#   --bench results/bench/online_train.json
# Machine: one H200. Time: data 2 min, the online benchmark 5 min, b32 / b128 / b256 side by side with long256 6-7
#   min, long256 21 min in all (alone from minute 7, ~2.1k samples/s), 30 trials/screw ~4 min.
# Result (results/paper_recipe/): val error |d| < 16 mm 1.00 / 1.24 / 1.30 mm at batch 32 / 128 / 256 (~200k samples);
#   long256 0.49 mm at 2.05M samples, still falling (10% over the last quarter). Its closed loop did not run yet.
base: paper_online.yaml
name: paper_recipe
data:
  splits: [train, val, test]  # the file its results were made with (paper.yaml's holds val and test only)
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
