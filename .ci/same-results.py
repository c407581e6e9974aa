#!/usr/bin/env python3
"""Two report folders of `neuromotor reproduce` (same seed; e.g. one thread and two) must hold
the same results.json for every experiment, timings aside.

    python3 .ci/same-results.py REPORT_A REPORT_B
"""
import json
import os
import sys

# Fields that measure the machine, not the run.
TIMING = {"predict_micros", "fit_seconds", "four_controller_wall", "speed_ratio", "wall_time",
          "mean_plan_ms", "seconds", "wall", "ms"}


def timing(key):
    return key in TIMING or "wall" in key or key.endswith("_ms") or key.endswith("_seconds")


def walk(a, b, path, out):
    if type(a) is not type(b):
        out.append(f"{path}: {type(a).__name__} against {type(b).__name__}")
    elif isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in one")
            elif not timing(k):
                walk(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} against {len(b)} items")
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                walk(x, y, f"{path}[{i}]", out)
    elif a != b:
        out.append(f"{path}: {a!r} against {b!r}")


def main():
    a_dir, b_dir = sys.argv[1], sys.argv[2]
    names = sorted(n for n in os.listdir(a_dir) if os.path.isfile(os.path.join(a_dir, n, "results.json")))
    if not names:
        sys.exit(f"{a_dir}: no experiment results")
    diffs = []
    for n in names:
        with open(os.path.join(a_dir, n, "results.json")) as f:
            a = json.load(f)
        with open(os.path.join(b_dir, n, "results.json")) as f:
            b = json.load(f)
        walk(a, b, n, diffs)
    for d in diffs[:40]:
        print(d)
    if diffs:
        sys.exit(f"{len(diffs)} differences between {a_dir} and {b_dir} (timings ignored)")
    print(f"same results in {len(names)} experiments: {', '.join(names)}")


main()
