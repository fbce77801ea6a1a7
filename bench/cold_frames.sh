#!/usr/bin/env bash
# Frame times with the page cache dropped: is the default path flat over the series?
#   bench/cold_frames.sh SERIES_DIR [R] [TVVR] [-- RENDER_ARGS...]
# R runs (default 3), each after `sync; echo 3 > /proc/sys/vm/drop_caches` (root), of
#   tvvr render SERIES_DIR -o DIR --format png -q --metrics CSV --summary CSV RENDER_ARGS
# (P = 2, 256², default map unless RENDER_ARGS say otherwise; no --range: the default path).
# The min/max cache (XDG_CACHE_HOME) is a fresh empty directory for the first run ("cold": the
# scan reads every step from the disk too) and kept for the others ("warm": nothing is read
# before the first frame). Per run: wall time by the shell's clock, peak RSS by /usr/bin/time,
# the summary's budget and bench/frame_times.py's lines (first 10 % of the intervals between
# frames against the last 10 %, the stages' means); CACHE_DIR=DIR uses (and fills) that min/max
# cache instead of an empty one; with R > 2, the warm runs' intervals pooled
# (frame_times.py --pooled). KEEP_METRICS=PREFIX keeps each run's CSV as PREFIX.I.csv. Run it alone (/work/notes/bin/time-lock).
set -euo pipefail
dir=$1; reps=${2:-3}; tvvr=${3:-build/tvvr}
shift $(( $# < 3 ? $# : 3 ))
[[ ${1:-} == -- ]] && shift
extra=("$@")
here=$(cd "$(dirname "$0")" && pwd)
[[ -w /proc/sys/vm/drop_caches ]] || { echo "cold_frames.sh: needs root (writes /proc/sys/vm/drop_caches)" >&2; exit 77; }
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
cache=${CACHE_DIR:-$out/cache}  # CACHE_DIR: a min/max cache of an earlier run (empty: made here)
mkdir -p "$cache"
echo "cold_frames.sh: $dir, $(ls "$dir" | wc -l) files, $(du -sh "$dir" | cut -f1); $(nproc) CPUs; $(date -u +%H:%M:%S) UTC"
for ((i = 0; i < reps; i++)); do
    kind=$([[ -z $(ls -A "$cache") ]] && echo "cold min/max cache" || echo "warm min/max cache")
    rm -rf "$out/frames" "$out/summary.csv"
    sync; echo 3 > /proc/sys/vm/drop_caches
    load=$(cut -d' ' -f1-3 /proc/loadavg)
    t0=$(date +%s.%N)
    XDG_CACHE_HOME=$cache /usr/bin/time -f '%M %S %U' -o "$out/time" "$tvvr" render "$dir" -o "$out/frames" --format png -q \
        --metrics "$out/m.csv" --summary "$out/summary.csv" "${extra[@]}"
    t1=$(date +%s.%N)
    read -r rss sys user < "$out/time"
    budget=$(awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) c[$i] = i} NR > 1 {b = $c["memory_budget_bytes"]} END {print b}' "$out/summary.csv")
    echo "run $i ($kind, page cache dropped): wall $(echo "$t1 - $t0" | bc) s, peak RSS $rss kB" \
         "($(echo "scale=3; $rss * 1024 / $budget" | bc) x the budget of $budget bytes), user $user s, system $sys s," \
         "load before $load, after $(cut -d' ' -f1-3 /proc/loadavg)"
    /usr/bin/python3 "$here/frame_times.py" "$out/m.csv" ${STEP_BYTES:+--step-bytes $STEP_BYTES} | sed 's/^/    /'
    cp "$out/m.csv" "$out/m.$i.csv"
    [[ -n ${KEEP_METRICS:-} ]] && cp "$out/m.csv" "$KEEP_METRICS.$i.csv"
done
if ((reps > 2)); then  # the warm runs' intervals, each averaged over the runs (frame_times.py --pooled)
    echo "runs 1-$((reps - 1)), pooled:"
    /usr/bin/python3 "$here/frame_times.py" --pooled $(for ((i = 1; i < reps; i++)); do echo "$out/m.$i.csv"; done) | sed 's/^/    /'
fi
