#!/usr/bin/env bash
# `neuromotor ros2 control` over DDS on loopback, as a user runs it (release build, separate
# processes): the latency the node adds from a joint state's arrival to its command's
# publication at 500 Hz and 1 kHz, against our simulated robot (`ros2 sim`) and against a
# robot played by Eclipse Cyclone DDS (crates/ros2/tests/peer/robot.py); missed deadlines
# over MINUTES at 500 Hz, idle and beside two busy processes; and feedback-error learning
# through DDS on `ros2 sim` (our plant and MuJoCo's): tracking RMS on held-out moves, the
# trained networks frozen, against PID alone on the same moves. The deadline runs are made
# twice: under Linux's normal time sharing, and with the node and the robot under SCHED_FIFO
# at priority 50 with their memory locked (`--realtime-priority 50`, as ros2_control runs;
# needs root or CAP_SYS_NICE), the busy processes left at normal priority.
# Issue 31's goals: p99 ≤ 0.5 ms at 1 kHz; 0 missed in 10 min at 500 Hz idle, ≤ 0.1 % busy;
# learning cuts the held-out RMS ≥ 5× on the 7-DOF arm.
#
#   [PLANTS="ours mujoco"] bench/ros2/run.sh [--minutes M] [--train-minutes T] [--learning-rate R]
#       [--only latency,deadlines,realtime,learning] [--learning-only] [--out FILE]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
minutes=10 train=5 rate=0.01 out= only=latency,deadlines,realtime,learning
while [ $# -gt 0 ]; do
  case $1 in
    --minutes) minutes=$2; shift 2 ;;
    --train-minutes) train=$2; shift 2 ;;
    --learning-rate) rate=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --learning-only) only=learning; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
cd "$root"
eval "$(scripts/mujoco-setup.sh)"
eval "$(scripts/ros2-peers.sh)"
cargo build --release -q -p neuromotor --features mujoco
bin=$root/target/release/neuromotor
peer=$root/crates/ros2/tests/peer
export CYCLONEDDS_URI="file://$peer/cyclone-loopback.xml"
work=$(mktemp -d)
"$bin" models export seven-dof --out "$work/seven.urdf" >/dev/null
domain=77
# Whether section $1 is to be run.
wanted() { case ",$only," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }

# The node's summary line as table cells: ticks, missed (%), p50 / p99 / max µs, delivery p99.
cells() {
  python3 - "$1" <<'PY'
import re, sys
s = open(sys.argv[1]).read()
m = re.search(r"(\d+) ticks at [\d.]+ Hz, (\d+) missed deadlines.*?p50 (\d+) µs, p99 (\d+) µs, "
              r"max (\d+) µs \(from the state's DDS source timestamp: p50 (\d+) µs, p99 (\d+) µs\); "
              r"tracking RMS ([\d.]+) rad", s, re.S)
if not m:
    sys.exit("no summary in " + sys.argv[1] + ":\n" + s)
t, miss, p50, p99, mx, d50, d99, rms = m.groups()
print(f"{t} | {miss} ({100 * int(miss) / int(t):.3f} %) | {p50} / {p99} / {mx} | {d99} | {rms}")
PY
}

# run ROBOT RATE SECONDS LOG -- node options: the robot (ours|cyclone|mujoco), then the node;
# SIM_OPTS: more options of `ros2 sim`.
# The node starts first and waits for the robot's first state, so that the arm never hangs
# uncontrolled; the robot ends after SECONDS and the node's watchdog ends the run.
run() {
  local robot=$1 rate=$2 secs=$3 log=$4 urdf=$work/seven.urdf
  shift 4
  [ "$robot" = cyclone ] && urdf=$peer/pendulums.urdf
  "$bin" ros2 control --urdf "$urdf" --only-loopback --domain $domain --rate "$rate" \
    --duration "$((secs + 5))" "$@" >"$log" 2>&1 &
  local node_pid=$!
  sleep 1
  case $robot in
    cyclone) "$NEUROMOTOR_CYCLONE_PEER" "$peer/robot.py" $domain "$secs" "$rate" >/dev/null 2>&1 ;;
    *) "$bin" ros2 sim --urdf "$urdf" --plant "$robot" --only-loopback --domain $domain \
         --rate "$rate" --duration "$secs" ${SIM_OPTS:-} >/dev/null 2>&1 ;;
  esac
  wait $node_pid || true
}

table=$(mktemp)
{
  echo "Measured on $(nproc) cores, $(date -u +%Y-%m-%d), \`bench/ros2/run.sh --minutes $minutes --train-minutes $train --learning-rate $rate --only $only\`."
  if wanted latency || wanted deadlines || wanted realtime; then
    echo
    echo "| robot | rate | run | ticks | missed deadlines | state → command p50 / p99 / max, µs | from the DDS source stamp, p99 µs | tracking RMS, rad |"
    echo "|---|---|---|---|---|---|---|---|"
  fi
  wanted latency && for rate in 500 1000; do
    for robot in ours cyclone; do
      run $robot $rate 60 "$work/lat.log" --controller fel
      echo "| $robot | $rate Hz | 60 s, PID + NN | $(cells "$work/lat.log") |"
    done
  done
  # deadlines LABEL [NODE OPTIONS]: MINUTES idle, then MINUTES beside two busy processes.
  deadlines() {
    local label=$1
    shift
    run ours 500 $((minutes * 60)) "$work/idle.log" --controller fel "$@"
    echo "| ours | 500 Hz | $minutes min idle, PID + NN$label | $(cells "$work/idle.log") |"
    python3 -c "while True: pass" & b1=$!
    python3 -c "while True: pass" & b2=$!
    run ours 500 $((minutes * 60)) "$work/busy.log" --controller fel "$@"
    kill $b1 $b2
    echo "| ours | 500 Hz | $minutes min beside two busy processes, PID + NN$label | $(cells "$work/busy.log") |"
  }
  if wanted deadlines; then deadlines ""; fi
  if wanted realtime; then
    SIM_OPTS="--realtime-priority 50" deadlines ", SCHED_FIFO 50" --realtime-priority 50
  fi
  wanted learning || exit 0
  echo
  echo "| plant behind \`ros2 sim\` | PID alone, held-out RMS rad | PID + NN after $train min on-line (learning rate $rate), frozen, held-out RMS rad | ratio | goal ≥ 5× | the same, the networks still learning on the held-out moves | ratio |"
  echo "|---|---|---|---|---|---|---|"
  for plant in ${PLANTS:-ours mujoco}; do
    run $plant 250 60 "$work/pid.log" --controller pid --seed 2
    run $plant 250 $((train * 60)) "$work/train.log" --controller fel --learning-rate "$rate" --save-weights "$work/w.json"
    run $plant 250 60 "$work/test.log" --controller fel --seed 2 --learning-rate 0 --load-weights "$work/w.json"
    run $plant 250 60 "$work/online.log" --controller fel --seed 2 --learning-rate "$rate" --load-weights "$work/w.json"
    python3 - "$plant" "$work/pid.log" "$work/test.log" "$work/online.log" <<'PY'
import re, sys
rms = [float(re.search(r"tracking RMS ([\d.]+) rad", open(f).read()).group(1)) for f in sys.argv[2:]]
r, o = rms[0] / rms[1], rms[0] / rms[2]
print(f"| {sys.argv[1]} (seven-dof) | {rms[0]:.4f} | {rms[1]:.4f} | {r:.1f}× | {'met' if r >= 5 else 'not met'} | {rms[2]:.4f} | {o:.1f}× |")
PY
  done
} | tee "$table"
if [ -n "$out" ]; then cp "$table" "$out"; fi
