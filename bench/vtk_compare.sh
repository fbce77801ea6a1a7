#!/usr/bin/env bash
# The whole 16-step job against VTK, process against process, alternated, medians of R (default 3):
#   bench/vtk_compare.sh SERIES_DIR [R] [TVVR]
# for the default colour map and for the opaque shaded reference scene (bench/opaque_shaded_tf.json).
# Prints one line per run and the medians; needs xvfb-run and python3-vtk9 (see vtk_reference.py).
set -euo pipefail
dir=$1; reps=${2:-3}; tvvr=${3:-build/tvvr}
here=$(cd "$(dirname "$0")" && pwd)
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
secs() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
for scene in default opaque; do
    tf=(); [[ $scene == opaque ]] && tf=(--tf "$here/opaque_shaded_tf.json")
    v=(); t=()
    for ((i = 0; i < reps; i++)); do
        v+=("$(secs xvfb-run -a /usr/bin/python3 "$here/vtk_reference.py" "$dir" "${tf[@]}")")
        rm -rf "$out/frames"
        t+=("$(secs "$tvvr" render "$dir" -o "$out/frames" --format png -q "${tf[@]}")")
        echo "$scene run $i: vtk ${v[-1]} s, tvvr ${t[-1]} s, load $(cut -d' ' -f1 /proc/loadavg)"
    done
    mv=$(median "${v[@]}"); mt=$(median "${t[@]}")
    echo "$scene: vtk median $mv s, tvvr median $mt s, ratio $(echo "scale=3; $mt / $mv" | bc)"
done
