#!/usr/bin/env bash
# End-to-end tests of the command line: `triax sim` on a tiny system, and its handling of
# bad input. Run by ctest as: bash tests/cli/test_sim.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"

header_in='id,x,y,z,r,vx,vy,vz,wx,wy,wz'
header_out='id,x,y,z,r,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz,contacts'

# --- help ---------------------------------------------------------------------------------
run help.log --help
expect_ok "triax --help exits 0" help.log
check "triax --help prints usage" grep -q 'Usage' help.log
check "triax --help lists sim and bench" bash -c "grep -qw sim help.log && grep -qw bench help.log"
run sim-help.log sim --help
expect_ok "triax sim --help exits 0" sim-help.log
check "triax sim --help prints usage" grep -q 'Usage' sim-help.log
check "triax sim --help lists its options" bash -c "grep -qF -- '--particles' sim-help.log && grep -qF -- '--force' sim-help.log"
run bench-help.log bench --help
expect_ok "triax bench --help exits 0" bench-help.log
check "triax bench --help prints usage" grep -q 'Usage' bench-help.log
# The contact loop alone (a timing tool): every kernel runs and agrees with the scalar one (the
# timings are not checked).
run loop.log bench --packing "$data/packing-27000.txt" --contact-loop --steps 2
expect_ok "triax bench --contact-loop runs" loop.log
check "triax bench --contact-loop times the scalar loop" grep -q '^  scalar  best' loop.log
check "it times every kernel this CPU runs" \
  bash -c "[ \$(grep -c ' best ' loop.log) -eq \$(\"$triax\" --version | sed -n 's/.*runs: *\(.*\))/\1/p' | wc -w) ]"
check "every kernel's forces agree with the scalar one's to 1e-12" \
  awk '/differ from scalar/ { found = 1; if ($(NF-3) + 0 > 1e-12) bad = 1 } END { exit (!found || bad) }' loop.log
# The kernel: named on the command line or by TRIAX_KERNEL, refused where unknown or not run here.
run version.log --version
check "triax --version names the kernel a run takes and those this CPU runs" \
  bash -c "grep -q '^kernel: [a-z0-9]* (this CPU runs: .*scalar)' version.log"
run kernel-bad.log bench --packing "$data/packing-27000.txt" --steps 1 --threads 1 --kernel mmx
expect_error "an unknown --kernel is refused, naming the valid ones" kernel-bad.log none "unknown kernel 'mmx' (valid: auto, scalar"
TRIAX_KERNEL=mmx run kernel-env.log bench --packing "$data/packing-27000.txt" --steps 1 --threads 1
expect_error "an unknown TRIAX_KERNEL is refused" kernel-env.log none "TRIAX_KERNEL: unknown kernel 'mmx'"
run kernel-scalar.log bench --packing "$data/packing-27000.txt" --steps 2 --threads 1 --kernel scalar
expect_ok "triax bench --kernel scalar runs" kernel-scalar.log
check "it reports the kernel it ran" grep -q 'scalar loops' kernel-scalar.log
for k in avx512 neon; do
  if ! grep -q " $k" version.log; then
    run "kernel-$k.log" bench --packing "$data/packing-27000.txt" --steps 1 --threads 1 --kernel "$k"
    expect_error "--kernel $k, which this CPU does not run, is refused" "kernel-$k.log" none "the kernel '$k' is not built in or not supported by this CPU"
  fi
done
run loop-bad.log bench --contact-loop
expect_error "triax bench --contact-loop without a packing is refused" loop-bad.log none '--contact-loop needs --packing'
run sample-bench.log bench --sample "$data/sample-400" --steps 20 --warm-up 10 --threads 1
expect_ok "triax bench --sample runs" sample-bench.log
check "it reports the time per body-step and the peak memory" \
  bash -c "grep -q 'ns a body-step' sample-bench.log && grep -q 'peak resident memory' sample-bench.log"
run warm-bad.log bench --packing "$data/packing-27000.txt" --warm-up 10
expect_error "--warm-up without --sample is refused" warm-bad.log none '--warm-up goes with --sample'
run loop-threads.log bench --packing "$data/packing-27000.txt" --contact-loop --threads 2
expect_error "triax bench --contact-loop refuses --threads" loop-threads.log none 'takes no --threads or --kernel'
run none.log
if [[ $rc -ne 0 && $rc -lt 128 ]]; then pass "triax without a command fails"; else fail "triax without a command: exit status $rc" none.log; fi

# --- two spheres, head on -------------------------------------------------------------------
# r = 0.45 mm, 7500 kg/m^3 (the default), 0.1 mm apart, approaching at 0.1 m/s each: they
# touch after 0.5 ms, bounce (Hertz contact, ~0.1 ms) and are flying apart at 2 ms.
cat >pair.csv <<EOF
$header_in
1,-0.0005,0,0,0.00045,0.1,0,0,0,0,0
2,0.0005,0,0,0.00045,-0.1,0,0,0,0,0
EOF
run pair.log sim --particles pair.csv --out pair-out.csv --steps 2000 --threads 1
expect_ok "sim of two spheres runs" pair.log
if [[ -f pair-out.csv ]]; then pass "sim writes the output file"; else fail "sim writes the output file" pair.log; fi
check "output header is $header_out" test "$(head -n 1 pair-out.csv)" = "$header_out"
check "output has 2 rows" test "$(tail -n +2 pair-out.csv | grep -c .)" -eq 2
check "output rows have 18 fields" awk -F, '{ if (NF != 18) exit 1 }' pair-out.csv
# Sphere 1 came from -x moving +x, sphere 2 the mirror image: after the bounce both move
# outwards, slower than before (damping) but not much (gamma_n = 1 is light).
check "spheres rebounded (velocities reversed)" awk -F, '
  NR == 2 { ok1 = ($1 == 1 && $6 < 0); v1 = -$6; x1 = $2 }
  NR == 3 { ok2 = ($1 == 2 && $6 > 0); v2 = $6; x2 = $2 }
  END { exit !(ok1 && ok2) }' pair-out.csv
check "rebound speeds are physical and symmetric" awk -F, '
  NR == 2 { v1 = -$6; x1 = $2; rest1 = $7 * $7 + $8 * $8 + $9 * $9 + $10 * $10 + $11 * $11 }
  NR == 3 { v2 = $6; x2 = $2; rest2 = $7 * $7 + $8 * $8 + $9 * $9 + $10 * $10 + $11 * $11 }
  END { d = v1 - v2; if (d < 0) d = -d
        exit !(v1 > 0.05 && v1 < 0.1 && d < 1e-12 && x1 < -0.0005 && x2 > 0.0005 && rest1 == 0 && rest2 == 0) }' \
  pair-out.csv
check "spheres are apart at the end (no contacts, no force)" awk -F, '
  NR > 1 { if ($18 != 0 || $12 != 0) exit 1 }' pair-out.csv

# --- no overwrite without --force ---------------------------------------------------------
# The refusal must come before the run: with a billion steps, a run that only notices at the
# end would time out.
before=$(md5sum <pair-out.csv)
RUN_TIMEOUT=30 run again.log sim --particles pair.csv --out pair-out.csv --steps 1000000000 --threads 1
if [[ $rc -ne 0 && $rc -ne 124 && $rc -lt 128 ]] && grep -qF -- '--force' again.log; then
  pass "existing output is refused up front without --force"
else
  fail "existing output is refused up front without --force (exit status $rc)" again.log
fi
check "refused run leaves the old file unchanged" test "$(md5sum <pair-out.csv)" = "$before"
run force.log sim --particles pair.csv --out pair-out.csv --steps 10 --threads 1 --force
expect_ok "--force overwrites" force.log
check "--force replaced the file" test "$(md5sum <pair-out.csv)" != "$before"
check "no temporary files left behind" bash -c "! compgen -G '*.tmp.*' >/dev/null"

# --- bad inputs -----------------------------------------------------------------------------
run missing.log sim --particles no-such-file.csv --out missing-out.csv --steps 10 --threads 1
expect_error "missing particle file" missing.log missing-out.csv "no-such-file.csv"

printf '%s\n%s\n%s\n' "$header_in" '1,0,0,0,0.00045,0,0,0,0,0,0' '2,0.001,0,0,-0.00045,0,0,0,0,0,0' >neg-r.csv
run neg-r.log sim --particles neg-r.csv --out neg-r-out.csv --steps 10 --threads 1
expect_error "negative radius" neg-r.log neg-r-out.csv "neg-r.csv:3:" "radius"

printf '%s\n%s\n' "$header_in" '1,0,nan,0,0.00045,0,0,0,0,0,0' >nan.csv
run nan.log sim --particles nan.csv --out nan-out.csv --steps 10 --threads 1
expect_error "NaN field" nan.log nan-out.csv "nan.csv:2:" "'y'"

printf '%s\n%s\n%s\n%s\n' "$header_in" '1,0,0,0,0.00045,0,0,0,0,0,0' '2,0.001,0,0,0.00045,0,0,0,0,0,0' \
  '1,0.002,0,0,0.00045,0,0,0,0,0,0' >dup.csv
run dup.log sim --particles dup.csv --out dup-out.csv --steps 10 --threads 1
expect_error "duplicate id" dup.log dup-out.csv "dup.csv:4:" "duplicate id 1"

printf '[contact]\nkn = 1e6\nstiffness = 2\n' >unknown-key.toml
run unknown-key.log sim --particles pair.csv --config unknown-key.toml --out unknown-key-out.csv --threads 1
expect_error "config with an unknown key" unknown-key.log unknown-key-out.csv "unknown-key.toml" "contact.stiffness"

printf '[time]\ndt = "small"\n' >string.toml
run string.log sim --particles pair.csv --config string.toml --out string-out.csv --threads 1
expect_error "config with a string for a number" string.log string-out.csv "string.toml" "time.dt"

run missing-config.log sim --particles pair.csv --config no-such.toml --out missing-config-out.csv --threads 1
expect_error "missing config file" missing-config.log missing-config-out.csv "no-such.toml"

run neg-steps.log sim --particles pair.csv --out neg-steps-out.csv --steps -5 --threads 1
expect_error "negative --steps" neg-steps.log neg-steps-out.csv "--steps"

# --- the config's step count ----------------------------------------------------------------
# 10 steps of 1 us at 0.1 m/s move sphere 1 from -0.5 mm to -0.499 mm (they do not touch yet);
# the default 1000 steps would take it to -0.4 mm.
printf '# ten steps\n[time]\nsteps = 10\n' >ten.toml
run ten.log sim --particles pair.csv --config ten.toml --out ten-out.csv --threads 1
expect_ok "sim with --config runs" ten.log
if [[ -f ten-out.csv ]]; then pass "sim with --config writes output"; else fail "sim with --config writes output" ten.log; fi
check "[time] steps = 10 is honoured" awk -F, '
  NR == 2 { d = $2 + 0.000499; if (d < 0) d = -d; ok = ($1 == 1 && d < 1e-12) }
  END { exit !ok }' ten-out.csv
run twenty.log sim --particles pair.csv --config ten.toml --steps 20 --out twenty-out.csv --threads 1
expect_ok "sim with --config and --steps runs" twenty.log
check "--steps overrides [time] steps" awk -F, '
  NR == 2 { d = $2 + 0.000498; if (d < 0) d = -d; ok = ($1 == 1 && d < 1e-12) }
  END { exit !ok }' twenty-out.csv

echo "$passed passed, $failed failed"
if [[ $failed -ne 0 ]]; then exit 1; fi
