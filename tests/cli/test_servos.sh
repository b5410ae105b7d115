#!/usr/bin/env bash
# The servos' tracking goals on the small preset (3000 grains, prepared here): constant volume
# holds |eps_v| within 1e-4 (test B, 10 mm/s, to 3 %), stress control comes to 1000 Pa and holds
# it within 1 % without overshoot past 2 % (docs/model.md, "The tests").
# Run by ctest as: bash tests/cli/test_servos.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
RUN_TIMEOUT=600
python=${TRIAX_PYTHON:-/usr/bin/python3}
run prepare.log prepare --grains 3000 --out small --threads 2 --quiet
expect_ok "the small preset's sample (3000 grains)" prepare.log

# column_extremes FILE COLUMN FROM_TIME: the least and the largest value of COLUMN at or after FROM_TIME [s].
column_extremes() {
  "$python" - "$@" <<'PY'
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if float(r["time_s"]) >= float(sys.argv[3])]
values = [float(r[sys.argv[2]]) for r in rows]
print(min(values), max(values))
PY
}
within() { awk -v a="$1" -v b="$2" -v lo="$3" -v hi="$4" 'BEGIN { exit !(a >= lo && b <= hi) }'; }

printf '[test]\ncontrol = "constant-volume"\nseries_every = 100\n' >cv.toml
run cv.log run --sample small --config cv.toml --test B --to-strain 3% --threads 2 --quiet --out cv
expect_ok "a constant-volume test B to 3 %" cv.log
read -r low high < <(column_extremes cv/series.csv volumetric_strain 0)
echo "    eps_v from $low to $high"
check "  its volumetric strain within 1e-4 all along" within "$low" "$high" -1e-4 1e-4
read -r low high < <(column_extremes cv/series.csv confining_pressure_Pa 0)
check "  its confining pressure moved (the sample would dilate: it rose)" awk -v h="$high" 'BEGIN { exit !(h > 600) }'

printf '[test]\ncontrol = "stress"\naxial_stress_Pa = 1000\nstress_rate_Pa_s = 2e4\nhold_time_s = 0.12\nto_strain = 0.05\nseries_every = 100\n' >stress.toml
run stress.log run --sample small --config stress.toml --test B --threads 2 --quiet --out stress
expect_ok "a stress-controlled test B to 1000 Pa" stress.log
reached=$("$python" - <<'PY'
import csv
rows = list(csv.DictReader(open("stress/series.csv")))
print(next(float(r["time_s"]) for r in rows if abs(float(r["sigma_Pa"]) / 1000 - 1) <= 0.005))
PY
)
read -r low high < <(column_extremes stress/series.csv sigma_Pa "$reached")
echo "    within 0.5 % at t = $reached s; then sigma from $low to $high Pa"
check "  held within 1 % once reached" within "$low" "$high" 990 1010
read -r low high < <(column_extremes stress/series.csv sigma_Pa 0)
check "  never past 2 % of the target" awk -v h="$high" 'BEGIN { exit !(h <= 1020) }'

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
