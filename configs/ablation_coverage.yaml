# Ablation: where the data points lie: the upper hemisphere around the slot (default) or also beside the head,
# below its top plane, where a closed loop whose tool touches the screw spends much of its time (data.beside_head;
# points whose bit or blade would be inside the screw or fixture are rejected). beside_head has its own dataset.
#   python experiments/sweep.py configs/ablation_coverage.yaml && python experiments/plot.py ablation configs/ablation_coverage.yaml
# Machine: 2 CPU cores. Time: ~15 min (upper_hemisphere adopts the CPU default's DET-MPH).
# Last result (results/ablations/ablation_coverage.*): no gain at this scale; the closed loop's error below the
# plane barely moved. Whether the paper-scale network gains from it needs a GPU run.
base: cpu_ablation.yaml
name: ablation_coverage
sweep:
  upper_hemisphere: []
  beside_head: [data.beside_head=true]
