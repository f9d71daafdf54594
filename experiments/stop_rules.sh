#!/usr/bin/env bash
# Which stopping rule? Replayed from closed-loop trials that never stop on their own (control.converge_threshold=0,
# every trial runs the 15 s time limit), for the CPU learning-curve DET-MPH and the oracle with 1 and 2 mm noise
# per axis: once on selection seeds (eval.seed_offset=2000000, where a rule is chosen) and once on the test seeds
# every table uses (where the chosen rule is reported).
#
#   bash experiments/stop_rules.sh   -> results/stop_rules/cpu_{selection,test}.{md,csv,png,pdf}
#
# Needs runs/cpu_learning_curve-det_mph (python experiments/reproduce.py configs/cpu_learning_curve.yaml).
# Machine: 2 CPU cores. Time: ~25 min (the network's 2 x 90 trials ~10 min each, the oracles ~1 min each).
set -euo pipefail
cd "$(dirname "$0")/.."
run=runs/cpu_learning_curve-det_mph
[ -f "$run/train_done.json" ] || { echo "stop_rules.sh: no trained $run; run configs/cpu_learning_curve.yaml first" >&2; exit 1; }
for seeds in selection:2000000 test:1000000; do
  IFS=: read -r split offset <<< "$seeds"
  out=runs/stop_rules/$split
  never=(control.converge_threshold=0 eval.seed_offset="$offset" eval.gif_trials=0)
  .venv/bin/python experiments/evaluate.py "$run/config.yaml" "${never[@]}" --run "$run" --out "$out/det_mph"
  for noise in 1 2; do
    .venv/bin/python experiments/evaluate.py configs/cpu_default.yaml "${never[@]}" eval.estimator=oracle \
      eval.oracle_noise=0.00$noise --out "$out/noise${noise}mm"
  done
  .venv/bin/python experiments/stop_rules.py configs/cpu_default.yaml --evals "$out/det_mph" "$out/noise1mm" \
    "$out/noise2mm" --labels det_mph oracle_noise1mm oracle_noise2mm --on every median --out "results/stop_rules/cpu_$split"
done
# A replay equals running the rule: the test split's recording against the learning curve's own evaluation.
.venv/bin/python experiments/check_replay.py runs/stop_rules/test/det_mph "$run/eval"
