#!/usr/bin/env bash
# The whole job against VTK on the scene speed is judged on (/work/shared/bench/README.md:
# peer-tf.json, azimuth -38.66, elevation 25.1, distance 1.8, fov 30, shading on, 1-voxel steps),
# process against process, fresh processes, medians of R rounds:
#   bench/vtk_scene.sh job SERIES_DIR [R] [TVVR] [IMAGE]
#   bench/vtk_scene.sh step SERIES_DIR [R] [TVVR] [IMAGE]
# job (IMAGE 256): each round runs VTK's process (bench/vtk_reference.py under xvfb-run), tvvr on
# the default path with an empty min/max cache ("first": the scan reads every step), tvvr again
# with the cache it left ("second") and tvvr with --range given (the range `tvvr info` reports),
# the order reversed every other round; NOVTK=1 leaves VTK out (for the RSS of a longer series).
# step (IMAGE 512; a series of one step): each round runs VTK, then tvvr twice: right after VTK
# ("after VTK") and right after that tvvr ("after tvvr"), the default path with an empty cache.
# SERIES_DIR's headers should have no min/max (sed -i '/^min: /d;/^max: /d' DIR/*.nrrd), so the
# default path scans. Wall time by the shell's clock, peak RSS by /usr/bin/time (VTK's: its
# python's; its own time from its first VTK call to its last frame is printed beside, the rest
# is Xvfb's start, python's and the imports). VTK gets the map rescaled to the range tvvr uses (vtk_reference.py --data-range), so
# both render the same picture. Run it alone (/work/notes/bin/time-lock).
set -euo pipefail
mode=$1; dir=$2; reps=${3:-5}; tvvr=${4:-build/tvvr}
here=$(cd "$(dirname "$0")" && pwd)
tf=${PEER_TF:-/work/shared/bench/peer-tf.json}
[[ -r $tf ]] || { echo "vtk_scene.sh: $tf: not readable (PEER_TF names the scene's transfer function)" >&2; exit 1; }
case $mode in job) image=${5:-256} ;; step) image=${5:-512} ;; *) echo "vtk_scene.sh: $mode: expected job or step" >&2; exit 2 ;; esac
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
range=$("$tvvr" info "$dir" | sed -n 's/^range: *\([^ ]*\) \.\. \([^ ]*\) .*/\1,\2/p')
[[ -n $range ]] || { echo "vtk_scene.sh: $dir: no range from tvvr info" >&2; exit 1; }
scene=(--tf "$tf" --step 1 --shading on --azimuth -38.66 --elevation 25.1 --distance 1.8 --fov 30)
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
declare -A wall rss
# run NAME CMD...: one process; records its wall time and peak RSS (kB).
run() {
    local name=$1; shift
    local t0 t1
    t0=$(date +%s.%N)
    /usr/bin/time -f %M -o "$out/rss" "$@" >"$out/stdout" 2>"$out/err" || { echo "vtk_scene.sh: $name failed:" >&2; cat "$out/err" >&2; exit 1; }
    t1=$(date +%s.%N)
    wall[$name]+=" $(echo "$t1 - $t0" | bc)"; rss[$name]+=" $(cat "$out/rss")"
    local inner=""
    [[ $name == vtk ]] && inner=" (in python, from the first VTK call: $(cut -d, -f2 "$out/stdout") s)"
    echo "  $name: $(echo "$t1 - $t0" | bc) s$inner, $(cat "$out/rss") kB, load $(cut -d' ' -f1 /proc/loadavg)"
}
vtk() { run vtk xvfb-run -a /usr/bin/python3 "$here/vtk_reference.py" "$dir" --image "$image" --tf "$tf" \
            --camera -38.66,25.1,1.8,30 --material 0.25,0.7,0.3,16 --data-range "$range"; }
tv() {  # tv NAME CACHE [ARGS...]
    local name=$1 cache=$2; shift 2
    rm -rf "$out/frames"
    run "$name" env XDG_CACHE_HOME="$cache" "$tvvr" render "$dir" -o "$out/frames" -P 2 --image "${image}x$image" \
        "${scene[@]}" --format png -q "$@"
}
fresh() { rm -rf "$out/cache"; mkdir -p "$out/cache"; echo "$out/cache"; }
echo "vtk_scene.sh $mode: $dir ($(ls "$dir" | wc -l) files), ${image}², $(date -u +%H:%M:%S) UTC, load $(cut -d' ' -f1-3 /proc/loadavg)"
for ((i = 0; i < reps; i++)); do
    echo "round $i"
    if [[ $mode == job ]]; then
        order=(vtk first range); ((i % 2)) && order=(range first vtk)
        for v in "${order[@]}"; do
            case $v in
                vtk) [[ -z ${NOVTK:-} ]] && vtk ;;
                first) c=$(fresh); tv first "$c"; tv second "$c" ;;
                range) tv range "$out/none" --range "$range" ;;
            esac
        done
    else
        vtk
        tv after_vtk "$(fresh)"
        tv after_tvvr "$(fresh)"
    fi
done
names=(first second range); [[ $mode == step ]] && names=(after_vtk after_tvvr)
[[ -z ${NOVTK:-} ]] && names=(vtk "${names[@]}")
[[ -z ${NOVTK:-} ]] && mv=$(median ${wall[vtk]})
[[ $mode == job ]] && mr=$(median ${wall[range]})
for v in "${names[@]}"; do
    # shellcheck disable=SC2086
    m=$(median ${wall[$v]}); r=$(median ${rss[$v]})
    line="$v: median $m s (runs${wall[$v]}), peak RSS median $r kB"
    [[ -z ${NOVTK:-} ]] && line+=", $(echo "scale=3; $m / $mv" | bc) x VTK"
    [[ $mode == job ]] && line+=", $(echo "scale=3; $m / $mr" | bc) x --range"
    echo "$line"
done
echo "done $(date -u +%H:%M:%S) UTC, load $(cut -d' ' -f1-3 /proc/loadavg)"
