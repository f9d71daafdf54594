#!/usr/bin/env bash
# Every CPU-scale ablation of configs/: its sweep (finished points are skipped; a point equal to a finished
# one adopts it) and its figure results/ablations/<name>.{png,pdf} with <name>_summary.csv.
#
#   bash experiments/ablations.sh [NAME ...]      (default: all; NAME as in configs/ablation_NAME.yaml)
#
# Machine: 2 CPU cores. Expected time: ~6 min a trained point (6 epochs + 30 trials), ~24 distinct points.
set -euo pipefail
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(heads close_range alpha1 alpha_others gain loss_k realism resolution coverage)
for name in "${names[@]}"; do
  config=configs/ablation_$name.yaml
  [ -f "$config" ] || { echo "ablations.sh: no $config" >&2; exit 2; }
  echo "[ablations] $name: $(date +%T)"
  .venv/bin/python experiments/sweep.py "$config"
  .venv/bin/python experiments/plot.py ablation "$config"
done
echo "[ablations] done: $(date +%T)"
