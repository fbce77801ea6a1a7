#!/usr/bin/env bash
# The first run of a series on the default path (no --range, an empty min/max cache) against the
# same job with --range, the second run (the cache warm) and, optionally, another binary's first
# run; process against process, the variants alternated within each round, medians of R:
#   bench/first_run.sh SERIES_DIR [R] [TVVR] [OTHER_TVVR]
# SERIES_DIR: steps with no min/max in their headers (so that the default path scans), e.g.
#   tvvr synth -o S --size 128 --steps 16 && sed -i '/^min: /d;/^max: /d' S/*.nrrd
# The job: render SERIES_DIR -o DIR --format png -q (P = 2, 256², default map). Prints one line
# per run (wall time by the shell's clock, peak RSS by /usr/bin/time) and the medians; run it
# alone (/work/notes/bin/time-lock), as every figure is a ratio of runs that share the CPU.
set -euo pipefail
dir=$1; reps=${2:-5}; tvvr=${3:-build/tvvr}; other=${4:-}
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
range=$("$tvvr" info "$dir" | sed -n 's/^range: *\([^ ]*\) \.\. \([^ ]*\) .*/\1,\2/p')
[[ -n $range ]] || { echo "first_run.sh: $dir: no range from tvvr info" >&2; exit 1; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
# run NAME BINARY CACHE_DIR ARGS...: one job; appends its wall time and peak RSS (kB).
declare -A wall rss
run() {
    local name=$1 bin=$2 cache=$3; shift 3
    rm -rf "$out/frames"
    local t0 t1
    t0=$(date +%s.%N)
    XDG_CACHE_HOME=$cache /usr/bin/time -f %M -o "$out/rss" "$bin" render "$dir" -o "$out/frames" --format png -q "$@" >/dev/null 2>&1
    t1=$(date +%s.%N)
    wall[$name]+=" $(echo "$t1 - $t0" | bc)"; rss[$name]+=" $(cat "$out/rss")"
    echo "$name: $(echo "$t1 - $t0" | bc) s, $(cat "$out/rss") kB, load $(cut -d' ' -f1 /proc/loadavg)"
}
variants=(range cold warm); [[ -n $other ]] && variants+=(other_cold)
for ((i = 0; i < reps; i++)); do
    # Rotate the order each round: a fixed order showed 10 % order effects here.
    for ((k = 0; k < ${#variants[@]}; k++)); do
        v=${variants[$(( (i + k) % ${#variants[@]} ))]}
        case $v in
            range) run range "$tvvr" "$out/none" --range "$range" ;;
            cold) rm -rf "$out/cache"; mkdir -p "$out/cache"; run cold "$tvvr" "$out/cache"
                  run warm "$tvvr" "$out/cache" ;;  # the second run of the same series, at once
            warm) ;;
            other_cold) rm -rf "$out/ocache"; mkdir -p "$out/ocache"; run other_cold "$other" "$out/ocache" ;;
        esac
    done
done
mr=$(median ${wall[range]})
for v in range cold warm ${other:+other_cold}; do
    # shellcheck disable=SC2086
    m=$(median ${wall[$v]}); r=$(median ${rss[$v]})
    echo "$v: median $m s ($(echo "scale=3; $m / $mr" | bc) x --range), peak RSS median $r kB"
done
