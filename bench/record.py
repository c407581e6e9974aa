"""One row of bench/all.sh's table: each peer comparison calls `record` after printing its
result; the row goes to the JSON-lines file named by BENCH_ROWS (nowhere when it is unset, so
the scripts also run alone)."""
import json
import os


def record(work, ours_s, peer, peer_s, ratio, ratio_is, goal, met, note=""):
    """`ratio_is` says what `ratio` is ("peer / ours" — a speed-up — or "ours / peer");
    `goal` is the target on that ratio, as text; `met` whether the ratio meets it (None for a
    row reported without a goal, e.g. a throughput)."""
    path = os.environ.get("BENCH_ROWS")
    if not path:
        return
    row = {"work": work, "ours_s": ours_s, "peer": peer, "peer_s": peer_s, "ratio": ratio,
           "ratio_is": ratio_is, "goal": goal, "met": None if met is None else bool(met), "note": note}
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")
