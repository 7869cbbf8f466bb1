#!/bin/bash
# Does progress reporting slow the sweep? `sphx bench sweep` alternated, round after round, for an
# older build (BEFORE), this build with progress on (stderr a file, as in a log) and with --quiet.
#   bench/progress_overhead.sh BEFORE_SPHX AFTER_SPHX PARTICLES.csv [REPEAT=9] [ROUNDS=5]
# Prints each run's JSON median, then per variant the median over rounds and the lowest.
set -euo pipefail
before=$1 after=$2 particles=$3 repeat=${4:-9} rounds=${5:-5}
run() {
  local bin=$1
  shift
  "$bin" bench sweep --particles "$particles" --rc 0.25 --gamma 5/3 --repeat "$repeat" "$@" | tail -1
}
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for _ in $(seq "$rounds"); do
  echo "before $(run "$before" 2>/dev/null)" >>"$out"
  echo "after $(run "$after" 2>"$out.err")" >>"$out"  # progress lines go to a file, as in a log
  echo "quiet $(run "$after" --quiet)" >>"$out"
done
rm -f "$out.err"
python3 - "$out" <<'PY'
import json, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    name, js = line.split(" ", 1)
    runs.setdefault(name, []).append(json.loads(js)["median_s"])
for name, v in runs.items():
    print(f"{name:7s} median {statistics.median(v):.4f} s  lowest {min(v):.4f} s  rounds {' '.join(f'{x:.4f}' for x in v)}")
PY
