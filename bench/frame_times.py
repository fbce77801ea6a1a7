#!/usr/bin/python3
"""Frame times of one run from its --metrics CSV: are they flat over the series?

    bench/frame_times.py METRICS.csv [--per-frame] [--step-bytes B]
    bench/frame_times.py --pooled METRICS.csv METRICS.csv ...

A frame's time is the interval between its appearance and the previous frame's (appears_s);
the first frame's is its latency from the start (scan, set-up and its own read included), so it
is reported apart and the comparison starts at the second frame. Prints the first 10 % of the
intervals (at least one) against the last 10 %, their ratio (target: last / first within 5 %),
and the mean of each stage over the frames, from the CSV's columns (docs/metrics.md):
read = read_end - read_start, to group = distributed - read_end (the host's work on the step,
and the wait for a node that is still busy with the frame before), init = init_end -
distributed, ray cast = raycast_end - init_end, composite = composite_end - raycast_end, written
= written - composite_end. One line per frame besides with --per-frame. With --step-bytes B (a
step's bytes in its file), the reads' rate: B / the mean read, and N x B / frame 0's read start
(the range scan's rate where the run scanned every step before its first frame).

--pooled takes the runs of one job (the same series and options) and compares the mean, over
the runs, of each interval: for a short series, where one run's first and last 10 % are one or
two intervals of a few milliseconds (and with two frames a node in flight, frames appear in
pairs), the runs' mean is the comparison that noise does not decide.
"""
import csv
import math
import sys


def pooled(paths):
    runs = []
    for p in paths:
        with open(p) as f:
            t = sorted(float(r["appears_s"]) for r in csv.DictReader(f))
        runs.append([b - a for a, b in zip(t, t[1:])])
    n = min(len(r) for r in runs)
    if n < 2:
        sys.exit("--pooled: runs of at least 3 frames are needed")
    mean = [sum(r[i] for r in runs) / len(runs) for i in range(n)]
    k = max(1, math.ceil(0.1 * n))
    # Pairs of intervals as well: with two frames in flight a node's frames appear in pairs.
    k2 = max(2, k + (k % 2))
    first, last = sum(mean[:k]) / k, sum(mean[-k:]) / k
    first2, last2 = sum(mean[:k2]) / k2, sum(mean[-k2:]) / k2
    print(f"{len(runs)} runs of {n + 1} frames: interval means over the runs, frames 1..{n}: " +
          " ".join(f"{x * 1000:.1f}" for x in mean) + " ms")
    print(f"first 10 % ({k} intervals): {first * 1000:.2f} ms, last 10 %: {last * 1000:.2f} ms, last / first {last / first:.3f}; "
          f"first {k2} against last {k2}: {first2 * 1000:.2f} / {last2 * 1000:.2f} ms = {last2 / first2:.3f}")


def main():
    args = sys.argv[1:]
    if args and args[0] == "--pooled":
        return pooled(args[1:])
    per_frame = "--per-frame" in args
    args = [a for a in args if a != "--per-frame"]
    step_bytes = None
    if "--step-bytes" in args:
        i = args.index("--step-bytes")
        step_bytes = float(args[i + 1])
        del args[i:i + 2]
    if len(args) != 1:
        sys.exit(__doc__)
    with open(args[0]) as f:
        rows = [r for r in csv.DictReader(f)]
    rows.sort(key=lambda r: float(r["appears_s"]))
    if len(rows) < 3:
        sys.exit(f"{args[0]}: {len(rows)} frames; at least 3 are needed")
    t = [float(r["appears_s"]) for r in rows]
    gaps = [b - a for a, b in zip(t, t[1:])]  # gaps[i]: frame i + 1
    k = max(1, math.ceil(0.1 * len(gaps)))
    first, last = sum(gaps[:k]) / k, sum(gaps[-k:]) / k

    def col(r, name):
        v = r.get(name, "")
        return float(v) if v not in ("", None) else math.nan

    stages = [("read", "read_start_s", "read_end_s"), ("to group", "read_end_s", "distributed_s"),
              ("init", "distributed_s", "init_end_s"), ("ray cast", "init_end_s", "raycast_end_s"),
              ("composite", "raycast_end_s", "composite_end_s"), ("written", "composite_end_s", "written_s")]
    if per_frame:
        print("frame,appears_s,interval_s," + ",".join(s[0].replace(" ", "_") + "_s" for s in stages))
        for i, r in enumerate(rows):
            iv = t[i] - (t[i - 1] if i else 0.0)
            print(f"{r['frame']},{t[i]:.4f},{iv:.4f}," + ",".join(f"{col(r, b) - col(r, a):.4f}" for _, a, b in stages))
    print(f"frames {len(rows)}: first frame appears at {t[0]:.3f} s, the whole run {t[-1]:.3f} s")
    print(f"between frames: mean {sum(gaps) / len(gaps):.4f} s, min {min(gaps):.4f}, max {max(gaps):.4f}")
    print(f"first 10 % ({k} intervals, frames 1-{k}): {first:.4f} s; last 10 % (frames {len(rows) - k}-{len(rows) - 1}): "
          f"{last:.4f} s; last / first {last / first:.3f}")
    body = rows[1:]  # the first frame's stages include the set-up
    means = []
    for name, a, b in stages:
        vals = [col(r, b) - col(r, a) for r in body]
        vals = [v for v in vals if not math.isnan(v)]
        means.append(f"{name} {sum(vals) / len(vals):.4f}" if vals else f"{name} -")
    print("stages, mean over frames 1..: " + ", ".join(means) + " s")
    r0 = rows[0]
    print("frame 0's stages: " + ", ".join(f"{n} {col(r0, b) - col(r0, a):.4f}" for n, a, b in stages) +
          f" s (read starts at {col(r0, 'read_start_s'):.3f} s)")
    if step_bytes:
        reads = [col(r, "read_end_s") - col(r, "read_start_s") for r in body]
        print(f"reads: {step_bytes / (sum(reads) / len(reads)) / 1e6:.0f} MB/s a step (frames 1..), "
              f"{len(rows) * step_bytes / col(r0, 'read_start_s') / 1e6:.0f} MB/s from the start to frame 0's read")


if __name__ == "__main__":
    main()
