#!/usr/bin/env bash
# Frames byte for byte against another tvvr binary: renders EXR frames of the same series with
# both binaries over a list of option sets and compares every file with cmp (headers included).
#   bench/byte_identity.sh OLD_TVVR NEW_TVVR [WORK_DIR]
# Prints one line per option set (frames, identical) and a total; exits 1 when a frame differs
# or a set makes no frames. Not a benchmark: it asserts no time. -L auto runs get a cache
# directory of their own per binary (XDG_CACHE_HOME), so each calibrates afresh.
set -euo pipefail
old=${1:?usage: byte_identity.sh OLD_TVVR NEW_TVVR [WORK_DIR]}
new=${2:?usage: byte_identity.sh OLD_TVVR NEW_TVVR [WORK_DIR]}
old=$(readlink -f "$old") new=$(readlink -f "$new")  # the work directory becomes the current one
here=$(cd "$(dirname "$0")/.." && pwd)
work=${3:-$(mktemp -d /tmp/tvvr-bytes.XXXXXX)}
mkdir -p "$work"
cd "$work"

# The series: 8 steps of 64^3 (f32), a store of it bricked for groups of 2 (--distribution
# direct), and one still 64^3 volume (the orbit of a timeline of one step).
[[ -d series ]] || "$new" synth -o series --steps 8 --size 64 >/dev/null
[[ -d store ]] || "$new" convert series -o store --bricks 2 >/dev/null
[[ -d still ]] || "$new" synth -o still --steps 1 --size 64 >/dev/null
path=$here/docs/examples/camera_path.json

# name | input | options (common: -q --format exr --image 96x80)
sets=(
  "p1|series|-P 1"
  "p2|series|-P 2"
  "p4|series|-P 4"
  "p2-l2|series|-P 2 -L 2"
  "p4-l2|series|-P 4 -L 2"
  "p4-l4|series|-P 4 -L 4"
  "p4-auto|series|-P 4 -L auto"
  "p2-auto|series|-P 2 -L auto --criterion startup"
  "bricks|series|-P 4 -L 2 --distribution bricks"
  "slices-orbit|series|-P 4 -L 2 --distribution slices --orbit 5"
  "direct|store|-P 2 -L 1 --distribution direct"
  "direct-l2|store|-P 4 -L 2 --distribution direct"
  "lockstep|series|-P 4 -L 2 --sync lockstep"
  "per-step-lockstep|series|-P 3 --range per-step --sync lockstep"
  "range-per-step|series|-P 2 --range per-step"
  "frames-linear|series|-P 2 --frames 8 --time-interpolation linear"
  "frames-nearest|series|-P 2 -L 2 --frames 8 --time-interpolation nearest"
  "frames-linear-20|series|-P 4 -L 2 --frames 20"
  "orbit|series|-P 2 --orbit 10"
  "still-orbit|still|-P 2 --frames 12 --orbit 30"
  "camera-path|series|-P 2 --camera-path $path"
  "opaque|series|-P 2 --opacity-scale 10"
  "preintegrated|series|-P 2 --sampling preintegrated --step 1"
  "k3-plain|series|-P 4 -L 4 --readahead 3 --shading off --ert 1"
  "steps|series|-P 2 --steps 2:7:2"
)

total=0 same=0 bad_sets=0
for entry in "${sets[@]}"; do
  IFS='|' read -r name input opts <<<"$entry"
  for which in old new; do
    bin=$old; [[ $which == new ]] && bin=$new
    rm -rf "out-$which-$name"
    mkdir -p "cache-$which"
    # shellcheck disable=SC2086  # the options are words
    XDG_CACHE_HOME=$work/cache-$which "$bin" render "$input" -o "out-$which-$name" -q --format exr --image 96x80 $opts
  done
  n=0 k=0
  for f in "out-old-$name"/*.exr; do
    [[ -e $f ]] || continue
    n=$((n + 1))
    if cmp -s "$f" "out-new-$name/$(basename "$f")"; then k=$((k + 1)); else echo "  differs: $name $(basename "$f")"; fi
  done
  # The new binary makes no frame the old one does not.
  extra=$(comm -13 <(cd "out-old-$name" && printf '%s\n' *.exr | sort) <(cd "out-new-$name" && printf '%s\n' *.exr | sort) | wc -l)
  printf '%-20s %3d frames, %3d identical%s\n' "$name" "$n" "$k" "$([[ $extra -gt 0 ]] && echo ", $extra more in the new")"
  total=$((total + n)) same=$((same + k))
  if [[ $n -eq 0 || $k -ne $n || $extra -gt 0 ]]; then bad_sets=$((bad_sets + 1)); fi
done
echo "total: $same of $total frames identical over ${#sets[@]} option sets ($bad_sets sets differ)"
[[ $bad_sets -eq 0 ]]
