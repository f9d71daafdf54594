# Ablation: network input resolution (paper: 640x480; scale 0.125 = 80x60, 0.25 = 160x120, 0.5 = 320x240).
# Each point generates its own dataset (the images differ), same seed and groups.
#   python experiments/sweep.py configs/ablation_resolution.yaml && python experiments/plot.py ablation configs/ablation_resolution.yaml
# Machine: 2 CPU cores. Time: ~75 min (scale0.25 adopts the CPU default's DET-MPH; 320x240 alone ~50 min).
# Last result (results/ablations/ablation_resolution.*): test close-range error 6.54 / 5.10 / 5.03 mm (zero 6.36):
# 80x60 learns nothing; above 160x120 no gain in 3 epochs, so it cannot say whether 640x480 helps at paper scale.
base: cpu_ablation.yaml
name: ablation_resolution
sweep:
  scale0.125: [scene.image_scale=0.125]
  scale0.25: [scene.image_scale=0.25]
  scale0.5: [scene.image_scale=0.5]
