# DET-MPH at paper scale (320x240) trained online on fresh groups against the same network on the 300-group file,
# at equal train steps, both made and evaluated with MuJoCo Warp's renderer (validation on the file's val split).
#   GPU (one H100 or H200), after staging (experiments/gpu/paper_run.sh), calls on one warm machine:
#     CONFIG=configs/paper_online.yaml BUDGET_S=570 bash experiments/gpu/paper_run.sh train file online   (then again
#     if a training is left), then CONFIG=configs/paper_online.yaml BUDGET_S=540 bash experiments/gpu/paper_run.sh eval file online
#   Here, after experiments/gpu/collect.py: python experiments/reproduce.py configs/paper_online.yaml
#   then: python experiments/plot.py samples configs/paper_online.yaml   (error against samples seen)
# Expected time on one H100: data ~1 min, both trainings side by side ~8 min, 30 trials per screw each ~4 min.
# Expected result: to be measured (does a stream of fresh groups lower the close-range error of the file run?).
base: paper.yaml
name: paper_online
data:
  pipeline: device              # the validation and test file, and the online stream, from the device executor
  renderer: warp
  render_batch: 1024
train:
  online:                       # used by the 'online' point: 60 fresh groups an epoch (~158 steps of 32, as the
    buffer_groups: 120          # file's ~5000 training samples give), each sample drawn 4 times on average
    reuse: 4
    epoch_groups: 60
eval:
  trials: 30                    # per screw; the 100-trial run follows if this lever helps
sweep:
  file: [model.name=det_mph]
  online: [model.name=det_mph, train.source=online]
