# Ablation: where the data points lie: the upper hemisphere around the slot (default) or also beside the head,
# below its top plane, where a closed loop whose tool touches the screw spends much of its time (data.beside_head;
# points whose bit or blade would be inside the screw or fixture are rejected). beside_head has its own dataset.
#   python experiments/sweep.py configs/ablation_coverage.yaml && python experiments/plot.py ablation configs/ablation_coverage.yaml
# Machine: 2 CPU cores. Time: ~15 min (upper_hemisphere adopts the CPU default's DET-MPH).
# Last result (results/ablations/ablation_coverage.*): beside_head converges in 38 of 90 trials against 12, SR 9 of 90
# against 2; test close-range error 5.39 mm (zero 7.01, its own test set) against 5.10 (zero 6.36).
base: cpu_ablation.yaml
name: ablation_coverage
sweep:
  upper_hemisphere: []
  beside_head: [data.beside_head=true]
