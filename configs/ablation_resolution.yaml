# Ablation: network input resolution (the paper uses 640x480; scale 0.125 = 80x60, 0.25 = 160x120,
# 0.5 = 320x240). Each point generates its own dataset (images differ), same seed and groups.
#
#   python experiments/sweep.py configs/ablation_resolution.yaml && python experiments/plot.py ablation configs/ablation_resolution.yaml
#
# Machine: 2 CPU cores. Expected time: ~40 min (320x240 trains ~4x slower). Expected result:
# results/ablations/ablation_resolution.png.
base: cpu_ablation_session2.yaml
name: ablation_resolution
sweep:
  scale0.125: [scene.image_scale=0.125]
  scale0.25: [scene.image_scale=0.25]
  scale0.5: [scene.image_scale=0.5, train.epochs=3]
