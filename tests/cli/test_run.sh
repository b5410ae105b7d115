#!/usr/bin/env bash
# End-to-end tests of `triax run` and `triax resume` on the small sample of tests/data: a short
# test, Ctrl-C and resume, and bad input refused before any work.
# Run by ctest as: bash tests/cli/test_run.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
RUN_TIMEOUT=300
sample="$data/sample-400"
printf '[test]\nsettle_steps = 500\nseries_every = 200\ncheckpoint_every = 5000\nsnapshot_every = 0.01\n' >short.toml

run help.log run --help
check "run --help lists its options" bash -c "[[ $rc -eq 0 ]] && grep -qF -- '--test' help.log && grep -qF -- '--to-strain' help.log"
run help-resume.log resume --help
check "resume --help" test $rc -eq 0

# --- a short test B ---------------------------------------------------------------------------
run b.log run --test B --config short.toml --sample "$sample" --to-strain 0.2% --threads 2 --out b
expect_ok "test B to 0.2 % strain" b.log
for f in run.toml series.csv snapshots.xdmf checkpoint.h5 report.txt sample/grains.csv snapshots/snapshot-0000.h5; do
  check "run folder has $f" test -s "b/$f"
done
check "test B: 10 mm/s, tilt off" bash -c "grep -qx 'velocity = 0.01' b/run.toml && grep -qx 'tilt = false' b/run.toml"
check "the config's [test] is the run's, the sample's other tables kept" \
  bash -c "grep -qx 'series_every = 200' b/run.toml && grep -qx 'count = 400' b/run.toml"
check "the report says where the results are" grep -qF "results in b" b.log
check "the last line of series.csv reached 0.2 %" \
  bash -c "tail -1 b/series.csv | awk -F, '{exit !(\$3 >= 0.002 && \$3 < 0.00201)}'"

# --- Ctrl-C writes a checkpoint; resume finishes the run ------------------------------------
"$triax" run --test A --sample "$sample" --to-strain 3% --threads 2 --out a >a.log 2>&1 &
pid=$!
sleep 1
kill -INT "$pid"
rc=0
wait "$pid" || rc=$?
check "Ctrl-C stops with exit status 130" test "$rc" -eq 130
check "the stop says how to resume" grep -qF "triax resume a" a.log
check "stopped run has its checkpoint and no report" bash -c "test -s a/checkpoint.h5 && ! test -e a/report.txt"
run resume.log resume a --threads 2
expect_ok "resume finishes the run" resume.log
check "resumed run has its report, at 3 %" bash -c "grep -q 'axial strain 0.03' a/report.txt"
check "no partial file in the run folder" bash -c "! find a -name '*.partial*' | grep -q ."

# --- bad input, refused before any work -----------------------------------------------------
run exists.log run --test A --sample "$sample" --out b
expect_error "existing run folder" exists.log nothing "--force"
run missing.log run --test A --sample no-such-sample --out m1
expect_error "missing sample" missing.log m1 "no-such-sample"
printf '[test]\nspeed = 1\n' >unknown.toml
run unknown.log run --config unknown.toml --sample "$sample" --out m2
expect_error "unknown config key" unknown.log m2 "unknown.toml" "test.speed"
run velocity.log run --velocity -0.01 --sample "$sample" --out m3
expect_error "negative velocity" velocity.log m3 "--velocity"
run letter.log run --test E --sample "$sample" --out m4
expect_error "unknown test letter" letter.log m4 "--test must be A, B, C or D"
run strain.log run --test A --sample "$sample" --to-strain 150% --out m5
expect_error "strain above 100 %" strain.log m5 "--to-strain"
run far.log run --test A --sample "$sample" --to-strain 90% --out m6
expect_error "strain the sample cannot reach" far.log m6 "cannot be reached"
printf '[membrane]\npressure = 400\n' >other.toml
run other.log run --config other.toml --sample "$sample" --out m7
expect_error "config that contradicts the sample" other.log m7 "differs from the sample" "outside [test], [contact] and [time]"
printf '[contact]\nmu = 0.1\ntangential_damping = "explicit"\n[time]\ndt = 5e-7\n[test]\nsettle_steps = 200\n' >law.toml
run law.log run --config law.toml --sample "$sample" --to-strain 0.05% --out m8
expect_ok "a run may take another contact law and time step than its sample" law.log
check "run.toml has the run's law and step, the sample's the sample's" \
  bash -c "grep -qx 'mu = 0.10000000000000001' m8/run.toml && grep -qx 'dt = 4.9999999999999998e-07' m8/run.toml && grep -qx 'mu = 0.5' m8/sample/config.toml && grep -qx 'dt = 9.9999999999999995e-07' m8/sample/config.toml"
run nocycles.log run --test A --sample "$sample" --control cyclic --out m9
expect_error "a cyclic test without its turning points" nocycles.log m9 "needs [test] strain_min, strain_max and cycles"
printf '[test]\ncontrol = "cyclic"\nstrain_max = 0.001\n' >cyclic.toml
run cyclic.log run --config cyclic.toml --sample "$sample" --out m10
expect_error "a cyclic config without its cycles" cyclic.log m10 "test.cycles" "is needed for control = \"cyclic\""
printf '[test]\nstrain_max = 0.001\n' >strainmax.toml
run strainmax.log run --config strainmax.toml --sample "$sample" --out m11
expect_error "a turning point under strain control" strainmax.log m11 "strain_max" "is for control = \"cyclic\""
run noresume.log resume no-such-run
expect_error "resume of a folder that is no run" noresume.log nothing "not a run folder"

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
