#!/usr/bin/env bash
# Re-splits the stages of .device/ (made by ../shared/device/pack.sh, 44 MiB each) so that each stage fits one device
# call beside this working tree: a call carries at most 64 MiB, the tracked files included. A piece larger than a
# stage (warp.so.xz, the 36 MB cmeel_boost wheel) is cut into parts; the staged stage.sh joins them.
#
#   bash ../shared/device/pack.sh omegaconf==2.4.0 && bash experiments/gpu/restage.sh
#
# Prints the new stages; carry them one per call as before (.device/stage1 ... .device/stageN, the last with .gl and .device_cache).
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
[ -f .device/STAGES ] || { echo "restage.sh: no .device/STAGES: run ../shared/device/pack.sh first" >&2; exit 1; }
# what a call carries: the tracked and the untracked, not ignored, files that exist (a deleted one is not carried)
tree=$( { git ls-files -z --cached --others --exclude-standard | xargs -0 stat -c %s 2>/dev/null || true; } |
  awk '{s += $1} END {print s + 0}')
extra=$( (du -cb .gl .device_cache 2>/dev/null || true) | tail -n 1 | cut -f 1)  # they ride with the last stage (either may be absent)
extra=${extra:-0}
limit=$(( 60 * 1024 * 1024 - tree ))  # 4 MiB to spare (a call of 44 MiB + 20.6 MB was refused)
(( limit >= 8 * 1024 * 1024 )) || { echo "restage.sh: the working tree ($tree bytes) leaves no room for a stage" >&2; exit 1; }
(( extra <= limit )) || { echo "restage.sh: .gl and .device_cache ($extra bytes) do not fit one call beside the working" \
  "tree ($tree bytes): remove .device_cache (the next machine then compiles cold)" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/files"
# stage.sh as pack.sh wrote it, plus one line: a wheel cut into parts here is joined there before it is installed
join='for p in "$S"/*.whl.part00; do [[ -e $p ]] \&\& cat "${p%.part00}".part* > "${p%.part00}"; done  # restage.sh'
grep -q 'restage.sh$' .device/stage1/stage.sh && cp .device/stage1/stage.sh "$work/" ||
  sed "/^python3 -m pip install/i $join" .device/stage1/stage.sh > "$work/stage.sh"
grep -q 'restage.sh$' "$work/stage.sh" || { echo "restage.sh: stage.sh has no pip install line to join wheels before" >&2; exit 1; }
for f in .device/stage*/*; do
  case $(basename "$f") in stage.sh|MANIFEST) ;; *) mv "$f" "$work/files/" ;; esac
done
for p in "$work"/files/*.part00; do  # every piece whole again (warp.so.xz, and wheels cut by an earlier restage)
  whole=${p%.part00}; cat "$whole".part* > "$whole" && rm "$whole".part*
done
for f in "$work"/files/*; do  # then each piece larger than a stage cut into parts (stage.sh joins them)
  if [[ $f == *.whl || $f == */warp.so.xz ]] && (( $(stat -c %s "$f") > limit )); then
    split -b "$limit" -d "$f" "$f.part" && rm "$f"
  fi
done
[[ -f $work/files/warp.so.xz ]] && mv "$work/files/warp.so.xz" "$work/files/warp.so.xz.part00"  # stage.sh reads parts
(cd "$work/files" && sha256sum * > "$work/MANIFEST")

rm -rf .device && mkdir .device
n=0; declare -a used=()
while read -r size name; do  # largest first, each into the first stage with room
  placed=0
  for ((i = 1; i <= n; i++)); do
    if (( used[i] + size <= limit )); then mv "$work/files/$name" ".device/stage$i/"; used[i]=$((used[i] + size)); placed=1; break; fi
  done
  if (( !placed )); then n=$((n + 1)); mkdir ".device/stage$n"; used[n]=$size; mv "$work/files/$name" ".device/stage$n/"; fi
done < <(cd "$work/files" && stat -c '%s %n' * | sort -rn)
least=1  # .gl and .device_cache ride with the last stage: the fullest stages go first, the emptiest last
for ((i = 2; i <= n; i++)); do (( used[i] < used[least] )) && least=$i; done
if (( used[least] + extra > limit )); then  # none has room beside them: a last stage of only MANIFEST and stage.sh
  n=$((n + 1)); mkdir ".device/stage$n"; used[n]=0
elif (( least != n )); then
  mv ".device/stage$least" .device/swap && mv ".device/stage$n" ".device/stage$least" && mv .device/swap ".device/stage$n"
fi
for ((i = 1; i <= n; i++)); do cp "$work/MANIFEST" "$work/stage.sh" ".device/stage$i/"; done
echo "$n" > .device/STAGES
du -sb .device/stage*
echo "stages: $n of at most $limit bytes beside a working tree of $tree bytes; the last also carries .gl and .device_cache ($extra bytes)"
