#!/usr/bin/env bash
# End-to-end tests of `triax study` on the tiny study of tests/data (the 400-grain sample, two
# tests to 2 % in two stages): its folder and files, a study killed (SIGKILL) at random moments and
# continued giving the uninterrupted study's results bit for bit, a rerun doing nothing more, and
# bad study files refused before any work.
# Run by ctest as: bash tests/cli/test_study.sh <triax binary> <tests/data> <scripts>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
scripts=$(realpath "$3")
set -- "$1" "$2"

source "$here/common.sh" "$@"
RUN_TIMEOUT=300
study="$data/study-tiny.toml"

run help.log study --help
check "study --help lists its options" bash -c "[[ $rc -eq 0 ]] && grep -qF -- '--parallel' help.log && grep -qF -- '--out' help.log"

# --- killed at random moments, continued: the same results ----------------------------------
TRIAX="$triax" STUDY_OPTIONS="--threads 2" timeout 600 "$scripts/study-kill-test" "$study" kill 3 6 >kill.log 2>&1 && rc=0 || rc=$?
expect_ok "a study killed three times and continued equals the uninterrupted one bit for bit" kill.log
cat kill.log

ref=kill/ref
order() { grep -E '^\[study\] (run|continuing run|starting run|preparing|prepared)' kill/ref.log | sed 's/:.*//' | tr '\n' ';'; }
check "the sample first, then both runs to 1 %, then both on to 2 %" test "$(order)" = \
  "[study] preparing sample tiny;[study] prepared sample tiny;[study] starting run tiny-tilt to axial strain 0.010000;[study] run tiny-tilt at axial strain 0.010000;[study] starting run tiny-locked to axial strain 0.010000;[study] run tiny-locked at axial strain 0.010000;[study] continuing run tiny-tilt to axial strain 0.020000;[study] run tiny-tilt at axial strain 0.020000;[study] continuing run tiny-locked to axial strain 0.020000;[study] run tiny-locked at axial strain 0.020000;"
for f in study.toml summary.csv bands.csv bands-max_shear.csv samples/tiny/grains.csv runs/tiny-tilt/series.csv runs/tiny-locked/series.csv \
  analysis/tiny-tilt/strain-1.0.csv analysis/tiny-locked/strain-2.0.csv correlation/strain-2.0/variants.csv \
  figures/fig4-stress-strain.png figures/fig2-tiny-tilt-strain-2.0.png; do
  check "the study folder has $f" test -s "$ref/$f"
done
check "summary.csv has a line per run" test "$(tail -n +2 "$ref/summary.csv" | grep -c .)" -eq 2
check "summary.csv's lines have as many cells as its header" \
  bash -c "awk -F, 'NR == 1 { n = NF } NR > 1 && NF != n { bad = 1 } END { exit bad }' '$ref/summary.csv'"
check "both runs reached 2 %" bash -c "awk -F, 'NR > 1 && (\$11 < 0.02 || \$11 > 0.0201) { bad = 1 } END { exit bad }' '$ref/summary.csv'"
check "the tilting run tilts, the locked one does not" \
  bash -c "awk -F, 'NR > 1 && \$1 == \"tiny-tilt\" && \$30 > 0 { t = 1 } NR > 1 && \$1 == \"tiny-locked\" && \$30 == 0 { l = 1 } END { exit !(t && l) }' '$ref/summary.csv'"
check "series.csv has the friction and dilatancy angles" \
  bash -c "head -1 '$ref/runs/tiny-tilt/series.csv' | grep -q 'sigma_area_Pa,friction_angle_deg,dilatancy_angle_deg,lateral_stress_Pa,lateral_friction_angle_deg,confining_pressure_Pa,p_Pa,q_Pa,steps_per_s'"
check "the locked run's last checkpoint is at 2 %" \
  bash -c "grep -q 'reached       axial strain 0.020' '$ref/runs/tiny-locked/report.txt'"

# --- two runs at once, one thread each: the same results ------------------------------------
run parallel.log study "$study" --out parallel --parallel 2 --threads 2 --no-figures
expect_ok "the tiny study with two runs at once" parallel.log
check "two runs at once give the same summary, series and analyses" bash -c "
  cmp -s '$ref/summary.csv' parallel/summary.csv &&
  cmp -s <(sed 's/,[^,]*$//' '$ref/runs/tiny-tilt/series.csv') <(sed 's/,[^,]*$//' parallel/runs/tiny-tilt/series.csv) &&
  cmp -s '$ref/analysis/tiny-locked/strain-2.0.csv' parallel/analysis/tiny-locked/strain-2.0.csv"

# --- a finished study run again does nothing more --------------------------------------------
before=$(stat -c %Y "$ref/runs/tiny-tilt/checkpoint.h5")
run again.log study "$study" --out "$ref" --no-figures
expect_ok "a finished study run again" again.log
check "nothing was run again" test "$(stat -c %Y "$ref/runs/tiny-tilt/checkpoint.h5")" = "$before"

# --- a study of other samples in the same folder is refused ----------------------------------
sed 's/tilt = true/tilt = false/' "$study" | sed "s|folder = \"sample-400\"|folder = \"$data/sample-400\"|" >other.toml
run other.log study other.toml --out "$ref" --no-figures
expect_error "another test under a run's name is refused" other.log nothing "is a run of another test" "tiny-tilt"

# --- bad study files, refused before any work --------------------------------------------------
bad() {  # NAME TEXT EXPECTED...
  local name=$1 text=$2
  shift 2
  printf '%s\n' "$text" >bad.toml
  run bad.log study bad.toml --out bad
  expect_error "$name" bad.log bad "$@"
}
bad "no sample" '[study]
to_strain = 0.02' "needs at least one sample"
bad "an unknown key" '[study]
to_straim = 0.02
[[sample]]
name = "s"
tests = ["A"]' "to_straim"
bad "an unknown test" '[[sample]]
name = "s"
grains = 300
tests = ["E"]' "names test 'E', which is not defined"
bad "a test named like the paper's" '[[sample]]
name = "s"
tests = ["A"]
[[test]]
name = "A"
velocity = 0.03' "A-D are the paper's"
bad "an analysis between snapshots" '[study]
analyse_at = [0.015]
analysis_interval = 0.01
[[sample]]
name = "s"
grains = 300
tests = ["A"]' "the analysis at"
bad "a key the tests do not have" '[[sample]]
name = "s"
grains = 300
tests = ["fast"]
[[test]]
name = "fast"
speed = 0.03' "speed"
bad "a sample name with a slash" '[[sample]]
name = "a/b"
tests = ["A"]' "must be letters, digits"

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
