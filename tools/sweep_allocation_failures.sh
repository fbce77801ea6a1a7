#!/bin/bash
# Sweeps allocation failures over a real tvvr render (tests/support/fail_malloc.cpp, preloaded):
# each placement in turn, and reports what the app test forbids: a signal, a hang, an error of
# more than one line, a frame that differs from the run without failures, a temporary left.
#
#   tools/sweep_allocation_failures.sh BIN INPUT FROM TO STEP COUNT [render options...]
#
# BIN: a copy of build/tvvr (never build/tvvr itself while it is rebuilt); INPUT: a series;
# allocations FROM, FROM + STEP, ... below TO fail, COUNT of them each (1: one; 20: a burst;
# 1099511627776: for good). Render options default to -P 4 --image 128x128 --format both.
# FAIL_LIB overrides build/tests/app/libfail_malloc.so. The count of a whole run:
#   LD_PRELOAD=$FAIL_LIB TVVR_FAIL_MALLOC_FROM=-1 TVVR_FAIL_MALLOC_REPORT=calls BIN render ...
# Work goes to ./sweep_FROM: for each finding, err_N (the failing call's stack, from
# TVVR_FAIL_MALLOC_TRACE; symbolize with addr2line -f -C -i -e BIN 0xOFFSET) and, for a run
# alive after 10 s, hang_N (gdb's backtrace of every thread) before it is killed.
set -u
BIN=$(realpath "$1"); INPUT=$(realpath "$2"); from=$3; to=$4; step=$5; count=$6; shift 6
ARGS=("$@"); [ ${#ARGS[@]} -eq 0 ] && ARGS=(-P 4 --image 128x128 --format both)
LIB=$(realpath "${FAIL_LIB:-$(dirname "$0")/../build/tests/app/libfail_malloc.so}")
D=sweep_$from; rm -rf "$D"; mkdir -p "$D"; cd "$D" || exit 2
"$BIN" render "$INPUT" -o ref -q "${ARGS[@]}" 2>/dev/null || { echo "the run without failures failed"; exit 2; }
runs=0; ok=0; fail=0; bad=0; other=0
for ((f = from; f < to; f += step)); do
    rm -rf o; runs=$((runs + 1))
    TVVR_FAIL_MALLOC_TRACE=1 LD_PRELOAD=$LIB TVVR_FAIL_MALLOC_FROM=$f TVVR_FAIL_MALLOC_COUNT=$count \
        "$BIN" render "$INPUT" -o o -q "${ARGS[@]}" 2>err &
    pid=$!
    for _ in $(seq 100); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
    if kill -0 $pid 2>/dev/null; then
        echo "hang at $f"; other=$((other + 1))
        gdb -p $pid -batch -ex "thread apply all bt 30" >hang_$f 2>&1
        kill -9 $pid; wait $pid 2>/dev/null; cp err err_$f; continue
    fi
    wait $pid; rc=$?
    if [ $rc -gt 1 ]; then echo "from $f: exit $rc"; cp err err_$f; other=$((other + 1)); fi
    [ $rc = 0 ] && ok=$((ok + 1)); [ $rc = 1 ] && fail=$((fail + 1))
    if [ $rc = 1 ] && [ "$(grep -vc '^fail_malloc\|^/' err)" != 1 ]; then echo "from $f: not one line"; cp err err_$f; fi
    for x in o/frame_*; do
        [ -e "$x" ] || continue
        cmp -s "$x" "ref/$(basename "$x")" || { bad=$((bad + 1)); echo "from $f: $x differs (exit $rc)"; cp err err_$f; }
    done
    if ls -a o 2>/dev/null | grep -q tmp; then echo "from $f: temporary left"; cp err err_$f; ls -a o >tmp_$f; fi
done
echo "runs $runs completed $ok failed $fail signals/hangs $other differing frames $bad"
