#!/usr/bin/env bash
# tvvr's one entry point: installs what is missing, configures build/ once, builds, runs.
#   ./run.sh demo [tvvr demo options]   render the built-in demo series into demo-out/
#   ./run.sh test [--sanitize address,undefined|thread] [meson test args]
#   ./run.sh build                      just build
#   ./run.sh bench [tvvr-bench args]    run the benchmark harness
#   ./run.sh fuzz [SECONDS]             run each libFuzzer target for SECONDS (default 60)
set -euo pipefail
cd "$(dirname "$0")"

# The Debian packages tvvr needs, in one place.
PACKAGES=(meson ninja-build clang g++ pkg-config python3
          libasio-dev liburing-dev libcli11-dev libopenexr-dev libboost-test-dev
          libpng-dev zlib1g-dev nlohmann-json3-dev gnuplot-nox)
# Feature packages, one line per area (parallel work edits only its own line).
FORMAT_PACKAGES=(libnetcdf-dev libhdf5-dev libpugixml-dev)  # volume readers: NetCDF, HDF5, XML (fixture writers, development only: python3-vtk9 python3-netcdf4 python3-h5py python3-numpy)

FRAME_PACKAGES=(libfreetype-dev fonts-dejavu-core libavformat-dev libavcodec-dev libswscale-dev libavutil-dev)   # annotations (FreeType, fonts), movie (FFmpeg libraries)

KERNEL_PACKAGES=(libhwy-dev xvfb)  # SIMD ray caster (Google Highway, runtime dispatch); xvfb for bench/vtk_compare.sh

SERVE_PACKAGES=(libwebsocketpp-dev chromium)   # live view server and its browser test

STORE_PACKAGES=(libzfp-dev libblosc-dev libzstd-dev)  # compressed bricked stores: zfp (lossy), blosc (lossless); zstd for tvvr-bench codecs' comparison

EXTRA_PACKAGES=()   # hardening, partitioning

PACKAGES+=("${FORMAT_PACKAGES[@]}" "${FRAME_PACKAGES[@]}" "${KERNEL_PACKAGES[@]}" "${SERVE_PACKAGES[@]}" "${STORE_PACKAGES[@]}" "${EXTRA_PACKAGES[@]}")
# Only for the sanitizer builds and the fuzzers: clang's runtimes (ASan, UBSan, TSan, libFuzzer).
SANITIZER_PACKAGES=(libclang-rt-14-dev)

say() { printf 'run.sh: %s\n' "$*" >&2; }

# install_missing [EXTRA PACKAGES]: installs whatever of PACKAGES and EXTRA is missing.
install_missing() {
    local missing=()
    for p in "${PACKAGES[@]}" "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done
    ((${#missing[@]} == 0)) && return 0
    local sudo=()
    if ((EUID != 0)); then
        if command -v sudo >/dev/null 2>&1; then sudo=(sudo); else
            say "missing packages: ${missing[*]}"
            say "install them as root: apt-get update && apt-get install -y ${missing[*]}"
            exit 1
        fi
    fi
    say "installing ${missing[*]}"
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# configure DIR [meson options]: configures once; reconfigures only when options change.
configure() {
    local dir=$1; shift
    local want="$*"
    if [[ -f $dir/build.ninja && -f $dir/.run-sh-options && "$(cat "$dir/.run-sh-options")" == "$want" ]]; then
        return 0
    fi
    # clang, not g++: see meson.build (GCC 12 destroys co_await temporaries twice). Meson adds
    # ccache on its own only when CXX is unset, so it is named here where it is installed.
    local cxx=clang++
    command -v ccache >/dev/null 2>&1 && cxx="ccache clang++"
    if [[ -f $dir/build.ninja ]]; then
        CXX=$cxx meson setup --reconfigure "$dir" "$@" >/dev/null
    else
        rm -rf "$dir"
        CXX=$cxx meson setup "$dir" "$@" >/dev/null
    fi
    echo "$want" >"$dir/.run-sh-options"
}

build() {
    local dir=$1
    # ninja prints nothing useful when everything is up to date; show output only on failure.
    local log
    log=$(mktemp)
    if ! ninja -C "$dir" >"$log" 2>&1; then
        cat "$log" >&2
        rm -f "$log"
        say "build failed"
        exit 1
    fi
    rm -f "$log"
}

# Prints the closing line 'tests: N passed, M failed[, K skipped]' from meson's test log.
summarize_tests() {
    python3 - "$1/meson-logs/testlog.json" <<'PY'
import json, sys
counts = {}
for line in open(sys.argv[1]):
    line = line.strip()
    if line:
        r = json.loads(line)["result"]
        counts[r] = counts.get(r, 0) + 1
passed = counts.get("OK", 0) + counts.get("EXPECTEDFAIL", 0)
skipped = counts.get("SKIP", 0)
failed = sum(v for k, v in counts.items() if k not in ("OK", "EXPECTEDFAIL", "SKIP"))
print(f"tests: {passed} passed, {failed} failed" + (f", {skipped} skipped" if skipped else ""))
PY
}

cmd=${1:-help}
[[ $# -gt 0 ]] && shift

case $cmd in
    build)
        install_missing
        configure build
        build build
        ;;
    demo)
        install_missing
        configure build
        build build
        exec build/tvvr demo "$@"
        ;;
    test)
        dir=build
        opts=()
        if [[ ${1:-} == --sanitize ]]; then
            san=${2:?--sanitize needs address,undefined or thread}
            shift 2
            install_missing "${SANITIZER_PACKAGES[@]}"
            dir=build-${san//,/-}
            opts=(-Db_sanitize="$san" -Db_lundef=false)
            # Every report fails the test that caused it (UBSan would only print and go on).
            export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:halt_on_error=1:print_summary=1}
            export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1:print_summary=1}
            export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp:print_suppressions=0}
            export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/tsan.supp}
        else
            install_missing
        fi
        configure "$dir" "${opts[@]}"
        build "$dir"
        rc=0
        meson test -C "$dir" --print-errorlogs "$@" || rc=$?
        summarize_tests "$dir"
        exit $rc
        ;;
    bench)
        install_missing
        configure build
        build build
        exec build/tvvr-bench "$@"
        ;;
    fuzz)
        install_missing "${SANITIZER_PACKAGES[@]}"
        secs=${1:-60}
        [[ $secs =~ ^[0-9]+$ ]] || { say "fuzz: SECONDS must be a whole number, got '$secs'"; exit 2; }
        configure build-fuzz -Dfuzz=true -Dtests=false
        # Only the fuzz targets: the rest of build-fuzz is never needed.
        log=$(mktemp)
        if ! ninja -C build-fuzz fuzz/fuzz_nrrd fuzz/fuzz_tf fuzz/fuzz_bov fuzz/fuzz_legacy_vtk fuzz/fuzz_vtk_blocks fuzz/fuzz_vti fuzz/fuzz_serve_rules >"$log" 2>&1; then
            cat "$log" >&2; rm -f "$log"; say "build failed"; exit 1
        fi
        rm -f "$log"
        rc=0
        for t in nrrd tf bov legacy_vtk vtk_blocks vti serve_rules; do
            # New inputs go to the first folder (build-fuzz/corpus/T); the seeds stay as committed.
            mkdir -p "build-fuzz/corpus/$t" "build-fuzz/artifacts"
            say "fuzz_$t for $secs s"
            "build-fuzz/fuzz/fuzz_$t" -max_total_time="$secs" -max_len=8192 -print_final_stats=1 \
                -artifact_prefix="build-fuzz/artifacts/$t-" "build-fuzz/corpus/$t" "fuzz/corpus/$t" || rc=$?
        done
        ((rc == 0)) || say "a fuzz target failed: the input is in build-fuzz/artifacts/"
        exit $rc
        ;;
    *)
        sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'
        [[ $cmd == help || $cmd == -h || $cmd == --help ]] || exit 2
        ;;
esac
