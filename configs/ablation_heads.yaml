# Ablation: number of perception heads (1, 2, 4, 6). Bands the paper's way: Head2..Hn geometric (each
# twice as wide as the last) up to 128 mm, Head1 the complement [0, first edge); alpha 1.6 for Head1, 1 else.
#
#   python experiments/sweep.py configs/ablation_heads.yaml && python experiments/plot.py ablation configs/ablation_heads.yaml
#
# Machine: 2 CPU cores. Expected time: ~4 x 8 min. Expected result: runs/ablation_heads/sweep_summary.md
# and results/ablations/ablation_heads.png (SR and CE vs head count).
base: cpu_ablation.yaml
name: ablation_heads
sweep:
  heads1: ["model.head_mu=[0.064]", "model.head_sigma=[0.064]", "model.head_alpha=[1.6]"]
  heads2: ["model.head_mu=[0.032,0.096]", "model.head_sigma=[0.032,0.032]", "model.head_alpha=[1.6,1.0]"]
  heads4: []
  heads6: ["model.head_mu=[0.002,0.006,0.012,0.024,0.048,0.096]", "model.head_sigma=[0.002,0.002,0.004,0.008,0.016,0.032]",
           "model.head_alpha=[1.6,1.0,1.0,1.0,1.0,1.0]"]
