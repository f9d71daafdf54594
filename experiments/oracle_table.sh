#!/usr/bin/env bash
# How much estimation noise the servo tolerates: closed-loop trials with the oracle estimator (the true offset plus
# zero-mean Gaussian noise of the given std per axis) in the CPU default's world, judged by the current rule.
#
#   bash experiments/oracle_table.sh        -> results/tables/oracle.{md,csv} (and oracle_paired.csv)
#
# Machine: 2 CPU cores. Time: ~15 min (noise 0 and 1 mm: 100 trials per screw; 0.5, 2 and 4 mm: 30; the same
# seeds for every row). Trials go to runs/oracle_table/noise<std>/ (re-run each time).
set -euo pipefail
cd "$(dirname "$0")/.."
trials=()
for row in 0:100 0.0005:30 0.001:100 0.002:30 0.004:30; do   # noise std (m) : trials per screw
  noise=${row%%:*} n=${row##*:} out=runs/oracle_table/noise$noise
  .venv/bin/python experiments/evaluate.py configs/cpu_default.yaml eval.estimator=oracle eval.oracle_noise="$noise" \
    eval.trials="$n" --out "$out"
  trials+=("$out/trials.csv")
done
.venv/bin/python experiments/eval_table.py configs/cpu_default.yaml --trials "${trials[@]}" --out results/tables/oracle
