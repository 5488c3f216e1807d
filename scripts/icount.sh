#!/usr/bin/env bash
# Deterministic instruction counts (valgrind's callgrind) of the hot paths: each figure is the
# difference of two runs that differ only in the repetition count, divided by that difference,
# so that set-up cancels. Counts do not drift with machine load, unlike wall time.
#
#   scripts/icount.sh            # needs valgrind (apt-get install valgrind)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p controller --example icount
cargo build --release -q -p plant

count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 | awk '/Collected/ {print $4}'; }
per() { # name, reps_low, reps_high, command...
  local name=$1 lo=$2 hi=$3; shift 3
  local a b
  a=$(count "$@" "$lo")
  b=$(count "$@" "$hi")
  printf '%-34s %12d instructions\n' "$name" $(( (b - a) / (hi - lo) ))
}

bin=target/release/examples/icount
per "control step, f64, N=100, Hill on" 0 200 "$bin" step-f64
per "control step, f32, N=100, Hill on" 0 200 "$bin" step-f32
per "QP on an arm Gram matrix, cold" 0 200 "$bin" qp-cold
per "QP on an arm Gram matrix, warm" 0 200 "$bin" qp-warm
per "reach design, Hill on, 4 starts" 0 2 "$bin" design
per "re-design, f32, 1 start (firmware)" 0 2 "$bin" redesign-f32

plant_steps() { # hill, activations, steps
  valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/plant simulate \
    --hill "$1" --activations "$2" --duration "$(awk "BEGIN {print $3 * 1e-5}")" 2>&1 | awk '/Collected/ {print $4}'
}
for case in "off 0,0,0,0,0,0,0,0,0,0,0,0 passive" "off 0,0.8,0,0,0,0,0.3,0,0,0.5,0,0 muscles_hill_off" "on 0,0.8,0,0,0,0,0.3,0,0,0.5,0,0 muscles_hill_on"; do
  set -- $case
  a=$(plant_steps "$1" "$2" 2000)
  b=$(plant_steps "$1" "$2" 4000)
  printf '%-34s %12d instructions\n' "plant step, N=100, $3" $(( (b - a) / 2000 ))
done
