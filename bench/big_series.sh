#!/usr/bin/env bash
# A series larger than memory: N steps of 1024³ uint8 (1 GiB each; N >= 30 on a 24 GiB machine),
# rendered on the default path (no --range) at 512², P = 2, the page cache dropped before each run;
# then the same files read by `dd iflag=direct` and `cat` for the disk's own rate.
#   bench/big_series.sh DIR [N] [R] [TVVR] [PARTS]
# DIR is made with `tvvr synth --size 1024 --type u8 --steps N` if it does not hold N steps,
# and the headers' min/max lines are turned into comments (the same length, in place), so the
# default path scans. Refused, before anything is written, when the disk would keep less than
# 15 GB free (say so; delete DIR afterwards: `rm -r DIR`). PARTS (default "render,dd,cat"):
# render = bench/cold_frames.sh DIR R TVVR -- --image 512x512 (the first run with an empty
# min/max cache, the scan streaming through the series; the others with it warm); dd, cat = one
# cold read of every step each. Make the series under /work/notes/bin/build-lock (CPU and disk
# for about 10 minutes), run the rest alone (/work/notes/bin/time-lock; 30 steps: about 4 min).
set -euo pipefail
dir=$1; steps=${2:-30}; reps=${3:-2}; tvvr=${4:-build/tvvr}; parts=${5:-render,dd,cat}
here=$(cd "$(dirname "$0")" && pwd)
step_bytes=$((1024 * 1024 * 1024))
have=$( (find "$dir" -maxdepth 1 -name 'synth_*.nrrd' -size +1000000k 2>/dev/null || true) | wc -l)
if ((have < steps)); then
    mkdir -p "$dir"
    free_kb=$(df -Pk "$dir" | awk 'NR == 2 {print $4}')
    need_kb=$(( (steps - have) * step_bytes / 1024 + 15 * 1000 * 1000 * 1000 / 1024 ))
    if ((free_kb < need_kb)); then
        echo "big_series.sh: $dir: $steps steps of 1024^3 uint8 need $(( (steps - have) * step_bytes / 1000000000 )) GB more and 15 GB" \
             "must stay free, but the disk has $((free_kb * 1024 / 1000000000)) GB free; free space or lower N" >&2
        exit 1
    fi
    echo "big_series.sh: writing $steps steps of 1024^3 uint8 to $dir"
    rm -f "$dir"/synth_*.nrrd
    "$tvvr" synth -o "$dir" --size 1024 --type u8 --steps "$steps"
    # min: / max: -> #in: / #ax: (comments): the default path then scans, as for a series whose
    # headers say nothing of the range.
    /usr/bin/python3 - "$dir" <<'EOF'
import glob, sys
for f in sorted(glob.glob(sys.argv[1] + "/synth_*.nrrd")):
    with open(f, "r+b") as h:
        head = h.read(4096)
        end = head.index(b"\n\n")
        new = head[:end].replace(b"\nmin: ", b"\n#in: ").replace(b"\nmax: ", b"\n#ax: ")
        h.seek(0)
        h.write(new)
EOF
fi
[[ -w /proc/sys/vm/drop_caches ]] || { echo "big_series.sh: needs root (writes /proc/sys/vm/drop_caches)" >&2; exit 77; }
files=("$dir"/synth_*.nrrd)
total=$(stat -c %s "${files[@]}" | paste -sd+ | bc)
echo "big_series.sh: ${#files[@]} steps, $total bytes; memory $(free -b | awk '/^Mem:/ {print $2}') bytes;" \
     "$(lscpu | sed -n 's/^Model name: *//p'), $(nproc) CPUs"
secs() { local t0 t1; t0=$(date +%s.%N); "$@"; t1=$(date +%s.%N); echo "$t1 - $t0" | bc; }
rate() { echo "scale=1; $total / $1 / 1000000" | bc; }
IFS=, read -ra todo <<< "$parts"
for part in "${todo[@]}"; do
    case $part in
        render) STEP_BYTES=$((total / ${#files[@]})) "$here/cold_frames.sh" "$dir" "$reps" "$tvvr" -- --image 512x512 ;;
        dd) sync; echo 3 > /proc/sys/vm/drop_caches
            t=$(secs sh -c 'for f in "$@"; do dd if="$f" of=/dev/null bs=1M iflag=direct status=none; done' sh "${files[@]}")
            echo "dd iflag=direct bs=1M, cold: $t s, $(rate "$t") MB/s, load $(cut -d' ' -f1 /proc/loadavg)" ;;
        cat) sync; echo 3 > /proc/sys/vm/drop_caches
             t=$(secs sh -c 'cat "$@" > /dev/null' sh "${files[@]}")
             echo "cat (buffered), cold: $t s, $(rate "$t") MB/s, load $(cut -d' ' -f1 /proc/loadavg)" ;;
        *) echo "big_series.sh: $part: expected render, dd or cat" >&2; exit 2 ;;
    esac
done
