#!/usr/bin/env bash
# How much estimation noise the servo tolerates: closed-loop trials with the oracle estimator (the true offset plus
# zero-mean Gaussian noise of the given std per axis) in the CPU default's world, judged by the current rule; under
# the default stopping rule (|estimate| < control.converge_threshold = 0.5 mm for 5 estimates) and a looser one.
#
#   bash experiments/oracle_table.sh        -> results/tables/oracle.{md,csv} (and oracle_paired.csv)
#
# Machine: 2 CPU cores. Time: ~13 min (noise 0 and 1 mm: 100 trials per screw; the others 30; the same seeds for
# every row). Trials go to runs/oracle_table/<label>/ (re-run each time).
set -euo pipefail
cd "$(dirname "$0")/.."
trials=() labels=()
# label : noise std (m) : trials per screw : stop threshold (m)
for row in oracle:0:100:0.0005 noise0.5mm:0.0005:30:0.0005 noise1mm:0.001:100:0.0005 noise2mm:0.002:30:0.0005 \
           noise4mm:0.004:30:0.0005 noise1mm_stop2mm:0.001:30:0.002 noise2mm_stop4mm:0.002:30:0.004; do
  IFS=: read -r label noise n stop <<< "$row"
  out=runs/oracle_table/$label
  .venv/bin/python experiments/evaluate.py configs/cpu_default.yaml eval.estimator=oracle eval.oracle_noise="$noise" \
    eval.trials="$n" control.converge_threshold="$stop" --out "$out"
  trials+=("$out/trials.csv") labels+=("$label")
done
.venv/bin/python experiments/eval_table.py configs/cpu_default.yaml --trials "${trials[@]}" --labels "${labels[@]}" \
  --out results/tables/oracle
