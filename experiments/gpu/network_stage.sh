#!/usr/bin/env bash
# Runs ON the GPU machine, from a stage folder that experiments/gpu/stage_networks.py made here (.netstage/stageK/):
# each call carries one stage; the pieces wait in /tmp/netstage while the machine stays warm (30 s after a call).
# When every piece of MANIFEST is there, the payload is checked and each network goes into its run directory
# under runs/ (its small files, and its best checkpoint from the network file), so that campaign.sh finds it trained.
# The device packages must be installed first (.device's stages). NETSTAGE and SITE name the waiting room and the
# packages' folder (defaults /tmp/netstage, /tmp/site).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
S=${NETSTAGE:-/tmp/netstage}
mkdir -p "$S"
cmp -s "$here/MANIFEST" "$S/MANIFEST" || rm -rf "${S:?}"/*  # pieces of another payload: start over
for f in "$here"/*; do [ "$(basename "$f")" = stage.sh ] || cp -f "$f" "$S/"; done
read -r digest count < "$S/MANIFEST"
have=$(ls "$S" | grep -c '^payload\.tar\.part' || true)
if (( have < count )); then
  echo "networks: staged $(basename "$here"), $have of $count pieces (carry the next stage within 30 s)"; exit 0
fi
[ "$(cat "$S"/payload.tar.part* | sha256sum | cut -d ' ' -f 1)" = "$digest" ] \
  || { echo "networks: the staged pieces do not match MANIFEST: stage them again" >&2; exit 1; }
[ -f "${SITE:-/tmp/site}/.ready" ] || { echo "networks: stage .device's packages first" >&2; exit 1; }
mkdir -p "$S/payload" runs
cat "$S"/payload.tar.part* | tar xf - -C "$S/payload"
source experiments/gpu/env.sh
for network in "$S"/payload/*.npz; do
  run=$(basename "$network" .npz)
  if [ -d "runs/$run/checkpoints/best" ]; then echo "networks: runs/$run holds its network already"; continue; fi
  mkdir -p "runs/$run" && cp -f "$S/payload/$run"/* "runs/$run/"
  python3 experiments/network_file.py import "$network" "runs/$run"
done
