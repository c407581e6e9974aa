"""Gathers bench/all.sh's run into one table: the peer comparisons' rows (BENCH_ROWS, written
by record.py) and the criterion medians of the benches this run wrote, with the machine, date
and commit. Writes all.json, peers.csv, criterion.csv, machine.csv and report.md (Markdown
tables in the report's form, each followed by its CSV link, which `neuromotor readme` copies
into the README).

    python3 bench/collect.py OUT CRITERION_DIR START_EPOCH QUICK
"""
import csv
import datetime
import json
import os
import platform
import subprocess
import sys
import time


def human(seconds):
    """A time with its unit, three significant digits."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if seconds >= scale or unit == "ns":
            v = seconds / scale
            return f"{v:.3g} {unit}" if v < 1000 else f"{v:,.0f} {unit}"
    return str(seconds)


def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def criterion(root, since):
    out = []
    for d, _, files in os.walk(root):
        if os.path.basename(d) != "new" or "estimates.json" not in files:
            continue
        est = os.path.join(d, "estimates.json")
        if os.path.getmtime(est) < since:
            continue  # left from an earlier run
        with open(os.path.join(d, "benchmark.json")) as f:
            bid = json.load(f)["full_id"]
        with open(est) as f:
            median = json.load(f)["median"]["point_estimate"] * 1e-9
        out.append({"id": bid, "median_s": median})
    return sorted(out, key=lambda r: r["id"])


def table(name, caption, columns, rows):
    lines = [f"*{caption}*", "", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + f"\n\n([{name}.csv]({name}.csv))\n"


def write_csv(path, columns, rows):
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        w.writerows(rows)
    os.replace(path + ".tmp", path)


def main():
    out, crit_dir, start, quick = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4] == "1"
    peers = [json.loads(l) for l in open(os.path.join(out, "rows.jsonl")) if l.strip()]
    crit = criterion(crit_dir, start)
    # ImexEuler's accuracy as the newton-xu report measured it in this run (all.sh keeps that
    # part of its results): its trajectory over the report's test sequence against RK4 at a fine step.
    accuracy = "accuracy not measured (no newton-xu results in this run)"
    try:
        check = json.load(open(os.path.join(out, "newton-xu-imex.json"))).get("imex")
        if check:
            accuracy = (f"within {check['imex_max_rad']:.1e} rad of RK4 at {check['fine_step']:.0e} s over the "
                        f"newton-xu test sequence (the report's measurement)")
    except (OSError, ValueError, KeyError):
        pass
    # The whole loop tick against the paper's 25 Hz real time (goal ≥ 10,000×).
    for c in crit:
        if c["id"].startswith("loop_tick/"):
            r = 0.04 / c["median_s"]
            # The goal names the tick with an integrator fitted to the plant's stiffness
            # (ImexEuler), as the newton-xu report judges it; RK4, the option the report's other
            # runs use, is shown beside it as a reference.
            imex = "imex" in c["id"]
            note = (f"plant ImexEuler at 20 ms: {accuracy}" if imex
                    else "plant RK4 at 1 ms (the report's other runs; a reference row)")
            peers.append({"work": f"whole loop tick ({c['id']}, criterion)", "ours_s": c["median_s"], "peer": "real time (40 ms tick)",
                          "peer_s": 0.04, "ratio": r, "ratio_is": "peer / ours", "goal": "≥ 10000" if imex else "—",
                          "met": r >= 10000 if imex else None, "note": note})
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    machine = {
        "cpu": cpu(),
        "cores": os.cpu_count(),
        "system": f"{platform.system()} {platform.release()}",
        "date": datetime.date.today().isoformat(),
        "commit": commit,
        "run": "bench/all.sh --quick" if quick else "bench/all.sh",
        "minutes": round((time.time() - start) / 60, 1),
    }
    with open(os.path.join(out, "all.json.tmp"), "w") as f:
        json.dump({"machine": machine, "peers": peers, "criterion": crit}, f, indent=1)
    os.replace(os.path.join(out, "all.json.tmp"), os.path.join(out, "all.json"))
    mcols = ["machine", "cores", "system", "date", "commit", "run", "minutes"]
    mrow = [machine["cpu"], machine["cores"], machine["system"], machine["date"], machine["commit"],
            f"`{machine['run']}`", machine["minutes"]]
    pcols = ["work", "ours", "peer", "peer's", "ratio", "goal", "met", "note"]
    prow = [[p["work"], human(p["ours_s"]), p["peer"], human(p["peer_s"]), f"{p['ratio']:.3g} ({p['ratio_is']})",
             p["goal"], "—" if p["met"] is None else "met" if p["met"] else "**not met**", p["note"]] for p in peers]
    ccols = ["benchmark", "median"]
    crow = [[c["id"], human(c["median_s"])] for c in crit]
    write_csv(os.path.join(out, "machine.csv"), mcols, [mrow])
    write_csv(os.path.join(out, "peers.csv"), ["work", "ours_s", "peer", "peer_s", "ratio", "ratio_is", "goal", "met", "note"],
              [[p[k] for k in ("work", "ours_s", "peer", "peer_s", "ratio", "ratio_is", "goal", "met", "note")] for p in peers])
    write_csv(os.path.join(out, "criterion.csv"), ["benchmark", "median_s"], [[c["id"], c["median_s"]] for c in crit])
    met = sum(p["met"] is True for p in peers)
    goals = sum(p["met"] is not None for p in peers)
    md = "\n".join([
        "# neuromotor performance",
        "",
        f"Written by `{machine['run']}`; {met} of {goals} peer goals met. Every figure was measured on the machine "
        "below in this run; timings vary by about ±15 % from run to run.",
        "",
        table("machine", "Where and when", mcols, [mrow]),
        table("peers", "Against peers, side by side in one run (one core each)", pcols, prow),
        table("criterion", "Criterion benches (median; `cargo bench`)", ccols, crow),
    ])
    with open(os.path.join(out, "report.md.tmp"), "w") as f:
        f.write(md)
    os.replace(os.path.join(out, "report.md.tmp"), os.path.join(out, "report.md"))
    print(md)


main()
