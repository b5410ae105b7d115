#!/usr/bin/env bash
# End-to-end tests of `triax analyze`, `triax correlate` and `triax plot` on a short run of the
# small sample: the CSV, the fields added to the snapshot and its XDMF, the fit, the figures as
# valid PNG files of the expected size, and bad input.
# Run by ctest as: bash tests/cli/test_analysis.sh <triax binary> <tests/data>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

source "$here/common.sh" "$@"
RUN_TIMEOUT=300
python=${TRIAX_PYTHON:-/usr/bin/python3}
printf '[test]\nsettle_steps = 500\nseries_every = 100\nsnapshot_every = 0.001\n' >short.toml
run run.log run --test C --config short.toml --sample "$data/sample-400" --to-strain 0.3% --threads 2 --out run
expect_ok "a short test C with snapshots every 0.1 %" run.log

# --- analyze ---------------------------------------------------------------------------------
run analyze.log analyze --reference run@0.1% --current run@0.3% --out a.csv
expect_ok "analyze between 0.1 % and 0.3 %" analyze.log
check "the CSV has its header and one row per grain" \
  bash -c "head -1 a.csv | grep -qx 'id,S,void_ratio,Z,R,boundary,interior,void_ratio_reference,Z_all,Z_recount,max_shear,rotation' && test \$(tail -n +2 a.csv | grep -c .) -eq 400"
check "each interior grain's maximum shear lies between 3/4 of S and S" \
  bash -c "awk -F, 'NR > 1 && \$6 == 0 && (\$11 > \$2 * (1 + 1e-7) || \$11 < 0.75 * \$2 * (1 - 1e-7)) { bad = 1 } END { exit bad }' a.csv"
check "interior grains have S > 0, boundary grains S = 0" \
  bash -c "awk -F, 'NR > 1 && \$6 == 0 && \$2 <= 0 { bad = 1 } NR > 1 && \$6 == 1 && \$2 != 0 { bad = 1 } END { exit bad }' a.csv"
check "interior grains are off the hull and have both void ratios" \
  bash -c "awk -F, 'NR > 1 && \$7 == 1 && (\$6 != 0 || \$3 == \"nan\" || \$8 == \"nan\") { bad = 1 } END { exit bad }' a.csv"
check "Z is the engine's count of grain contacts, equal to the recount of overlaps" \
  bash -c "awk -F, 'NR > 1 && \$4 != \$10 { bad = 1 } END { exit bad }' a.csv"
check "Z_all (grains, membrane, platens) is at least Z" bash -c "awk -F, 'NR > 1 && \$9 < \$4 { bad = 1 } END { exit bad }' a.csv"
check "each grain's rotation is the angle between its two stored orientations, 2 acos |q1 . q2|" \
  bash -c "'$python' -c \"import csv, h5py, math, sys
a, b = (h5py.File('run/snapshots/snapshot-000%d.h5' % k)['grains/orientation'][:] for k in (1, 3))
rows = list(csv.DictReader(open('a.csv')))
angles = [2 * math.acos(min(1.0, abs(sum(p * q for p, q in zip(a[k], b[k]))))) for k in range(len(rows))]
sys.exit(not (max(angles) > 1e-4 and all(abs(float(r['rotation']) - t) < 1e-6 for r, t in zip(rows, angles))))\""
check "the snapshot holds the analysis and the XDMF shows it" \
  bash -c "'$python' -c \"import h5py, sys; f = h5py.File('run/snapshots/snapshot-0003.h5'); sys.exit(not all(len(f['analysis/' + k]) == 400 for k in ('S', 'void_ratio', 'Z', 'R', 'boundary')))\" && grep -qF 'snapshot-0003.h5:/analysis/S' run/snapshots.xdmf"
run again.log analyze --reference run@0.1% --current run@0.3% --out a.csv
expect_error "an existing output is kept" again.log nothing "--force"
run again.log analyze --reference run@0.1% --current run@0.3% --out a.csv --force
expect_ok "analyzing again with --force (the snapshot's fields are replaced)" again.log

# --- correlate and plot ----------------------------------------------------------------------
run correlate.log correlate a.csv --min-count 5 --out corr
expect_ok "correlate" correlate.log
check "fit.txt gives alpha and xi0 of each quantity" \
  bash -c "for q in void_ratio Z R; do grep -E \"^ +\$q .*alpha = .*xi0 = \" corr/fit.txt >/dev/null || exit 1; done"
run weighted.log correlate a.csv --min-count 5 --fit weighted --void-ratio reference --population per-quantity --z recount --bootstrap 20 --out corr2
expect_ok "correlate by the former method, with bootstrap intervals" weighted.log
check "the intervals are in fit.txt" grep -q "alpha 95 % \\[" corr2/fit.txt
check "the former method reads more grains (per quantity)" \
  bash -c "test \$(awk 'NR == 2 {print \$1}' corr2/fit.txt) -gt \$(awk 'NR == 2 {print \$1}' corr/fit.txt)"
run badfit.log correlate a.csv --fit sideways --out corr3
expect_error "an unknown fit is refused" badfit.log corr3/fit.txt "--fit must be one of unweighted, weighted"

# --- bands -----------------------------------------------------------------------------------
run bands.log bands --reference run@0.1% --current run@0.3% --out bands.json
expect_ok "bands" bands.log
check "bands prints one line naming the geometry" bash -c "test \$(grep -c . bands.log) -eq 1 && grep -qE '^(planar band|conical band|horizontal zone|hourglass|unresolved|diffuse)' bands.log"
check "the JSON has the type and both fits" \
  bash -c "'$python' -c \"import json, sys; j = json.load(open('bands.json')); sys.exit(not (j['type'] in ('planar', 'conical', 'horizontal', 'hourglass', 'unresolved', 'diffuse') and 'dip_deg' in j['plane'] and 'apex_deg' in j['cone'] and len(j['cone']['axis_xy_m']) == 2 and 'z_m' in j['horizontal'] and 'upper_dip_deg' in j['hourglass'] and 'margin' in j and 'generator_dip_deg' in j and set(j['scores']) == {'planar', 'conical', 'horizontal', 'hourglass'}))\""
run bands2.log bands --reference run@0.1% --current run@0.3% --out bands.json
expect_error "an existing JSON is kept" bands2.log nothing "--force"

run plot.log plot run --out figures
expect_ok "plot" plot.log
png_size() { "$python" -c "import struct, sys; d = open(sys.argv[1], 'rb').read(24); assert d[:8] == b'\x89PNG\r\n\x1a\n'; print(*struct.unpack('>II', d[16:24]))" "$1"; }
check "stress_strain.png is a 960 x 720 PNG" test "$(png_size figures/stress_strain.png)" = "960 720"
check "correlation.png is an 840 x 720 PNG" test "$(png_size figures/correlation.png)" = "840 720"
check "stress_path.png is an 1100 x 500 PNG" test "$(png_size figures/stress_path.png)" = "1100 500"
check "plot writes the band whose plane the vertical slice follows" \
  bash -c "'$python' -c \"import json, sys; j = json.load(open('figures/run-bands.json')); sys.exit(not 'azimuth_deg' in j['plane'])\""
check "cross_sections_run.png is an 1100 x 1000 PNG" test "$(png_size figures/cross_sections_run.png)" = "1100 1000"

# --- bad input -------------------------------------------------------------------------------
run nostrain.log analyze --reference run@7% --current run@0.3% --out b.csv
expect_error "no snapshot at that strain" nostrain.log b.csv "no snapshot at axial strain" "it has"
run missing.log analyze --reference nowhere.csv --current run@0.3% --out c.csv
expect_error "missing file" missing.log c.csv "nowhere.csv"
run norun.log plot nowhere --out d
expect_error "plot of a folder that is no run" norun.log d "not a run folder"
run quantity.log plot run --quantity Q --out e
expect_error "unknown quantity" quantity.log e "--quantity"

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
