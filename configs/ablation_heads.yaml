# Ablation: number of perception heads (1, 2, 4, 6). Bands the paper's way: Head2..Hn geometric (each twice as
# wide as the last) up to 128 mm, Head1 the complement [0, first edge); alpha 1.6 for Head1, 1 for the others.
#   python experiments/sweep.py configs/ablation_heads.yaml && python experiments/plot.py ablation configs/ablation_heads.yaml
# Machine: 2 CPU cores. Time: ~4 x 8 min (heads4 adopts the CPU default's DET-MPH training).
# Last result (results/ablations/ablation_heads.*): test close-range error 7.2 / 8.2 / 5.1 / 5.1 mm for 1 / 2 / 4 / 6
# heads (predicting zero: 6.4): one or two heads do not learn the close range at this scale, four and six do;
# SR 0 / 0 / 2 / 8% of 90 (under 0.5 mm x5 most trials time out: the closed loop tells little at this scale).
base: cpu_ablation.yaml
name: ablation_heads
sweep:
  heads1: ["model.head_mu=[0.064]", "model.head_sigma=[0.064]", "model.head_alpha=[1.6]"]
  heads2: ["model.head_mu=[0.032,0.096]", "model.head_sigma=[0.032,0.032]", "model.head_alpha=[1.6,1.0]"]
  heads4: []
  heads6: ["model.head_mu=[0.002,0.006,0.012,0.024,0.048,0.096]", "model.head_sigma=[0.002,0.002,0.004,0.008,0.016,0.032]",
           "model.head_alpha=[1.6,1.0,1.0,1.0,1.0,1.0]"]
