#!/usr/bin/env bash
# sphx study end to end (issue 16): the same results.csv bytes on 1 and 2 MPI ranks and after a SIGKILL
# and --resume; a bad config exits 2 naming its key before any work; a task that cannot write ends the
# run with a clear message and no results.csv.
#   tests/cli/test_study.sh SPHX [MPIRUN]
set -euo pipefail
source "$(dirname "$0")/mpi_script.sh"
cat >"$tmp/c.json" <<'JSON'
{"N": [1000, 2000], "seeds": [1, 2, 3], "rc": [0.25, 1], "gamma": ["5/3"], "probes_per_shell": 5, "h_values": 60}
JSON

# One rank (no launcher: no MPI at all).
"$sphx" study --config "$tmp/c.json" --out "$tmp/one" --quiet
[ "$(tail -n +2 "$tmp/one/results.csv" | wc -l)" -eq $((12 * 15)) ] || fail "expected 12 tasks × 15 probes"
for f in summary.csv report.md report.html scaling.png; do [ -s "$tmp/one/$f" ] || fail "no $f"; done
grep -q "Does the paper's" "$tmp/one/report.md" || fail "the report does not answer the 10 % question"

# Two ranks: the same bytes.
"$mpirun" -np 2 "$sphx" study --config "$tmp/c.json" --out "$tmp/two" --quiet
cmp "$tmp/one/results.csv" "$tmp/two/results.csv" || fail "2 ranks gave other results.csv bytes"
cmp "$tmp/one/summary.csv" "$tmp/two/summary.csv" || fail "2 ranks gave other summary.csv bytes"

# SIGKILL part-way, then --resume: the same bytes, and the finished tasks are not redone.
cat >"$tmp/big.json" <<'JSON'
{"N": [1000, 2000, 4000, 8000], "seeds": 4, "rc": 0.25, "gamma": "5/3", "probes_per_shell": 5, "h_values": 60}
JSON
"$sphx" study --config "$tmp/big.json" --out "$tmp/ref" --quiet
"$sphx" study --config "$tmp/big.json" --out "$tmp/killed" --quiet &
pid=$!
for _ in $(seq 1 200); do
  [ "$(ls "$tmp/killed/tasks" 2>/dev/null | grep -c '^task-[0-9]*\.csv$')" -ge 3 ] && break
  sleep 0.05
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
done_before=$(ls "$tmp/killed/tasks" | grep -c '^task-[0-9]*\.csv$' || true)
[ "$done_before" -ge 1 ] && [ "$done_before" -lt 16 ] || fail "the kill came at a bad time ($done_before of 16 tasks done)"
[ ! -e "$tmp/killed/results.csv" ] || fail "a killed study left a results.csv"
"$sphx" study --config "$tmp/big.json" --out "$tmp/killed" --quiet 2>/dev/null && fail "a second run without --resume was accepted"
out=$("$sphx" study --config "$tmp/big.json" --out "$tmp/killed" --resume 2>&1)
grep -q "$((16 - done_before)) of 16 tasks to run here" <<<"$out" || fail "resume redid finished tasks: $out"
cmp "$tmp/ref/results.csv" "$tmp/killed/results.csv" || fail "kill + --resume gave other results.csv bytes"
"$sphx" study --config "$tmp/c.json" --out "$tmp/killed" --resume --quiet 2>/dev/null && fail "resume with another config"

# Kernels: a list gives a task per kernel, each row names its own in the one kernel column, and their
# optima differ; an unknown kernel exits 2 naming the key and the kernels.
cat >"$tmp/k.json" <<'JSON'
{"N": [1000], "seeds": 1, "rc": 0.25, "gamma": "5/3", "kernel": ["m4", "wendland-c2"], "probes_per_shell": 5, "h_values": 60}
JSON
"$sphx" study --config "$tmp/k.json" --out "$tmp/k" --quiet
[ "$(head -1 "$tmp/k/results.csv" | tr , '\n' | grep -c '^kernel$')" -eq 1 ] || fail "results.csv needs one kernel column"
[ "$(tail -n +2 "$tmp/k/results.csv" | awk -F, '{print $1 ":" $6}' | sort | uniq -c | awk '{print $1 "x" $2}' | tr '\n' ' ')" = \
  "15x0:m4 15x1:wendland-c2 " ] || fail "expected 15 rows of task 0 with m4 and of task 1 with wendland-c2"
[ "$(awk -F, '$1 == 0 {print $11}' "$tmp/k/results.csv")" != "$(awk -F, '$1 == 1 {print $11}' "$tmp/k/results.csv")" ] ||
  fail "wendland-c2 gave the optimal h of m4 at every probe"
echo '{"N": [1000], "seeds": 1, "rc": 0.25, "gamma": 1.4, "kernel": ["m4", "gauss"]}' >"$tmp/badk.json"
set +e
msg=$("$sphx" study --config "$tmp/badk.json" --out "$tmp/badk" 2>&1); rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "'kernel'" <<<"$msg" && grep -q "wendland-c6" <<<"$msg" || fail "bad kernel: exit $rc: $msg"
[ ! -e "$tmp/badk" ] || fail "a bad kernel created its --out"

# A bad config: exit 2 naming the key, nothing created.
echo '{"N": [1000], "seeds": 1, "rc": 0.25, "gamma": 1.4, "probes": 5}' >"$tmp/bad.json"
set +e
msg=$("$sphx" study --config "$tmp/bad.json" --out "$tmp/bad" 2>&1); rc=$?
set -e
[ "$rc" -eq 2 ] || fail "bad key: exit $rc, not 2"
grep -q "'probes'" <<<"$msg" || fail "bad key not named: $msg"
[ ! -e "$tmp/bad" ] || fail "a bad config created its --out"
echo '{"N": [1000], "seeds": 1, "rc": 0.25, "gamma": "5/0"}' >"$tmp/bad2.json"
set +e
msg=$("$sphx" study --config "$tmp/bad2.json" --out "$tmp/bad" 2>&1); rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "'gamma'" <<<"$msg" || fail "bad gamma: exit $rc: $msg"

# A task that cannot write: a clear message naming the file, non-zero, no results.csv (1 and 2 ranks).
mkdir -p "$tmp/ro/tasks"
cp "$tmp/one/config.json" "$tmp/ro/config.json"
if [ "$(id -u)" -ne 0 ]; then
  chmod 555 "$tmp/ro/tasks"
  named="$tmp/ro/tasks"
else
  # root writes anywhere: a directory where a task's file goes makes its rename fail.
  mkdir -p "$tmp/ro/tasks/task-000004.csv/x"
  named="task-000004.csv"
fi
for launch in "" "$mpirun -np 2"; do
  set +e
  msg=$($launch "$sphx" study --config "$tmp/c.json" --out "$tmp/ro" --resume 2>&1); rc=$?
  set -e
  [ "$rc" -ne 0 ] || fail "a task that cannot write was accepted ($launch)"
  grep -q "$named" <<<"$msg" || fail "the message does not name $named: $msg"
  [ ! -e "$tmp/ro/results.csv" ] || fail "a failed study left results.csv"
done
echo "test_study: ok"
