#!/usr/bin/env bash
# triax on its own and under an MPI launcher: one rank without MPI, one rank under mpiexec with
# the same result bit for bit, and more ranks refused with one message (the domain decomposition
# over ranks is not built). Run by ctest as: bash tests/cli/test_ranks.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
RUN_TIMEOUT=60
launcher=(mpiexec)
if [[ $EUID -eq 0 ]]; then launcher+=(--allow-run-as-root); fi
# run_ranks N LOG ARGS...: triax on N ranks (more than the cores allowed), exit status to $rc.
run_ranks() {
  local ranks=$1 log=$2
  shift 2
  rc=0
  timeout "$RUN_TIMEOUT" "${launcher[@]}" --oversubscribe -n "$ranks" "$triax" "$@" >"$log" 2>&1 || rc=$?
}

cat >pair.csv <<'CSV'
id,x,y,z,r,vx,vy,vz,wx,wy,wz
1,-0.0005,0,0,0.00045,0.1,0,0,0,0,0
2,0.0005,0,0,0.00045,-0.1,0,0,0,0,0
CSV
run alone.log sim --particles pair.csv --out alone.csv --steps 2000 --threads 1
expect_ok "sim on its own" alone.log
check "its report names 1 rank x 1 thread" grep -qF "(1 rank x 1 thread)" alone.log

run_ranks 1 one.log sim --particles pair.csv --out one.csv --steps 2000 --threads 2
expect_ok "sim under mpiexec -n 1" one.log
check "its report names 1 rank x 2 threads" grep -qF "(1 rank x 2 threads)" one.log
check "the same result bit for bit" cmp -s alone.csv one.csv

run_ranks 2 two.log sim --particles pair.csv --out two.csv --steps 2000 --threads 1
check "sim on 2 ranks is refused" test "$rc" -ne 0
check "the refusal says why, once" test "$(grep -c "started on 2 MPI ranks" two.log)" -eq 1
check "nothing was written" test ! -e two.csv

echo "$passed passed, $failed failed"
if [[ $failed -ne 0 ]]; then exit 1; fi
