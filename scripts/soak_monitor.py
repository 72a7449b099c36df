#!/usr/bin/env python3
"""Samples a running pipeline for scripts/soak.sh: every --period seconds (wall clock), the nodelet
manager's resident memory (/proc/PID/status VmRSS) and the stages' figures from /diagnostics (frame times,
counts, world cells), one CSV row each, until --duration seconds have passed. Then prints the summary:
RSS after the warm-up and at the end (growth in %), each stage's median frame time over the two halves after
the warm-up, and the stereo pairs taken per period (the rate).

Usage: soak_monitor.py --pid PID --out FILE.csv [--duration 600] [--period 10] [--warmup 60]
"""
import argparse
import csv
import statistics
import sys
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray

FIELDS = [("stereo", "last frame ms"), ("stereo", "pairs processed"), ("kinfu", "last frame ms"),
          ("kinfu", "frames"), ("kinfu", "tracked"), ("kinfu", "time jumps"), ("kinfu", "world cells"),
          ("terrain", "last update ms"), ("terrain", "updates")]


def rss_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pid", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--period", type=float, default=10.0)
    ap.add_argument("--warmup", type=float, default=60.0)
    args = ap.parse_args(rospy.myargv()[1:])
    rospy.init_node("soak_monitor", anonymous=True, disable_signals=True)
    latest = {}

    def on_diag(msg):
        for s in msg.status:
            stage = s.name.split(":")[0].strip("/")
            for kv in s.values:
                latest[(stage, kv.key)] = kv.value

    rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=50)
    rows = []
    start = time.monotonic()
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "rss_mb"] + ["%s %s" % k for k in FIELDS])
        while time.monotonic() - start < args.duration:
            time.sleep(args.period)
            t = time.monotonic() - start
            try:
                rss = rss_mb(args.pid)
            except OSError:
                print("soak_monitor: the manager (pid %d) is gone at %.0f s" % (args.pid, t))
                return 1
            row = [round(t, 1), round(rss, 1)] + [latest.get(k, "") for k in FIELDS]
            rows.append(row)
            w.writerow(row)
            f.flush()

    def num(v):
        try:
            return float(v)
        except (TypeError, ValueError):
            return float("nan")

    after_warmup = [r for r in rows if r[0] >= args.warmup]
    if len(after_warmup) < 2:
        print("soak_monitor: too short for a summary")
        return 1
    rss0, rss1 = after_warmup[0][1], max(r[1] for r in after_warmup[-3:])
    growth = 100.0 * (rss1 - rss0) / rss0
    print("soak: %.0f s, manager RSS %.1f MB after the %.0f s warm-up, %.1f MB at the end (%+.1f %%), peak %.1f MB"
          % (rows[-1][0], rss0, args.warmup, rss1, growth, max(r[1] for r in rows)))
    # Frame times compared over the two halves after the warm-up: a sample every period is one frame's time,
    # too noisy to compare single minutes.
    half = len(after_warmup) // 2
    first, last = after_warmup[:half], after_warmup[half:]
    for i, (stage, key) in enumerate(FIELDS):
        if not key.endswith("ms"):
            continue
        a = [num(r[2 + i]) for r in first]
        b = [num(r[2 + i]) for r in last]
        a = [x for x in a if x == x]
        b = [x for x in b if x == x]
        if a and b:
            print("  %s %s: median %.1f over the first half after the warm-up, %.1f over the second" %
                  (stage, key, statistics.median(a), statistics.median(b)))
    pairs = [num(r[2 + FIELDS.index(("stereo", "pairs processed"))]) for r in after_warmup]
    steps = [b - a for a, b in zip(pairs, pairs[1:]) if a == a and b == b]
    if steps:
        print("  stereo pairs per %.0f s: first %.0f, last %.0f, lowest %.0f" % (args.period, steps[0], steps[-1], min(steps)))
    for stage, key in [("kinfu", "frames"), ("kinfu", "tracked"), ("kinfu", "time jumps"), ("kinfu", "world cells"),
                       ("terrain", "updates")]:
        print("  %s %s: %s" % (stage, key, latest.get((stage, key), "?")))
    return 0 if growth <= 5.0 else 2


if __name__ == "__main__":
    sys.exit(main())
