# A DAgger-like round at paper scale: DET-MPH trained online as paper_online's online_long, 30% of its points
# where online_long's closed loop went (its eval/trajectories.csv, on the same GPU machine). After staging and
# `CONFIG=configs/paper_online.yaml ... paper_run.sh eval online_long` on that machine:
#   CONFIG=configs/paper_dagger.yaml BUDGET_S=570 bash experiments/gpu/paper_run.sh train dagger (twice), then eval dagger
# Expected time on one H100: ~20 min. Expected result (results/paper_dagger/): SR and CE against online_long's;
# the validation file has visited points too, so compare the closed loop, not the validation error.
base: paper_online.yaml
name: paper_dagger
data:
  visited: runs/paper_online-online_long/eval/trajectories.csv
  visited_fraction: 0.3
sweep:
  dagger: [model.name=det_mph, train.source=online, train.epochs=120]
