# DET-MPH (320x240) trained online on fresh groups against the 300-group file; data, training and closed loop
# rendered by MuJoCo Warp; points validate on the file's val split (online_40_dense4 on its own, denser file).
# GPU, after staging: CONFIG=configs/paper_online.yaml BUDGET_S=560 bash experiments/gpu/paper_run.sh train POINT ...
#   (again on the same warm machine until trained: it resumes), then `... eval POINT ...`; collect with --run-root
#   results/paper_online/runs. Here: python experiments/plot.py samples configs/paper_online.yaml run_root=results/paper_online/runs
# Expected time on one H100: data ~2 min; file + online side by side ~4 min at 20 epochs, ~2x at 40, ~6x at 120;
#   30 trials/screw ~4 min (up to ~8 with paper.yaml's eval.record_whole_trials).
# Expected result (results/paper_online/): val error |d| < 16 mm online 1.58 mm, file 1.77 (zero 6.49) at 20 epochs.
base: paper.yaml
name: paper_online
scene:
  fovea:
    size: 0                     # the 320x240 images alone, as its results were made
data:
  pipeline: device              # the validation and test file, and the online stream, from the device executor
  renderer: warp
  render_batch: 1024
  splits: [train, val, test]    # the file-trained points read its train groups
  ik_batch: 48                  # the generator its results were made with (paper.yaml's 6144 moves the IK's last bits)
train:                          # the batch-32 recipe of the paper, from the file or online (paper.yaml's is batch 256)
  source: file
  batch_size: 32
  lr_scaling: none
  loss_k: 1.0
  benchmark_weight: 1.0         # the benchmark samples in the loss, as its results were made
  checkpoint_every: 2
  epochs: 20                    # one call of ~10 minutes trains both points side by side
  online:                       # used by the 'online' points: 60 fresh groups an epoch (~158 steps of 32, as the
    batch_groups: 0             # file's ~5000 training samples give), each sample drawn 4 times on average, in
    buffer_groups: 120          # generated batches of data.batch_groups (60)
    reuse: 4
    epoch_groups: 60
eval:
  trials: 30                    # per screw; the 100-trial run follows if this lever helps
  record_whole_trials: true     # every trial to the time limit, for results/stop_rules/
sweep:
  file: [model.name=det_mph]
  online: [model.name=det_mph, train.source=online]
  file_40: [model.name=det_mph, train.epochs=40]                               # paper.yaml's 40 epochs, on the file
  online_40: [model.name=det_mph, train.source=online, train.epochs=40]     # paper.yaml's 40 epochs, online (2x `online`)
  online_40_dense4: [model.name=det_mph, train.source=online, train.epochs=40,  # ~10% of the points within 2 mm
                     "data.band_edges=[0.0,0.004,0.016,0.032,0.064,0.128]"]  # against 3% (its own val file)
  online_40_k3: [model.name=det_mph, train.source=online, train.epochs=40, train.loss_k=3.0]  # the CPU's best k
  online_long: [model.name=det_mph, train.source=online, train.epochs=120]   # 6x the samples: 7200 fresh groups
  online_long_nobench: [model.name=det_mph, train.source=online, train.epochs=120, train.benchmark_weight=0]  # do the
                                    # benchmark samples (label 0, ~5%, more than the data within 2 mm) teach a snap to 0?
  online_long_beside: [model.name=det_mph, train.source=online, train.epochs=120, data.beside_head=true]  # points
                                    # beside the head too, where the closed loop goes (its own val file: compare SR/CE)
