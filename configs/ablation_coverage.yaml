# Ablation: where the data points lie. The paper moves the tool "to random positions in the operational
# space"; our default draws them on the upper hemisphere around the slot (the tip above the head's top), but
# a closed loop whose tool touches the screw spends much of its time beside the head, below that plane
# (results/cpu_default/estimation_error.md: 32% of the estimates), where the upper-hemisphere data has no
# point. `data.beside_head` also places points there, down to 0.5 mm above the plate, rejecting any whose
# bit or blade would be inside the screw or the fixture. The beside_head point has its own dataset.
#
#   python experiments/sweep.py configs/ablation_coverage.yaml && python experiments/plot.py ablation configs/ablation_coverage.yaml
#
# Machine: 2 CPU cores. Expected time: ~15 min (upper_hemisphere adopts the CPU default's DET-MPH).
base: cpu_ablation.yaml
name: ablation_coverage
sweep:
  upper_hemisphere: []
  beside_head: [data.beside_head=true]
