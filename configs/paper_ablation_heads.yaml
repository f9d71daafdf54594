# Ablation at paper scale: number of perception heads (1, 2, 4, 6), two seeds each (the paper's central claim: more
# heads, each weighting its own distance band, estimate the close range better). Bands the paper's way, as
# ablation_heads.yaml's: Head2..Hn geometric up to 128 mm, Head1 the complement [0, first edge); alpha 1.6 for Head1,
# 1 for the others. Seed 1 changes the network's initialisation, the stream of fresh groups and the validation file.
#   SERIAL=1 bash experiments/gpu/campaign.sh start configs/paper_ablation_heads.yaml heads4 heads1 heads2 heads6
#   (a session), then the same for heads4_s1 heads1_s1 heads2_s1 heads6_s1 (their validation file first, ~2 min);
#   then back here python experiments/sweep.py configs/paper_ablation_heads.yaml
#   run_root=results/ablations_paper/runs --collect (it adopts the finished points, runs nothing) and python
#   experiments/plot.py ablation configs/paper_ablation_heads.yaml run_root=results/ablations_paper/runs
#   results_dir=results/ablations_paper (the seeds pooled, each seed drawn hollow; --points P ... for some).
# Machine: one H100 or H200. Time: ~4 x 7 min a seed (paper_ablation.yaml's header).
# Expected result: heads4 (paper_ablation.yaml itself) SR 87 / 93 / 100% (M4 / M6 / M8, 30 trials), val error
#   |d| < 16 mm 0.62 mm; heads1 / heads2 / heads6 67 / 83 / 83%, 77 / 77 / 90%, 97 / 90 / 100% (test error |d| < 16 mm
#   0.96 / 1.09 / 0.52 mm; results/ablations_paper/README.md); heads4_s1 90 / 97 / 100% (0.70 mm), heads1_s1
#   70 / 93 / 87% (1.08 mm); heads2_s1 and heads6_s1 not yet run. At the CPU scale (results/ablations/ablation_heads.*)
#   one or two heads did not learn the close range and four and six did (test error |d| < 16 mm 7.2 / 8.2 / 5.1 / 5.1 mm).
base: paper_ablation.yaml
name: paper_ablation_heads
sweep_seeds: [1]              # every point again at seed 1: heads4_s1, heads1_s1, ...
sweep:
  heads4: []
  heads1: ["model.head_mu=[0.064]", "model.head_sigma=[0.064]", "model.head_alpha=[1.6]"]
  heads2: ["model.head_mu=[0.032,0.096]", "model.head_sigma=[0.032,0.032]", "model.head_alpha=[1.6,1.0]"]
  heads6: ["model.head_mu=[0.002,0.006,0.012,0.024,0.048,0.096]", "model.head_sigma=[0.002,0.002,0.004,0.008,0.016,0.032]",
           "model.head_alpha=[1.6,1.0,1.0,1.0,1.0,1.0]"]
