#!/usr/bin/env bash
# End-to-end tests of `triax prepare`: a tiny sample, its folder, and bad input.
# Run by ctest as: bash tests/cli/test_prepare.sh <triax binary> <scenarios/configs>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
RUN_TIMEOUT=300

run help.log prepare --help
check "prepare --help lists its options" bash -c "[[ $rc -eq 0 ]] && grep -qF -- '--grains' help.log && grep -qF -- '--seed' help.log"

# --- a tiny sample ---------------------------------------------------------------------------
run tiny.log prepare --grains 300 --seed 4 --threads 2 --out tiny
check "prepare of 300 grains succeeds" test $rc -eq 0
for f in config.toml sample.toml grains.csv report.txt; do
  check "sample folder has $f" test -s "tiny/$f"
done
check "grains.csv has 300 grains" test "$(tail -n +2 tiny/grains.csv | grep -c .)" -eq 300
check "the report gives height, solid fraction and coordination" \
  bash -c "grep -q 'height' tiny.log && grep -q 'solid fraction' tiny.log && grep -q 'coordination' tiny.log"
check "config.toml records the seed and the count" \
  bash -c "grep -qx 'seed = 4' tiny/config.toml && grep -qx 'count = 300' tiny/config.toml"
check "no partial folder left" bash -c "! compgen -G '*.partial.*' >/dev/null"

# The same seed gives the same sample, on one thread as on two.
run again.log prepare --grains 300 --seed 4 --threads 1 --out again
check "same seed, other thread count: identical grains" cmp -s tiny/grains.csv again/grains.csv

# --- no overwrite without --force, refused before any work ----------------------------------
before=$(md5sum <tiny/grains.csv)
RUN_TIMEOUT=20 run exists.log prepare --out tiny
if [[ $rc -ne 0 && $rc -ne 124 ]] && grep -qF -- '--force' exists.log; then pass "existing folder refused up front"; else fail "existing folder refused up front ($rc)" exists.log; fi
check "refused run leaves the folder unchanged" test "$(md5sum <tiny/grains.csv)" = "$before"
run force.log prepare --grains 300 --seed 5 --threads 2 --out tiny --force
check "--force replaces the sample" bash -c "[[ $rc -eq 0 ]] && [[ \"\$(md5sum <tiny/grains.csv)\" != '$before' ]]"

# --- bad input ------------------------------------------------------------------------------
printf '[preparation]\nvelocity = 1\n' >unknown.toml
run unknown.log prepare --config unknown.toml --out unknown-out
expect_error "unknown config key" unknown.log unknown-out "unknown.toml" "preparation.velocity"
printf '[membrane]\npressure = -5\n' >negative.toml
run negative.log prepare --config negative.toml --out negative-out
expect_error "negative pressure" negative.log negative-out "pressure"
run missing.log prepare --config no-such.toml --out missing-out
expect_error "missing config file" missing.log missing-out "no-such.toml"
run zero.log prepare --grains 0 --out zero-out
expect_error "zero --grains" zero.log zero-out "--grains"
printf '[particles]\ncount = 2000\n[sample]\ndiameter = 3e-3\n' >full.toml
run full.log prepare --config full.toml --out full-out
expect_error "grains that cannot fit" full.log full-out "too full"

# The small preset is the scaled paper config.
check "the small preset reads" bash -c "grep -q 'count = 3000' '$data/small.toml'"

# --- tile: a sample too small for a prism is refused, nothing written ----------------------
run tile.log tile --sample tiny --scale 2 --out tiled
expect_error "tile refuses a sample too small to tile" tile.log tiled "too small to tile"
run tile-scale.log tile --sample tiny --scale 0.5 --out tiled
expect_error "tile refuses a scale below 1" tile-scale.log tiled "at least 1"

echo "$passed passed, $failed failed"
if [[ $failed -ne 0 ]]; then exit 1; fi
