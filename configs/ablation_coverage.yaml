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
# Result (session 6; results/ablations/ablation_coverage.png, _summary.md, _estimation_error.md): no gain at
# this scale. SR 17 / 20 / 30% (upper hemisphere) against 17 / 20 / 7% (beside_head) on M4 / M6 / M8, 30
# trials each; the closed loop still spent 45% of its estimates below the plane, and its error there barely
# moved (0-2 mm: 2.62 -> 2.53 mm, 2-4 mm: 3.42 -> 3.35 mm), while above the plane it grew (0-2 mm: 1.74 ->
# 2.24 mm): the slim CPU network spreads the same training over a larger region. Whether the paper-scale
# network gains from it is open (it needs a GPU run).
base: cpu_ablation.yaml
name: ablation_coverage
sweep:
  upper_hemisphere: []
  beside_head: [data.beside_head=true]
