#!/usr/bin/env bash
# GPU benchmarks of the data generator and the network (experiments/benchmarks/), one device call:
#
#   run(command="bash .device/stageN/stage.sh && bash experiments/gpu/bench_run.sh",
#       carry=[".device/stageN", ".gl"], timeout_s=600)
#
# after staging (see experiments/gpu/paper_run.sh). Writes $OUT/bench_train.md (train-step samples/s and
# batch-1 latency of the paper's DET-MPH at 240x320 and 480x640; TRAIN_RUNS, default "240x320:32:20
# 240x320:128:10 480x640:32:10", gives resolution:batch:steps; TRAIN_OVERRIDES, default none, e.g.
# "model.stem=space_to_depth", is added to its config), $OUT/bench_generate.md (samples/s of the
# host pipeline at 320x240 and 640x480, classic and Warp) and $OUT/bench_generate_device.md (the device
# pipeline, data.pipeline=device, DEVICE_GROUPS (default 256) groups per batch, at DEVICE_SCALES (default
# "0.5 1.0", image scales: 320x240 and 640x480), with DEVICE_OVERRIDES (default none, e.g.
# "data.ik_jacobian=analytic") added to its config); back here
# `python experiments/gpu/collect.py --bench /work/.device/<call>/files/bench_*.md` files them under
# results/bench/. BUDGET_S (default 540) bounds the whole call; each step gets what is left. PARTS (default
# "train generate") picks the benchmarks, of "train generate device"; BENCH_GROUPS (default 120) sizes the
# host pipeline's.
set -uo pipefail
source experiments/gpu/env.sh
deadline=$(( $(date +%s) + ${BUDGET_S:-540} ))
left() { echo $(( deadline - $(date +%s) )); }
gpu=$(nvidia-smi --query-gpu=name --format=csv,noheader | head -n 1)
header() { echo "Machine: $gpu, $(nproc) CPU cores; $(date -u +%F); XLA_FLAGS=\"${XLA_FLAGS:-}\"; command: $*"; echo; }
parts=" ${PARTS:-train generate} "; groups=${BENCH_GROUPS:-120}

textra=${TRAIN_OVERRIDES:-}
[[ "$parts" == *" train "* ]] && { header "python3 experiments/benchmarks/bench_train.py configs/paper.yaml $textra --resolutions R --batch B --steps S (most wanted first)"
  for run in ${TRAIN_RUNS:-240x320:32:20 240x320:128:10 480x640:32:10}; do
    IFS=: read -r res batch steps <<< "$run"
    [ "$(left)" -gt 20 ] || break
    # shellcheck disable=SC2086  # the overrides are a list
    timeout "$(left)" python3 experiments/benchmarks/bench_train.py configs/paper.yaml $textra --resolutions "$res" --batch "$batch" --steps "$steps"
    echo
  done
} 2>&1 | grep -v -E "[0-9]+/[0-9]+ \[[0-9:]+<" | tee "$OUT/bench_train.md"
if [ "$(left)" -gt 30 ] && [[ "$parts" == *" device "* ]]; then
  dgroups=${DEVICE_GROUPS:-256}; dscales=${DEVICE_SCALES:-0.5 1.0}; dextra=${DEVICE_OVERRIDES:-}
  { header "python3 experiments/benchmarks/bench_generate.py configs/paper.yaml data.workers=1 data.renderer=warp data.pipeline=device data.batch_groups=$dgroups data.render_batch=1024 $dextra --groups $((2 * dgroups)) --scales $dscales"
    # shellcheck disable=SC2086  # the overrides and scales are lists
    timeout "$(left)" python3 experiments/benchmarks/bench_generate.py configs/paper.yaml data.workers=1 data.renderer=warp \
      data.pipeline=device "data.batch_groups=$dgroups" data.render_batch=1024 $dextra --groups $((2 * dgroups)) \
      --scales $dscales
  } 2>&1 | grep -v -E "[0-9]+/[0-9]+ \[[0-9:]+<" | tee "$OUT/bench_generate_device.md"
fi
[ "$(left)" -gt 30 ] && [[ "$parts" == *" generate "* ]] || exit 0
{ header "python3 experiments/benchmarks/bench_generate.py configs/paper.yaml data.workers=1 [data.renderer=warp data.render_batch=1024] --groups $groups --scales 0.5 1.0"
  timeout "$(left)" python3 experiments/benchmarks/bench_generate.py configs/paper.yaml data.workers=1 --groups "$groups" --scales 0.5 1.0
  echo
  timeout "$(left)" python3 experiments/benchmarks/bench_generate.py configs/paper.yaml data.workers=1 data.renderer=warp \
    data.render_batch=1024 --groups "$groups" --scales 0.5 1.0
} 2>&1 | grep -v -E "[0-9]+/[0-9]+ \[[0-9:]+<" | tee "$OUT/bench_generate.md"
