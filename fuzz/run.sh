#!/usr/bin/env bash
# Fuzzes every parser entry point of neuromotor-fuzzkit with cargo-fuzz (libFuzzer, nightly
# toolchain; cargo-fuzz is installed from crates.io when missing), each for a stated number of
# executions — by default urdf 600,000, log_csv 1,400,000, model 3,000,000, network, som_map
# reacher and options 2,000,000 each, teleop 200,000 (a replay per accepted recording), model_file 500,000, and the CLI's own parsers (cli_options, cli_states 1,000,000):
# 1.55 × 10⁷ in all, about 20 minutes on two cores (the URDF target runs
# about 1,000 inputs a second, the others 2,000 to 40,000); RUNS=N sets every target's count —
# two targets at a time, from corpora
# seeded with real inputs (crates/fuzzkit's seeds). Prints and writes fuzz/results/summary.md:
# executions, time, coverage, corpus size and crashes per target. A crash leaves its input in
# fuzz/artifacts/TARGET/; turn it into a regression test in crates/fuzzkit/tests/.
#
#   [RUNS=N] fuzz/run.sh [TARGET...]
#   fuzz/run.sh --summary        (the table again from the logs of the last runs)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
declare -A default=([urdf]=600000 [log_csv]=1400000 [model]=3000000 [network]=2000000 [som_map]=2000000 [reacher]=2000000 [teleop]=200000 [options]=2000000
  [cli_options]=1000000 [cli_states]=1000000 [model_file]=500000 [ros2_bag]=1000000)
summary_only=0
if [ "${1:-}" = --summary ]; then summary_only=1; shift; fi
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(urdf log_csv model network som_map reacher teleop options model_file cli_options cli_states ros2_bag)
if [ $summary_only = 0 ]; then
cargo +nightly fuzz --version >/dev/null 2>&1 || cargo install -q cargo-fuzz --locked
cd "$root"
cargo run -q --release -p neuromotor-fuzzkit --example write_seeds -- "$here/corpus" >/dev/null
cargo run -q --release -p neuromotor --example write_seeds -- "$here/corpus" >/dev/null
mkdir -p "$here/results" "$here/logs"
cd "$here"
cargo +nightly fuzz build -O
for t in "${targets[@]}"; do echo "$t ${RUNS:-${default[$t]}}"; done | xargs -P 2 -L 1 sh -c \
  'cargo +nightly fuzz run -O "$0" "corpus/$0" -- -runs="$1" -max_len=65536 -print_final_stats=1 -close_fd_mask=3 > "logs/$0.log" 2>&1 || true'
fi
cd "$here"
python3 - "${targets[@]}" <<'PY'
import os, re, sys
rows, total = [], 0
for t in sys.argv[1:]:
    log = open(f"logs/{t}.log", errors="replace").read()
    stat = lambda k: int(m.group(1)) if (m := re.search(rf"stat::{k}:\s+(\d+)", log)) else 0
    execs, secs = stat("number_of_executed_units"), stat("total_duration")  # total_duration absent in some versions
    done = re.findall(r"#(\d+)\s+DONE\s+cov: (\d+) ft: (\d+) corp: (\d+)", log)
    cov, ft, corp = (done[-1][1], done[-1][2], done[-1][3]) if done else ("?", "?", "?")
    rate = re.findall(r"exec/s: (\d+)", log)
    art = f"artifacts/{t}"
    crashes = len([f for f in os.listdir(art) if f.startswith(("crash-", "oom-", "timeout-"))]) if os.path.isdir(art) else 0
    if "ERROR: libFuzzer" in log or "panicked" in log:
        crashes = max(crashes, 1)
    total += execs
    rows.append(f"| {t} | {execs:,} | {rate[-1] if rate else '?'} | {cov} | {ft} | {corp} | {crashes} |")
out = ["| target | executions | exec/s (last) | coverage (edges) | features | corpus | crashes |", "|---|---|---|---|---|---|---|", *rows,
       f"| **total** | **{total:,}** | | | | | |"]
text = "\n".join(out) + "\n"
print(text)
open("results/summary.md", "w").write(text)
PY
