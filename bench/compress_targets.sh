#!/usr/bin/env bash
# Issue 29's targets for compressed bricked stores, in one run: store sizes against the raw store,
# frames' PSNR against the raw store's frames, and the whole job at --io-bandwidth 200 with cold
# caches (each run after `sync; echo 3 > /proc/sys/vm/drop_caches`, so it needs root), raw and
# compressed runs alternated. Run it inside /work/notes/bin/time-lock (or on a quiet machine).
#   bench/compress_targets.sh [BUILD_DIR] [WORK_DIR] [ROUNDS] [STEPS] [SIZE]
set -euo pipefail
B=${1:-build}; W=${2:-/tmp/tvvr-compress-targets}; R=${3:-5}; N=${4:-16}; S=${5:-128}
T=$B/tvvr
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$W"
if [[ ! -d $W/in ]]; then "$T" synth -o "$W/in" --steps "$N" --size "$S" --type f32 >/dev/null; fi
for c in raw:none z8:zfp:rate=8 ll:lossless; do
    name=${c%%:*}; codec=${c#*:}
    [[ -d $W/$name ]] || "$T" convert "$W/in" -o "$W/$name" --bricks 2 --compress "$codec" >/dev/null
done
bytes() { cat "$1"/*.bricks | wc -c; }
raw=$(bytes "$W/raw")
voxels=$((N * S * S * S * 4))
echo "store bytes: raw $raw; zfp:rate=8 $(bytes "$W/z8") ($(echo "scale=4; $(bytes "$W/z8") / $raw" | bc) x raw store, $(echo "scale=4; $(bytes "$W/z8") / $voxels" | bc) x the voxels); lossless $(bytes "$W/ll") ($(echo "scale=4; $(bytes "$W/ll") / $raw" | bc) x raw store)"
job=(-P 2 --distribution direct --io-bandwidth 200 -q)
# Frames once each (warm), for the PSNR and the lossless comparison.
for s in raw z8 ll; do rm -rf "$W/frames_$s"; "$T" render "$W/$s" -o "$W/frames_$s" "${job[@]}" >/dev/null; done
echo "zfp:rate=8 frames against the raw store's: $(/usr/bin/python3 "$here/frame_psnr.py" "$W/frames_raw" "$W/frames_z8" | tail -1)"
echo "lossless frames against the raw store's:   $(/usr/bin/python3 "$here/frame_psnr.py" "$W/frames_raw" "$W/frames_ll" | tail -1)"
echo "uptime: $(uptime)"
echo "round,store,cold,wall_s,max_rss_kb,decode_s_node0"
for r in $(seq 1 "$R"); do
    order=(raw z8 ll); ((r % 2 == 0)) && order=(ll z8 raw)  # alternated
    for s in "${order[@]}"; do
        rm -rf "$W/out"
        sync; echo 3 > /proc/sys/vm/drop_caches
        /usr/bin/time -f "%e %M" -o "$W/time" "$T" render "$W/$s" -o "$W/out" "${job[@]}" --metrics "$W/m.csv" >/dev/null
        read -r wall rss < "$W/time"
        # decode_end - distributed summed over frames: the group's decode on the critical path
        dec=$(awk -F, 'NR>1 && $29!="" {d+=$29-$5} END {printf "%.4f", d+0}' "$W/m.csv")
        echo "$r,$s,1,$wall,$rss,$dec"
    done
done
echo "uptime: $(uptime)"
