#!/usr/bin/env bash
# triax on its own and under an MPI launcher (docs/architecture.md, "Ranks"): `sim` gives the same
# result bit for bit on 1, 2 and 3 ranks of 1 or 2 threads, while bodies and their contact
# histories move between ranks at every rebuild; one rank under mpiexec equals a process on its
# own; the commands not yet distributed, and more ranks than the sample can be cut into, are
# refused with one message; a test step with the membrane and test A's Simbody platen gives the
# same state on 1, 2 and 3 ranks; a rank killed mid-run ends the job. Run by ctest as: bash tests/cli/test_ranks.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
RUN_TIMEOUT=300
launcher=(mpiexec --oversubscribe --mca mpi_yield_when_idle 1)
if [[ $EUID -eq 0 ]]; then launcher+=(--allow-run-as-root); fi
# run_ranks N LOG ARGS...: triax on N ranks (more than the cores allowed), exit status to $rc.
run_ranks() {
  local ranks=$1 log=$2
  shift 2
  rc=0
  timeout "$RUN_TIMEOUT" "${launcher[@]}" -n "$ranks" "$triax" "$@" >"$log" 2>&1 || rc=$?
}

# The lowest 6 mm of the benchmark packing (3404 grains: 7 blocks of the body pass), each grain
# given a random velocity of up to 0.1 m/s a component, in the confined compression of
# docs/config.md: 1000 steps move grains by up to 0.17 mm, so the candidates are rebuilt (and
# the bodies redistributed among the ranks) several times.
awk 'BEGIN { print "id,x,y,z,r,vx,vy,vz,wx,wy,wz"; srand(7) }
     !/^#/ && $3 < 0.006 - $4 { n++; printf "%d,%.17g,%.17g,%.17g,%.17g,%.6g,%.6g,%.6g,0,0,0\n", n, $1, $2, $3, $4,
                                (rand() - 0.5) * 0.2, (rand() - 0.5) * 0.2, (rand() - 0.5) * 0.2 }' \
  "$data/packing-27000.txt" >grains.csv
cat >compression.toml <<'TOML'
[[plane]]
name = "bottom"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[plane]]
name = "top"
point = [0.0, 0.0, 0.006]
normal = [0.0, 0.0, -1.0]
velocity = [0.0, 0.0, -0.01]

[cylinder]
radius = 0.011
TOML
sim_args=(sim --particles grains.csv --config compression.toml --steps 1000)

run alone.log "${sim_args[@]}" --out alone.csv --threads 1
expect_ok "sim on its own" alone.log
check "its report names 1 rank x 1 thread" grep -qF "(1 rank x 1 thread)" alone.log
check "the candidates were rebuilt during the run" \
  awk '/^neighbour list:/ { found = 1; ok = ($3 + 0 >= 3) } END { exit !(found && ok) }' alone.log

for job in "1 2" "2 1" "2 2" "3 1" "3 2"; do
  read -r ranks threads <<<"$job"
  run_ranks "$ranks" "r$ranks-t$threads.log" "${sim_args[@]}" --out "r$ranks-t$threads.csv" --threads "$threads"
  expect_ok "sim on $ranks ranks x $threads threads" "r$ranks-t$threads.log"
  check "  its report names them once" \
    test "$(grep -cE "\\($ranks ranks? x $threads threads?\\)" "r$ranks-t$threads.log")" -eq 1
  check "  the same bodies, forces and contacts as one rank, bit for bit" cmp -s alone.csv "r$ranks-t$threads.csv"
done

# A test step with the membrane (its nodes move between ranks with the grains), then with test
# A's free-tilting Simbody platen (on rank 0, its pose sent to every rank): bench --sample ends
# each of its three runs with the state in full (contacts, kinetic energy, the platen's load).
run prepare-1600.log prepare --grains 1600 --out sample-1600 --threads 2
expect_ok "prepare a 1600-grain sample" prepare-1600.log
bench_args=(bench --sample sample-1600 --steps 300 --warm-up 100)
run bench-alone.log "${bench_args[@]}" --threads 1
expect_ok "bench --sample on its own" bench-alone.log
check "  its three runs end with their state" test "$(grep -c '  end: ' bench-alone.log)" -eq 3
check "  the membrane runs rebuild the candidates" grep -q "membrane: .*([1-9][0-9]* rebuilds" bench-alone.log
for job in "2 1" "2 2" "3 1"; do
  read -r ranks threads <<<"$job"
  run_ranks "$ranks" "bench-r$ranks-t$threads.log" "${bench_args[@]}" --threads "$threads"
  expect_ok "bench --sample on $ranks ranks x $threads threads" "bench-r$ranks-t$threads.log"
  check "  the membrane, rigid-cylinder and Simbody-platen runs end as on one rank, bit for bit" \
    cmp -s <(grep '  end: ' bench-alone.log) <(grep '  end: ' "bench-r$ranks-t$threads.log")
done

# A rank that dies mid-run (kill -9) ends the job with the launcher's message: no rank is left
# waiting for it, and nothing is written.
rc=0
timeout 120 "${launcher[@]}" -n 2 "$triax" sim --particles grains.csv --config compression.toml --steps 10000000 \
  --out killed.csv --threads 1 --quiet \
  >killed.log 2>&1 &
job=$!
victim=""
for _ in $(seq 300); do
  for environ in /proc/[0-9]*/environ; do  # rank 1 of this job: its launcher's variables say so
    p=${environ#/proc/}
    p=${p%/environ}
    if tr '\0' '\n' <"/proc/$p/cmdline" 2>/dev/null | grep -qx "killed.csv" &&
      tr '\0' '\n' <"$environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then victim=$p; fi
  done
  [[ -n $victim ]] && break
  sleep 0.1
done
sleep 1
if [[ -n $victim ]]; then kill -9 "$victim" || victim=""; fi
wait "$job" || rc=$?
check "a rank of the job was found and killed" test -n "$victim"
check "  the job ends at once (not a hang, not a success)" bash -c "[[ $rc -ne 0 && $rc -ne 124 ]]"
check "  the launcher says which rank died" grep -q "rank 1 .*exited on signal 9" killed.log
check "  nothing was written" test ! -e killed.csv

run_ranks 8 eight.log "${sim_args[@]}" --out eight.csv --threads 1
check "8 ranks for 7 blocks of bodies are refused" test "$rc" -ne 0
check "  the refusal says why, once" test "$(grep -c "cannot be cut among 8 ranks" eight.log)" -eq 1
check "  nothing was written" test ! -e eight.csv

run_ranks 2 prepare.log prepare --grains 400 --out sample
check "prepare on 2 ranks is refused" test "$rc" -ne 0
check "  the refusal says why, once" test "$(grep -c "runs on one rank" prepare.log)" -eq 1
check "  nothing was written" test ! -e sample

echo "$passed passed, $failed failed"
if [[ $failed -ne 0 ]]; then exit 1; fi
