# DET-MPH (320x240) trained online on fresh groups against the 300-group file; data, training and closed loop
# rendered by MuJoCo Warp; every point validates on the file's val split. GPU, after staging, one warm machine:
#   CONFIG=configs/paper_online.yaml BUDGET_S=570 bash experiments/gpu/paper_run.sh train file online, then eval;
#   online_40: `... BUDGET_S=420 paper_run.sh train online_40`, then `BUDGET_S=480 ... eval online_40`;
#   online_long(_nobench, _beside), 120 epochs: the train call twice (it resumes), then eval. Here:
#   python experiments/reproduce.py configs/paper_online.yaml; python experiments/plot.py samples configs/paper_online.yaml
# Expected time on one H100: data ~2 min, file + online side by side ~4 min, the long ones ~12 min, 30 trials/screw
# ~4 min (up to ~8 with paper.yaml's eval.record_whole_trials; a cut-short evaluation goes on in the next call).
# Expected result (results/paper_online/): val error |d| < 16 mm online 1.58 mm, file 1.77 (zero 6.49) at 20
# epochs; the long points and the closed loop not yet run.
base: paper.yaml
name: paper_online
data:
  pipeline: device              # the validation and test file, and the online stream, from the device executor
  renderer: warp
  render_batch: 1024
train:
  epochs: 20                    # half of paper.yaml's: one call of ~10 minutes trains both points side by side
  online:                       # used by the 'online' point: 60 fresh groups an epoch (~158 steps of 32, as the
    buffer_groups: 120          # file's ~5000 training samples give), each sample drawn 4 times on average
    reuse: 4
    epoch_groups: 60
eval:
  trials: 30                    # per screw; the 100-trial run follows if this lever helps
sweep:
  file: [model.name=det_mph]
  online: [model.name=det_mph, train.source=online]
  file_40: [model.name=det_mph, train.epochs=40]                               # paper.yaml's 40 epochs, on the file
  online_40: [model.name=det_mph, train.source=online, train.epochs=40]     # paper.yaml's 40 epochs, online (2x `online`)
  online_40_dense4: [model.name=det_mph, train.source=online, train.epochs=40,  # ~10% of the points within 2 mm
                     "data.band_edges=[0.0,0.004,0.016,0.032,0.064,0.128]"]  # against 3% (its own val file)
  online_long: [model.name=det_mph, train.source=online, train.epochs=120]   # 6x the samples: 7200 fresh groups
  online_long_nobench: [model.name=det_mph, train.source=online, train.epochs=120, train.benchmark_weight=0]  # do the
                                    # benchmark samples (label 0, ~5%, more than the data within 2 mm) teach a snap to 0?
  online_long_beside: [model.name=det_mph, train.source=online, train.epochs=120, data.beside_head=true]  # points
                                    # beside the head too, where the closed loop goes (its own val file: compare SR/CE)
