#!/usr/bin/env bash
# -L auto against every fixed L with everything counted: the wall time of the whole tvvr render
# process (start-up, the calibration's frames, the run). "auto1" is a first run (empty cache:
# it calibrates on its first frames), "auto2" the run after it (the cached calibration).
# Repeats rotate the order of the configurations, so a drift in the machine's load does not
# always land on the same one. Prints one CSV row per run, then the medians.
#
#   bench/auto_vs_fixed.sh TVVR SERIES_DIR P BANDWIDTH_MBPS [REPEATS] [extra tvvr render options]
#   bench/auto_vs_fixed.sh --summarize ROWS.csv...   medians of the rows of several invocations
#
# REP0=r (environment) numbers the first repeat r, so that a sweep split into several short
# invocations (one repeat each, e.g. to keep a lock's hold short) still rotates the order.
set -euo pipefail
summarize() {
  python3 -c '
import sys, statistics, collections
rows = [l.strip().split(",") for l in sys.stdin if l.strip() and not l.startswith("config")]
by = collections.OrderedDict()
for c, r, w, ld in rows: by.setdefault(c, []).append((float(w), float(ld)))
best = min(statistics.median(w for w, _ in v) for c, v in by.items() if c.startswith("L"))
print("config,runs,median_wall_s,min_s,max_s,vs_best_fixed,load1_range")
for c, v in by.items():
    ws = [w for w, _ in v]; ls = [l for _, l in v]; m = statistics.median(ws)
    print(f"{c},{len(ws)},{m:.3f},{min(ws):.3f},{max(ws):.3f},{100*(m/best-1):+.1f}%,{min(ls):.1f}-{max(ls):.1f}")
'
}
if [[ ${1:-} == --summarize ]]; then
  shift
  cat "$@" | summarize
  exit 0
fi
tvvr=$1 data=$2 P=$3 bw=$4 R=${5:-3} rep0=${REP0:-0}
shift $(( $# < 5 ? $# : 5 ))
extra=("$@")
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
units=()
for ((L = 1; L <= P; L++)); do (( P % L == 0 )) && units+=("$L"); done
units+=("auto")
n=${#units[@]}
run() {  # label, -L value
  local t0 t1
  t0=$(date +%s.%N)
  XDG_CACHE_HOME=$cache "$tvvr" render "$data" --no-output -q -P "$P" -L "$2" --readahead 0 \
    --io-bandwidth "$bw" "${extra[@]}"
  t1=$(date +%s.%N)
  echo "$1,$rep,$(echo "$t1 - $t0" | bc -l),$(cut -d' ' -f1 /proc/loadavg)"
}
echo "config,repeat,wall_s,load1"
for ((rep = rep0; rep < rep0 + R; rep++)); do
  for ((i = 0; i < n; i++)); do
    u=${units[$(( (i + rep) % n ))]}
    if [[ $u == auto ]]; then
      rm -rf "$cache/tvvr"
      run auto1 auto
      run auto2 auto
    else
      run "L$u" "$u"
    fi
  done
done | tee /dev/stderr | summarize
