#!/usr/bin/env bash
# triax on its own and under an MPI launcher (docs/architecture.md, "Ranks"): `sim` gives the same
# result bit for bit on 1, 2 and 3 ranks of 1 or 2 threads, while bodies and their contact
# histories move between ranks at every rebuild; one rank under mpiexec equals a process on its
# own; a test step with the membrane and test A's Simbody platen gives the same state on 1, 2
# and 3 ranks; `prepare` makes the same sample, `run` writes the same files, and a checkpoint
# resumes on another rank count as on one; a rank killed mid-run ends the job, leaving the last
# checkpoint whole; more ranks than the sample can be cut into, and the commands that run on one
# rank, are refused with one message.
# Run by ctest as: bash tests/cli/test_ranks.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
# Limits against a hang, not a slow host: oversubscribed ranks beside other work run several
# times slower than alone (each case takes seconds on an idle 2-core machine).
RUN_TIMEOUT=1200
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
# With rolling resistance: the rolling angles travel with the tangential histories.
{ cat compression.toml; printf '\n[contact]\nrolling_friction = 0.3\n'; } >compression-rolling.toml
rolling_args=(sim --particles grains.csv --config compression-rolling.toml --steps 1000)
run rolling-alone.log "${rolling_args[@]}" --out rolling-alone.csv --threads 1
expect_ok "sim with rolling resistance on its own" rolling-alone.log
check "  its forces differ from those without it" bash -c "! cmp -s alone.csv rolling-alone.csv"
for job in "2 1" "3 2"; do
  read -r ranks threads <<<"$job"
  run_ranks "$ranks" "rolling-r$ranks-t$threads.log" "${rolling_args[@]}" --out "rolling-r$ranks-t$threads.csv" --threads "$threads"
  expect_ok "  on $ranks ranks x $threads threads" "rolling-r$ranks-t$threads.log"
  check "  the same bodies, forces and contacts as one rank, bit for bit" cmp -s rolling-alone.csv "rolling-r$ranks-t$threads.csv"
done

# A test step with the membrane (its nodes move between ranks with the grains), then with test
# A's free-tilting Simbody platen (on rank 0, its pose sent to every rank): bench --sample ends
# each of its three runs with the state in full (contacts, kinetic energy, the platen's load).
# A short preparation (a shorter cylinder, looser ends: 28 500 steps where the defaults take
# 69 000), since every step of a job is a few collectives that oversubscribed ranks wait on.
cat >short-prep.toml <<'TOML'
[preparation]
height_factor = 2.2
kinetic_energy_per_grain = 1e-11
platen_speed = 1e-3
check_every = 500
TOML
run prepare-1600.log prepare --config short-prep.toml --grains 1600 --out sample-1600 --threads 2
expect_ok "prepare a 1600-grain sample" prepare-1600.log
# The preparation (compaction, FIRE, free windows) on ranks: the same sample, bit for bit.
for ranks in 2 3; do
  run_ranks "$ranks" "prepare-r$ranks.log" prepare --config short-prep.toml --grains 1600 --out "sample-1600-r$ranks" --threads 1
  expect_ok "prepare on $ranks ranks" "prepare-r$ranks.log"
  check "  the same grains and report as one rank (but its seconds)" bash -c "
    cmp -s sample-1600/grains.csv sample-1600-r$ranks/grains.csv &&
    cmp -s <(grep -v '^seconds' sample-1600/sample.toml) <(grep -v '^seconds' sample-1600-r$ranks/sample.toml)"
done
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

# Test A on the sample (the membrane, the tilting platen): a run on ranks writes what one rank
# writes, series, snapshots and checkpoint, bit for bit (but the steps/s column and the series
# length it sets); a checkpoint resumes on any rank count, continuing as one rank continues.
python=${TRIAX_PYTHON:-/usr/bin/python3}
cat >short-a.toml <<'TOML'
[test]
velocity = 0.02
tilt = true
tilt_inertia = 1e-7
settle_steps = 300
to_strain = 0.0012
snapshot_every = 0.0005
series_every = 100
checkpoint_every = 1000
TOML
run_args=(run --sample sample-1600 --config short-a.toml --quiet)
# same_run A B: the run folders hold the same results.
same_run() {
  cmp -s <(sed "s/,[^,]*$//" "$1/series.csv") <(sed "s/,[^,]*$//" "$2/series.csv") &&
    "$python" "$here/h5_same.py" "$1/checkpoint.h5" "$2/checkpoint.h5" @@series_bytes &&
    for k in 0 1 2 3; do "$python" "$here/h5_same.py" "$1/snapshots/snapshot-000$k.h5" "$2/snapshots/snapshot-000$k.h5" || return 1; done
}
run run-alone.log "${run_args[@]}" --out run-alone --threads 1
expect_ok "test A on its own" run-alone.log
for job in "2 1" "2 2" "3 1"; do
  read -r ranks threads <<<"$job"
  run_ranks "$ranks" "run-r$ranks-t$threads.log" "${run_args[@]}" --out "run-r$ranks-t$threads" --threads "$threads"
  expect_ok "test A on $ranks ranks x $threads threads" "run-r$ranks-t$threads.log"
  check "  the same series, snapshots and checkpoint as one rank" same_run run-alone "run-r$ranks-t$threads"
done
# Without --sample, run prepares one first: on ranks, the same sample and the same test.
cat short-a.toml short-prep.toml >short-a-prepared.toml
run_ranks 2 prepared-first.log run --grains 1600 --config short-a-prepared.toml --out prepared-first --threads 1 --quiet
expect_ok "run on 2 ranks with a sample prepared first" prepared-first.log
same_prepared_first() { cmp -s sample-1600/grains.csv prepared-first/sample/grains.csv && same_run run-alone prepared-first; }
check "  the same sample, series, snapshots and checkpoint as one rank's" same_prepared_first
run half-alone.log "${run_args[@]}" --to-strain 0.0006 --out half-alone --threads 1
run_ranks 2 half-r2.log "${run_args[@]}" --to-strain 0.0006 --out half-r2 --threads 1
check "test A to half its strain on 1 rank and on 2" bash -c "[[ -s half-alone/checkpoint.h5 && -s half-r2/checkpoint.h5 ]]"
cp -r half-alone half-alone-on-2
cp -r half-r2 half-r2-on-1
cp -r half-r2 half-r2-on-3
run resume-alone.log resume half-alone --to-strain 0.0012 --threads 1 --quiet
run_ranks 2 resume-1-on-2.log resume half-alone-on-2 --to-strain 0.0012 --threads 2 --quiet
run resume-2-on-1.log resume half-r2-on-1 --to-strain 0.0012 --threads 1 --quiet
run_ranks 3 resume-2-on-3.log resume half-r2-on-3 --to-strain 0.0012 --threads 1 --quiet
check "a checkpoint of 1 rank resumed on 2 continues as on 1, bit for bit" same_run half-alone half-alone-on-2
check "a checkpoint of 2 ranks resumed on 1 continues as on 1" same_run half-alone half-r2-on-1
check "a checkpoint of 2 ranks resumed on 3 continues as on 1" same_run half-alone half-r2-on-3

# same_on_two_ranks NAME WHAT: test A of NAME.toml on 1 rank and on 2 ends well, alike.
same_on_two_ranks() {
  local args=(run --sample sample-1600 --config "$1.toml" --quiet)
  run "$1-alone.log" "${args[@]}" --out "$1-alone" --threads 1
  expect_ok "$2 on its own" "$1-alone.log"
  run_ranks 2 "$1-r2.log" "${args[@]}" --out "$1-r2" --threads 1
  expect_ok "$2 on 2 ranks" "$1-r2.log"
  check "  the same series, snapshots and checkpoint as one rank" same_run "$1-alone" "$1-r2"
}
# Cyclic control on ranks: down to 0.06 %, up to 0.03 % and down again, once (1170 steps).
sed -e 's/^to_strain = .*/control = "cyclic"\nstrain_min = 0.0003\nstrain_max = 0.0006\ncycles = 1/' \
  -e 's/^snapshot_every = .*/snapshot_every = 0.0004/' short-a.toml >short-cyclic.toml
same_on_two_ranks short-cyclic "a cyclic test A"
# Stress control on ranks (the servo on rank 0, its speed in the pose every rank gets): a ramp
# to 1000 Pa at 1e5 Pa/s and a hold of 1 ms, too short for the servo, so both runs end with that
# error and their checkpoint.
sed -e 's/^to_strain = .*/control = "stress"\naxial_stress_Pa = 1000\nstress_rate_Pa_s = 1e5\nhold_time_s = 0.001\nto_strain = 0.05/' \
  short-a.toml >short-stress.toml
stress_args=(run --sample sample-1600 --config short-stress.toml --quiet)
run stress-alone.log "${stress_args[@]}" --out stress-alone --threads 1
check "a stress-controlled test A on its own ends: the hold was too short" grep -q "did not reach its target" stress-alone.log
run_ranks 2 stress-r2.log "${stress_args[@]}" --out stress-r2 --threads 1
check "  on 2 ranks the same end" grep -q "did not reach its target" stress-r2.log
check "  the same series, snapshots and checkpoint as one rank" same_run stress-alone stress-r2

# Constant volume on ranks (the pressure step at t0 run on rank 0 alone, the volume the job's,
# the membrane's pressure set alike on every rank): test A to its short strain, after 3000 steps
# of settling (after 300 the membrane is still closing in, 3.6e-3 of the volume, and the servo
# stops the run: it cannot undo that).
sed -e 's/^to_strain = .*/control = "constant-volume"\n&/' -e 's/^settle_steps = .*/settle_steps = 3000/' \
  short-a.toml >short-cv.toml
same_on_two_ranks short-cv "a constant-volume test A"
# Rolling resistance on ranks, the membrane's nodes and the platens among the contacts.
{ cat short-a.toml; printf '\n[contact]\nrolling_friction = 0.3\n'; } >short-rolling.toml
same_on_two_ranks short-rolling "test A with rolling resistance"

# kill_rank_1 WORD: kill -9 rank 1 of the job whose command line holds WORD, once it is found
# (victim: its pid, or empty).
kill_rank_1() {
  victim=""
  for _ in $(seq 300); do
    for environ in /proc/[0-9]*/environ; do  # the launcher's variables name the rank
      p=${environ#/proc/}
      p=${p%/environ}
      if tr '\0' '\n' <"/proc/$p/cmdline" 2>/dev/null | grep -qx "$1" &&
        tr '\0' '\n' <"$environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then victim=$p; fi
    done
    [[ -n $victim ]] && break
    sleep 0.1
  done
  sleep 1
  if [[ -n $victim ]]; then kill -9 "$victim" || victim=""; fi
}

# A rank that dies mid-run (kill -9) ends the job with the launcher's message: no rank is left
# waiting for it, and nothing is written.
rc=0
timeout 120 "${launcher[@]}" -n 2 "$triax" sim --particles grains.csv --config compression.toml --steps 10000000 \
  --out killed.csv --threads 1 --quiet >killed.log 2>&1 &
job=$!
kill_rank_1 killed.csv
wait "$job" || rc=$?
check "a rank of the job was found and killed" test -n "$victim"
check "  the job ends at once (not a hang, not a success)" bash -c "[[ $rc -ne 0 && $rc -ne 124 ]]"
check "  the launcher says which rank died" grep -q "rank 1 .*exited on signal 9" killed.log
check "  nothing was written" test ! -e killed.csv

# A rank that dies in a test leaves the last checkpoint whole: the run resumes from it.
sed 's/^to_strain = .*/to_strain = 0.05/; s/^checkpoint_every = .*/checkpoint_every = 200/' short-a.toml >long-a.toml
rc=0
timeout 120 "${launcher[@]}" -n 2 "$triax" run --sample sample-1600 --config long-a.toml --out killed-run --threads 1 \
  --quiet >killed-run.log 2>&1 &
job=$!
for _ in $(seq 600); do [[ -s killed-run/checkpoint.h5 ]] && break; sleep 0.1; done
kill_rank_1 killed-run
wait "$job" || rc=$?
check "a rank of a test was killed after its first checkpoint" bash -c "[[ -n '$victim' && $rc -ne 0 && $rc -ne 124 ]]"
resume_to=$("$python" -c "import h5py; print(h5py.File('killed-run/checkpoint.h5').attrs['axial_strain'] + 1e-4)" 2>/dev/null ||
  echo none)
run resume-killed.log resume killed-run --to-strain "$resume_to" --threads 1 --quiet
expect_ok "  its last checkpoint resumes (to 0.01 % further)" resume-killed.log

run_ranks 8 eight.log "${sim_args[@]}" --out eight.csv --threads 1
check "8 ranks for 7 blocks of bodies are refused" test "$rc" -ne 0
check "  the refusal says why, once" test "$(grep -c "cannot be cut among 8 ranks" eight.log)" -eq 1
check "  nothing was written" test ! -e eight.csv

# One rank more than the test has blocks of 512 bodies (grains and membrane nodes: the node count
# follows the prepared sample's height).
bodies=$("$triax" bench --sample sample-1600 --steps 1 --warm-up 0 --threads 1 |
  awk '/ bodies, / { for (k = 1; k < NF; ++k) if ($(k + 1) == "bodies,") n = $k > n ? $k : n } END { print n + 0 }')
too_many=$(( (bodies + 511) / 512 + 1 ))
before=$(md5sum <run-alone/checkpoint.h5)
run_ranks "$too_many" too-many.log "${run_args[@]}" --out run-alone --threads 1 --force
check "$too_many ranks for the test's $bodies bodies ($((too_many - 1)) blocks) are refused" test "$rc" -ne 0
check "  the refusal says why, once" test "$(grep -c "cannot be cut among $too_many ranks" too-many.log)" -eq 1
check "  the run folder it was to overwrite is kept" test "$(md5sum <run-alone/checkpoint.h5)" = "$before"

run_ranks 2 study.log study small.toml --out study
check "study on 2 ranks is refused" test "$rc" -ne 0
check "  the refusal says why, once" test "$(grep -c "runs on one rank" study.log)" -eq 1
check "  nothing was written" test ! -e study

echo "$passed passed, $failed failed"
if [[ $failed -ne 0 ]]; then exit 1; fi
