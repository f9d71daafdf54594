# The paper's main experiment at the paper's network input, 640x480 (configs/paper.yaml runs it at 320x240).
#
#   GPU (one H100 or H200), one model per session, DET-MPH first (experiments/gpu/paper_run.sh says how to
#   stage; each call within 30 s of the last, trainings resume from their checkpoints on a warm machine):
#     run(command="bash .device/stage5/stage.sh && CONFIG=configs/paper_640.yaml BUDGET_S=570 bash experiments/gpu/paper_run.sh train det_mph",
#         carry=[".device/stage5", ".gl"], timeout_s=600)
#     run(command="bash .device/stage5/stage.sh && CONFIG=configs/paper_640.yaml BUDGET_S=570 bash experiments/gpu/paper_run.sh all det_mph",
#         carry=[".device/stage5", ".gl"], timeout_s=600)      (finishes the training, then evaluates)
#   Here, after collect.py: python experiments/reproduce.py configs/paper_640.yaml --only det_mph
#
# Why: at 320x240 the networks' close-range error (1.2-1.3 mm) is ~2.7 head-camera pixels of 0.45 mm at the
# slot; at 640x480 a pixel spans 0.23 mm (results/pixel_footprint.md), and the paper's 0.8-1.3 mm is 3.5-5.7
# of them. If the error is a fixed number of pixels, this run halves it.
# Expected time (not yet run; from session 7's H100 run at 320x240 and the train-step benchmark at 480x640,
# 729 samples/s at batch 32 on an H200): data ~2 min (4 processes), 40 epochs ~8 min if training reaches 60%
# of the benchmark as it did at 320x240, evaluation of 300 trials ~5 min. Expected result: unknown; the
# question is whether DET-MPH's close-range error falls below 1 mm and its CE towards the paper's 0.8-1.3 mm.
base: paper.yaml
name: paper_640
scene:
  image_scale: 1.0           # 640x480, the paper's network input
model:
  stem: space_to_depth       # the same stem convolution, computed 6% faster on an H100 (results/bench/gpu_profile_train.md)
train:
  shift_pixels: 16           # the same 4% of the width as paper.yaml's 8 px at 320x240
sweep:
  det_mph: [model.name=det_mph]
  det_sph: [model.name=det_sph]
  resnet_mlp: [model.name=resnet_mlp]
