#!/usr/bin/env bash
# sphx sweep shared among MPI ranks (issue 16): 1, 2 and 3 ranks write the same bytes; they agree with a
# plain (one-process) sweep to rounding; an unwritable output stops every rank with its message and no file.
#   tests/cli/test_shared_sweep.sh SPHX [MPIRUN]
set -euo pipefail
source "$(dirname "$0")/mpi_script.sh"

"$sphx" sample --N 3000 --rc 0.25 --seed 5 --out "$tmp/p.csv" >/dev/null
args=(sweep --particles "$tmp/p.csv" --rc 0.25 --gamma 5/3 --probes-per-shell 4 --h-values 80 --nn-window 1:40 --quiet)
for k in 1 2 3; do
  "$mpirun" -np $k "$sphx" "${args[@]}" --kernel wendland-c2 --out "$tmp/c$k.csv" --optima "$tmp/o$k.csv" \
    --crossings "$tmp/x$k.csv"
done
for k in 2 3; do
  for f in c o x; do cmp "$tmp/${f}1.csv" "$tmp/$f$k.csv" || fail "$k ranks wrote other $f bytes than 1 rank"; done
done
[ "$(wc -l <"$tmp/o1.csv")" -eq 13 ] || fail "expected 12 probes in the optima"

# The plain sweep groups its sums otherwise: the same grid, N_n and curve lengths, the numbers to rounding.
"$sphx" "${args[@]}" --kernel wendland-c2 --out "$tmp/c0.csv" --optima "$tmp/o0.csv"
[ "$(cut -d, -f1-4 "$tmp/c0.csv" | md5sum)" = "$(cut -d, -f1-4 "$tmp/c1.csv" | md5sum)" ] ||
  fail "a shared sweep has other h values, N_n or curve lengths than a plain one"
worst=$(paste -d, "$tmp/c0.csv" "$tmp/c1.csv" | awk -F, 'NR > 1 {
  d = $5 - $14; if (d < 0) d = -d; s = $5 < 0 ? -$5 : $5; if (s < 1) s = 1; if (d / s > w) w = d / s } END {printf "%.3g", w}')
awk -v w="$worst" 'BEGIN {exit !(w < 1e-9)}' || fail "E_r of the shared and the plain sweep differ by $worst"
worstH=$(paste -d, "$tmp/o0.csv" "$tmp/o1.csv" | awk -F, 'NR > 1 {
  n = NF / 2; d = ($5 - $(n + 5)) / $5; if (d < 0) d = -d; if (d > w) w = d } END {printf "%.3g", w}')
awk -v w="$worstH" 'BEGIN {exit !(w < 1e-6)}' || fail "h at the E_r optimum differs by $worstH (relative)"

# An output rank 0 cannot write: every rank stops with the message, nothing is written, nobody hangs.
set +e
msg=$(timeout 120 "$mpirun" -np 2 "$sphx" "${args[@]}" --out "$tmp/no/such/dir/c.csv" 2>&1)
rc=$?
set -e
[ $rc -ne 0 ] && [ $rc -ne 124 ] || fail "an unwritable output exited $rc"
grep -q "no/such/dir" <<<"$msg" || fail "no message naming the unwritable output: $msg"
[ ! -e "$tmp/no" ] || fail "an unwritable output left files"
# Too little memory for this node's shares: exit 2 on every rank before any work, nothing written.
set +e
msg=$(timeout 120 "$mpirun" -np 2 "$sphx" "${args[@]}" --out "$tmp/small.csv" --memory-limit 1M 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] || fail "a refused share exited $rc, not 2"
grep -q "this node's share of the sweep (2 ranks) needs about" <<<"$msg" || fail "no refusal message: $msg"
[ ! -e "$tmp/small.csv" ] || fail "a refused share wrote its output"
echo "test_shared_sweep: 1, 2 and 3 ranks agree byte for byte; plain sweep within $worst (E_r), $worstH (h_Er)"
