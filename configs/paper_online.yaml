# DET-MPH (320x240) trained online on fresh groups against the 300-group file at equal steps; data, training and
# closed loop all rendered by MuJoCo Warp; both validate on the file's val split.
#   GPU, after staging (experiments/gpu/paper_run.sh), on one warm machine: CONFIG=configs/paper_online.yaml
#   BUDGET_S=570 bash experiments/gpu/paper_run.sh train file online, then the same with eval.
#   Here, after experiments/gpu/collect.py: python experiments/reproduce.py configs/paper_online.yaml and
#   python experiments/plot.py samples configs/paper_online.yaml (error against samples seen).
# Expected time on one H100: data ~1 min, both 20-epoch trainings side by side ~5 min, 30 trials per screw ~4 min.
# Expected result: not yet run (does a stream of fresh groups lower the file run's close-range error?).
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
  online_long: [model.name=det_mph, train.source=online, train.epochs=50]   # 2.5x the samples: 3000 fresh groups
