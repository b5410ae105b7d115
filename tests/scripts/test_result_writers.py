"""The result writers' own arithmetic (scripts/write-critical-state, write-rolling, write-results):
the critical state line recovered from states placed on a known line, the friction angle of a
stress ratio against its closed form, the dilatancy angle of a volume path of known slope and the
band's dip by its type, and write-results keeping the sections other scripts wrote. Run by ctest
with the scripts' folder as its argument."""
import math
import os
import sys
import tempfile
from importlib.machinery import SourceFileLoader

sys.dont_write_bytecode = True
scripts = sys.argv[1]
critical = SourceFileLoader("write_critical_state", os.path.join(scripts, "write-critical-state")).load_module()
rolling = SourceFileLoader("write_rolling", os.path.join(scripts, "write-rolling")).load_module()
results = SourceFileLoader("write_results", os.path.join(scripts, "write-results")).load_module()
failures = 0


def check(what, ok):
    global failures
    print(("ok:     " if ok else "FAILED: ") + what)
    failures += 0 if ok else 1


# States on q = 1.2 p and e = 0.70 - 0.03 ln(p / 1 kPa), q/p spread by +-0.1 alternately.
states = []
for k, p in enumerate([500.0, 1000.0, 2000.0, 4000.0, 8000.0, 16000.0]):
    m = 1.2 + (0.1 if k % 2 else -0.1)
    states.append({"p": p, "q": m * p, "e": 0.70 - 0.03 * math.log(p / 1000.0)})
fit = critical.csl(states)
m_lsq = sum(s["p"] * s["q"] for s in states) / sum(s["p"] ** 2 for s in states)
check("M is the least-squares slope through the origin", abs(fit["M"] - m_lsq) < 1e-12)
check("  its spread the per-run q/p's standard deviation", abs(fit["M_sd"] - 0.1 * math.sqrt(6 / 5)) < 1e-12)
check("Gamma and lambda of e against ln p recovered", abs(fit["Gamma"] - 0.70) < 1e-12 and abs(fit["lambda"] - 0.03) < 1e-12)
check("  with no residual, no standard error", fit["Gamma_se"] < 1e-12 and fit["lambda_se"] < 1e-12)
# M = 6 sin(phi) / (3 - sin(phi)) in triaxial compression.
phi = math.radians(30.0)
check("the friction angle of q/p inverts M = 6 sin phi / (3 - sin phi)",
      abs(critical.friction_of(6 * math.sin(phi) / (3 - math.sin(phi))) - 30.0) < 1e-9)

# A path dilating at d(eps_v)/d(eps_1) = -0.5 (eps_v compaction positive): sin psi = 0.5 / 2.5.
strains = [0.12 + 0.001 * k for k in range(31)]
psi = rolling.dilatancy(strains, [0.01 - 0.5 * (e - 0.12) for e in strains])
check("the dilatancy angle of a path of known slope: sin psi = -s / (2 - s)", abs(psi - math.degrees(math.asin(0.2))) < 1e-9)
check("a compacting path has a negative dilatancy angle", rolling.dilatancy(strains, [0.3 * e for e in strains]) < 0)
check("the band's dip: the plane's for a plane, the generator's for a cone or an hourglass, none for a zone",
      rolling.band_dip({"band_type": "planar", "plane_dip_deg": "61", "band_generator_dip_deg": "5"}) == 61.0 and
      rolling.band_dip({"band_type": "hourglass", "plane_dip_deg": "61", "band_generator_dip_deg": "55"}) == 55.0 and
      math.isnan(rolling.band_dip({"band_type": "horizontal", "plane_dip_deg": "61"})))

with tempfile.TemporaryDirectory() as tmp:
    page = os.path.join(tmp, "results.md")
    with open(page, "w") as f:
        f.write("# Old page\n\ntext\n\n" + critical.BEGIN + "\nthe section\n" + critical.END + "\n\n" +
                rolling.BEGIN + "\nrolling\n" + rolling.END + "\n")
    kept = results.kept_sections(page)
    check("write-results keeps the critical-state and rolling sections, markers and all",
          kept.strip() == critical.BEGIN + "\nthe section\n" + critical.END + "\n\n" + rolling.BEGIN + "\nrolling\n" +
          rolling.END)
    check("  and nothing of a page without one", results.kept_sections(os.path.join(tmp, "none.md")) == "")
sys.exit(1 if failures else 0)
