#!/usr/bin/python3
"""The figures of a triax study (called by `triax study`, after the summary and the correlations).

  figures/fig4-stress-strain.png       sigma/sigma0 against axial strain, every run; where a test was
                                       run on several samples prepared alike but for their seed,
                                       their mean and its spread (one sd);
                                       right: sigma over the sample's current mean cross-section
  figures/fig3-<strain>.png            the pooled correlation at each analysis strain
  figures/fig2-<run>-<strain>.png      the cross sections of each run at each analysis strain

Needs Debian's python3-matplotlib, python3-h5py and python3-numpy.
"""
import csv
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import triax_plot  # noqa: E402

HALF_WINDOW = 10  # lines each side of the running mean, as summary.csv


def running_mean(values):
    """The mean of the lines within HALF_WINDOW of each line (fewer at the ends), as summary.csv."""
    sums = np.concatenate(([0.0], np.cumsum(values)))
    index = np.arange(len(values))
    low, high = np.maximum(index - HALF_WINDOW, 0), np.minimum(index + HALF_WINDOW + 1, len(values))
    return (sums[high] - sums[low]) / (high - low)


def read_series(run):
    with open(os.path.join(run, "series.csv")) as f:
        rows = list(csv.DictReader(f))
    strain = np.array([float(r["axial_strain"]) for r in rows])
    ratio = np.array([float(r["sigma_over_sigma0"]) for r in rows])
    area = np.array([float(r["sigma_area_Pa"]) for r in rows]) if rows and "sigma_area_Pa" in rows[0] else None
    return strain, running_mean(ratio), None if area is None else running_mean(area / area[0])


def study_runs(study):
    """(run name, sample, test) of every run in summary.csv, in order."""
    with open(os.path.join(study, "summary.csv")) as f:
        return [(r["run"], r["sample"], r["test"]) for r in csv.DictReader(f)]


def preparation(study, sample):
    """What a sample was prepared as, but for its seed: samples alike but for the seed repeat."""
    with open(os.path.join(study, "samples", sample, "config.toml")) as f:
        return "".join(line for line in f if not line.startswith("seed ="))


def stress_strain(study, runs, out):
    fig, axes = plt.subplots(1, 2, figsize=(14, 6), sharey=True)
    by_test = {}  # runs of one test on samples alike but for their seed
    for name, sample, test in runs:
        strain, ratio, area = read_series(os.path.join(study, "runs", name))
        by_test.setdefault((test, preparation(study, sample)), []).append((strain, ratio, area, sample))
        for ax, y in zip(axes, (ratio, area)):
            if y is not None:
                ax.plot(100 * strain, y, lw=0.8, alpha=0.6, label=name)
    for (test, _), curves in by_test.items():
        if len(curves) < 2:
            continue
        top = min(c[0].max() for c in curves)
        grid = np.linspace(0.0, top, 400)
        for ax, k in zip(axes, (1, 2)):
            if any(c[k] is None for c in curves):
                continue
            ys = np.array([np.interp(grid, c[0], c[k]) for c in curves])
            mean, sd = ys.mean(axis=0), ys.std(axis=0, ddof=1)
            samples = ", ".join(c[3] for c in curves)
            ax.plot(100 * grid, mean, lw=2.0, label=f"{test}: mean of {samples}")
            ax.fill_between(100 * grid, mean - sd, mean + sd, alpha=0.2)
    axes[0].set_title(r"$\sigma/\sigma_0$, force over the initial cross-section")
    axes[1].set_title("force over the current mean cross-section V/H, over its value at t0")
    for ax in axes:
        ax.set_xlabel("axial strain [%]")
        ax.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel(r"$\sigma / \sigma_0$ (21-line mean)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig4-stress-strain.png"), dpi=110)
    plt.close(fig)


def main():
    study = sys.argv[1]
    out = os.path.join(study, "figures")
    os.makedirs(out, exist_ok=True)
    runs = study_runs(study)
    if runs:
        stress_strain(study, runs, out)
    with open(os.path.join(study, "study.toml"), "rb") as f:
        plan = tomllib.load(f).get("study", {})
    for strain in plan.get("analyse_at", []):
        label = f"strain-{100 * strain:.1f}"
        pooled = os.path.join(study, "correlation", label)
        if os.path.exists(os.path.join(pooled, "correlation.csv")):
            triax_plot.correlation(pooled, os.path.join(out, f"fig3-{label}.png"),
                                   f"Correlation with S, pooled at {100 * strain:g} % axial strain")
        for name, _, _ in runs:
            run = os.path.join(study, "runs", name)
            snapshot = nearest_snapshot(run, strain)
            if snapshot:
                bands = os.path.join(study, "analysis", name, f"{label}.bands.json")
                triax_plot.cross_sections(run, snapshot, "S", out, os.path.join(out, f"fig2-{name}-{label}.png"),
                                          triax_plot.band_azimuth(bands))
    return 0


def nearest_snapshot(run, strain):
    """The analysed snapshot at `strain` (within 1e-3), or None."""
    import h5py

    folder = os.path.join(run, "snapshots")
    if not os.path.isdir(folder):
        return None
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        with h5py.File(path, "r") as h5:
            if abs(h5.attrs["axial_strain"] - strain) < 1e-3 and "analysis/S" in h5:
                return path
    return None


if __name__ == "__main__":
    sys.exit(main())
