#!/usr/bin/env bash
# GPU profiles of the data generator and the network, one device call after staging (see
# experiments/gpu/paper_run.sh):
#
#   run(command="bash .device/stageN/stage.sh && bash experiments/gpu/profile_run.sh",
#       carry=[".device/stageN", ".gl"], timeout_s=600)
#
# PARTS (default "dispatch inference device") picks, in order:
#   dispatch  -> $OUT/bench_dispatch.md: experiments/benchmarks/bench_dispatch.py (the host's cost of passing
#                the network's parameter arrays to a jitted call that does nothing) for DET-MPH with its own
#                and with one shared backbone (295 and 235 arrays);
#   inference -> $OUT/profile_inference.md: experiments/benchmarks/profile_inference.py (batch-1 latency taken
#                apart: host->device copy, dispatch, device time, kernels per call by part and kind) for DET-MPH
#                (space-to-depth stem) as trained and fused for inference (--fused) at 240x320 and 480x640,
#                first without CUDA graphs (so the trace names each kernel's op), then with XLA's defaults;
#   device    -> $OUT/profile_device_samples.md: experiments/benchmarks/profile_device_samples.py at 320x240
#                (where a render chunk's time goes, with the render's kernels from a trace).
# Back here `python experiments/gpu/collect.py --bench /work/.device/<call>/files/*.md` files them as
# results/bench/gpu_<name>.md. BUDGET_S (default 540) bounds the call; each part gets what is left.
set -uo pipefail
source experiments/gpu/env.sh
deadline=$(( $(date +%s) + ${BUDGET_S:-540} ))
left() { echo $(( deadline - $(date +%s) )); }
gpu=$(nvidia-smi --query-gpu=name --format=csv,noheader | head -n 1)
header() { echo "Machine: $gpu, $(nproc) CPU cores; $(date -u +%F)"; echo; }
parts=" ${PARTS:-dispatch inference device} "
nographs="--xla_gpu_enable_command_buffer="

[[ "$parts" == *" dispatch "* ]] && { header
  for overrides in "" "model.share_backbone=true"; do
    echo "command: python3 experiments/benchmarks/bench_dispatch.py configs/paper.yaml $overrides"
    # shellcheck disable=SC2086  # the overrides are a list
    timeout "$(left)" python3 experiments/benchmarks/bench_dispatch.py configs/paper.yaml $overrides
    echo
  done
} 2>&1 | tee "$OUT/bench_dispatch.md"
[[ "$parts" == *" inference "* ]] && { header
  for run in "$nographs|model.stem=space_to_depth" "$nographs|model.stem=space_to_depth --fused" \
             "|model.stem=space_to_depth" "|model.stem=space_to_depth --fused"; do
    IFS='|' read -r flags overrides <<< "$run"
    [ "$(left)" -gt 30 ] || break
    echo "command: XLA_FLAGS=\"$flags\" python3 experiments/benchmarks/profile_inference.py configs/paper.yaml $overrides"
    # shellcheck disable=SC2086  # the overrides are a list
    XLA_FLAGS="$flags" timeout "$(left)" python3 experiments/benchmarks/profile_inference.py configs/paper.yaml $overrides
    echo
  done
} 2>&1 | tee "$OUT/profile_inference.md"
[ "$(left)" -gt 60 ] && [[ "$parts" == *" device "* ]] || exit 0
{ header
  args="configs/paper.yaml data.pipeline=device data.renderer=warp data.workers=1 data.batch_groups=256 data.groups=512 data.render_batch=1024"
  echo "command: python3 experiments/benchmarks/profile_device_samples.py $args"
  # shellcheck disable=SC2086  # the arguments are a list
  timeout "$(left)" python3 experiments/benchmarks/profile_device_samples.py $args
} 2>&1 | tee "$OUT/profile_device_samples.md"
