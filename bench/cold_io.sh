#!/usr/bin/env bash
# Cold reads against the tools' own: the I/O manager (tvvr-bench io, page cache dropped before
# every read, root) against `cat FILES > /dev/null` (buffered) and `dd iflag=direct` (O_DIRECT)
# on the same files, R rounds, each round running dd, cat and tvvr-bench io in turn:
#   bench/cold_io.sh DIR [R] [FILES] [MIB] [TVVR_BENCH] [CHUNK_KIB] [QUEUE_DEPTH] [CONSUME]
# CONSUME 0 (the default): tvvr-bench io only reads (--no-consume), as cat and dd do; 1: its
# consumer checksums every step on the reading thread, as before 25 Dec 2026 15:50 UTC.
# tvvr-bench io makes FILES files of MIB MiB in DIR (kept; delete DIR afterwards). Prints the
# medians in MB/s (10^6 bytes) and each of tvvr's rows as a fraction of the tool it is set
# against (buffered: cat; O_DIRECT: dd with bs 1 MiB, the manager's chunk, and 16 MiB). Run it
# alone (/work/notes/bin/time-lock): it reads the disk.
set -euo pipefail
dir=$1; reps=${2:-3}; files=${3:-8}; mib=${4:-256}; bench=${5:-build/tvvr-bench}; chunk=${6:-1024}; qd=${7:-16}; consume=${8:-0}
[[ -w /proc/sys/vm/drop_caches ]] || { echo "cold_io.sh: needs root (writes /proc/sys/vm/drop_caches)" >&2; exit 77; }
csv=$(mktemp); trap 'rm -f "$csv"' EXIT
drop() { sync; echo 3 > /proc/sys/vm/drop_caches; }
secs() { local t0 t1; t0=$(date +%s.%N); "$@"; t1=$(date +%s.%N); echo "$t1 - $t0" | bc; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
"$bench" io --dir "$dir" --files "$files" --file-mib "$mib" --repeats 0 --csv /dev/null >/dev/null  # makes the files
total=$((files * mib * 1048576))
# The FILES files tvvr-bench reads, no more: a DIR holding others (from a run with more FILES)
# would have cat and dd read more bytes than `total` counts.
list=(); for ((i = 0; i < files; i++)); do list+=("$dir/f$i.bin"); done
ddrun() { for f in "${list[@]}"; do dd if="$f" of=/dev/null bs="$1" iflag=direct status=none; done; }
catrun() { cat "${list[@]}" > /dev/null; }
cat_t=(); dd1_t=(); dd16_t=()
for ((i = 0; i < reps; i++)); do
    drop; dd1_t+=("$(secs ddrun 1M)")
    drop; dd16_t+=("$(secs ddrun 16M)")
    drop; cat_t+=("$(secs catrun)")
    "$bench" io --dir "$dir" --files "$files" --file-mib "$mib" --repeats 1 --drop-caches --chunk-kib "$chunk" \
        --queue-depth "$qd" $( ((consume)) || echo --no-consume) --csv "$csv" >/dev/null
    echo "round $i: dd 1M ${dd1_t[-1]} s, dd 16M ${dd16_t[-1]} s, cat ${cat_t[-1]} s, load $(cut -d' ' -f1 /proc/loadavg)"
done
rate() { echo "scale=1; $total / $1 / 1000000" | bc; }
cat_m=$(rate "$(median "${cat_t[@]}")"); dd1_m=$(rate "$(median "${dd1_t[@]}")"); dd16_m=$(rate "$(median "${dd16_t[@]}")")
echo "cat (buffered, cold): $cat_m MB/s; dd iflag=direct bs=1M: $dd1_m MB/s, bs=16M: $dd16_m MB/s"
# The CSV's rows, one per variant a round: medians of mb_per_s over the rounds.
awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next}
         $c["bench"] == "io" {k = $c["variant"] " " $c["backend"] " K=" $c["readahead"] " " ($c["direct"] ? "direct" : "buffered")
                              v[k] = v[k] " " $c["mb_per_s"]}
         END {for (k in v) print k "|" v[k]}' "$csv" | sort | while IFS='|' read -r key vals; do
    # shellcheck disable=SC2086
    m=$(median $vals)
    if [[ $key == *direct ]]; then
        echo "$key: $m MB/s, $(echo "scale=2; $m / $dd1_m" | bc) x dd 1M, $(echo "scale=2; $m / $dd16_m" | bc) x dd 16M"
    else
        echo "$key: $m MB/s, $(echo "scale=2; $m / $cat_m" | bc) x cat"
    fi
done
