#!/usr/bin/python3
"""The paper's figures from triax runs (called by `triax plot`, which first writes the analysis).

  stress_strain.png          sigma/sigma0 against axial strain for every run, inset for low strains
  stress_path.png            the stress paths: q against p, and the void ratio e against ln p
  cross_sections_<run>.png   a vertical slice through the axis along the band plane's dip
                             direction, with the velocity field, and horizontal slices at five
                             heights, grains as discs coloured by a per-grain quantity (S by
                             default)
  correlation.png            F(ln(X/X_av)) against ln(S/S_av) for the void ratio, Z and R

Needs Debian's python3-matplotlib, python3-h5py and python3-numpy.
"""
import argparse
import csv
import json
import os
import sys
import tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def read_series(run):
    with open(os.path.join(run, "series.csv")) as f:
        rows = list(csv.DictReader(f))
    strain = np.array([float(r["axial_strain"]) for r in rows])
    ratio = np.array([float(r["sigma_over_sigma0"]) for r in rows])
    return strain, ratio


def void_ratio(run, volumetric_strain):
    """e from the prepared sample's solid fraction phi0 (sample/sample.toml) as at t0, and the
    volumetric strain since: e = (1 + e0) (1 - eps_v) - 1, e0 = 1 / phi0 - 1."""
    with open(os.path.join(run, "sample", "sample.toml"), "rb") as f:
        phi0 = tomllib.load(f)["report"]["solid_fraction"]
    return (1.0 / phi0) * (1.0 - volumetric_strain) - 1.0


def stress_path(runs, out):
    fig, (qp, ep) = plt.subplots(1, 2, figsize=(11, 5))
    for run in runs:
        with open(os.path.join(run, "series.csv")) as f:
            rows = list(csv.DictReader(f))
        p = np.array([float(r["p_Pa"]) for r in rows])
        q = np.array([float(r["q_Pa"]) for r in rows])
        e = void_ratio(run, np.array([float(r["volumetric_strain"]) for r in rows]))
        qp.plot(p, q, label=run_label(run))
        ep.plot(np.log(p), e)
    qp.set_xlabel("p [Pa]")
    qp.set_ylabel("q [Pa]")
    qp.set_title("Stress path")
    qp.legend(loc="upper left", fontsize=8)
    ep.set_xlabel("ln(p / 1 Pa)")
    ep.set_ylabel("void ratio e")
    ep.set_title("Void ratio against mean stress")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "stress_path.png"), dpi=100)
    plt.close(fig)


def run_label(run):
    with open(os.path.join(run, "run.toml"), "rb") as f:
        test = tomllib.load(f)["test"]
    return f"{os.path.basename(os.path.normpath(run))}: {1e3 * test['velocity']:g} mm/s, tilt {'on' if test['tilt'] else 'off'}"


def stress_strain(runs, out):
    fig, ax = plt.subplots(figsize=(8, 6))
    inset = ax.inset_axes([0.52, 0.1, 0.42, 0.38])
    top = 0.0
    for run in runs:
        strain, ratio = read_series(run)
        top = max(top, strain.max())
        ax.plot(100 * strain, ratio, label=run_label(run))
        low = strain <= 0.2 * strain.max()
        inset.plot(100 * strain[low], ratio[low])
    ax.set_xlabel("axial strain [%]")
    ax.set_ylabel(r"$\sigma / \sigma_0$")
    ax.set_title("Stress-strain relation")
    ax.legend(loc="upper left")
    inset.set_title("low strains", fontsize=9)
    inset.tick_params(labelsize=8)
    fig.savefig(os.path.join(out, "stress_strain.png"), dpi=120)
    plt.close(fig)


def discs(ax, centres, radii, values, norm, cmap):
    patches = [Circle((a, b), r) for (a, b), r in zip(centres, radii)]
    collection = PatchCollection(patches, cmap=cmap, norm=norm, edgecolors="none")
    collection.set_array(values)
    ax.add_collection(collection)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return collection


def band_azimuth(bands_json):
    """The azimuth of a band file's plane fit [degrees, from +x towards +y], 0 where it has none."""
    if not bands_json or not os.path.exists(bands_json):
        return 0.0
    with open(bands_json) as f:
        plane = json.load(f).get("plane", {})
    return float(plane["azimuth_deg"]) if plane.get("found") else 0.0


def cross_sections(run, snapshot, quantity, out, path=None, azimuth_deg=0.0):
    """The vertical slice through the axis along azimuth_deg (a band's dip direction: a plane cut
    along its strike looks horizontal), and horizontal slices at five heights."""
    name = os.path.basename(os.path.normpath(run))
    with h5py.File(snapshot, "r") as h5:
        x = h5["grains/position"][:]
        r = h5["grains/radius"][:]
        v = h5["grains/velocity"][:]
        q = h5[f"analysis/{quantity}"][:].astype(float)
        boundary = h5["analysis/boundary"][:]
        strain = h5.attrs["axial_strain"]
    x, r = 1e3 * x, 1e3 * r  # drawn in mm
    q[boundary != 0] = np.nan
    finite = q[np.isfinite(q)]
    norm = matplotlib.colors.Normalize(vmin=np.percentile(finite, 1), vmax=np.percentile(finite, 99))
    cmap = matplotlib.colormaps["viridis"].copy()
    cmap.set_bad("lightgrey")
    z0, z1 = x[:, 2].min(), x[:, 2].max()
    fig = plt.figure(figsize=(11, 10), layout="constrained")
    heights = [(0.9, "near the top"), (0.7, ""), (0.5, "the middle"), (0.3, ""), (0.1, "near the bottom")]
    grid = fig.add_gridspec(len(heights), 2, width_ratios=[1.3, 1])
    # The vertical slice through the axis along the azimuth: s along it, n across; each grain
    # the slice cuts is a disc.
    a = np.radians(azimuth_deg)
    along = np.cos(a) * x[:, 0] + np.sin(a) * x[:, 1]
    across = -np.sin(a) * x[:, 0] + np.cos(a) * x[:, 1]
    v_along = np.cos(a) * v[:, 0] + np.sin(a) * v[:, 1]
    ax = fig.add_subplot(grid[:, 0])
    cut = np.abs(across) < r
    rad = np.sqrt(r[cut] ** 2 - across[cut] ** 2)
    collection = discs(ax, np.column_stack([along[cut], x[cut, 2]]), rad, q[cut], norm, cmap)
    speed = np.hypot(v_along[cut], v[cut, 2]).max()
    ax.quiver(along[cut], x[cut, 2], v_along[cut], v[cut, 2], color="red", width=0.003, scale_units="xy", angles="xy",
              scale=speed / (4 * r.mean()) if speed > 0 else 1.0)
    ax.set_title(f"vertical slice along azimuth {azimuth_deg:.0f}°, velocities (red, longest {1e3 * speed:.3g} mm/s)")
    ax.set_xlabel(f"distance along azimuth {azimuth_deg:.0f}° [mm]")
    ax.set_ylabel("z [mm]")
    # Horizontal slices from near the top to near the bottom (the paper's h-j).
    for k, (fraction, where) in enumerate(heights):
        z = z0 + fraction * (z1 - z0)
        ax = fig.add_subplot(grid[k, 1])
        cut = np.abs(x[:, 2] - z) < r
        rad = np.sqrt(r[cut] ** 2 - (x[cut, 2] - z) ** 2)
        discs(ax, x[cut][:, [0, 1]], rad, q[cut], norm, cmap)
        ax.set_title(f"z = {z:.1f} mm" + (f" ({where})" if where else ""), fontsize=9)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    bar = fig.colorbar(collection, ax=fig.axes, shrink=0.6)
    bar.set_label(quantity + ("  (local shear intensity)" if quantity == "S" else ""))
    fig.suptitle(f"{name} at {100 * strain:.2f} % axial strain (grey: boundary grains)")
    fig.savefig(path or os.path.join(out, f"cross_sections_{name}.png"), dpi=100)
    plt.close(fig)


def correlation(out, path=None, title="Correlation with the local shear intensity"):
    with open(os.path.join(out, "correlation.csv")) as f:
        rows = list(csv.DictReader(f))
    fits = {}
    with open(os.path.join(out, "fit.txt")) as f:
        for line in f:
            parts = line.split()
            if parts and parts[0] in ("void_ratio", "Z", "R"):
                fits[parts[0]] = (float(parts[parts.index("alpha") + 2]), float(parts[parts.index("xi0") + 2]))
    eta = np.array([float(r["eta"]) for r in rows])
    fig, ax = plt.subplots(figsize=(7, 6))
    for quantity, marker, label in [("void_ratio", "o", r"$\nu$"), ("Z", "x", "Z"), ("R", "+", "R")]:
        F = np.array([float(r["F_" + quantity]) for r in rows])
        alpha, xi0 = fits[quantity]
        ax.plot(eta, F, marker, mfc="none", label=fr"{label}: $\alpha$ = {alpha:.3g}, $\xi_0$ = {xi0:.3g}")
    ax.plot(eta, eta, "k-", lw=0.8, label="F = ln(S / S$_{av}$)")
    ax.set_xlabel(r"ln(S / S$_{av}$)")
    ax.set_ylabel(r"F(ln(X / X$_{av}$))")
    ax.set_title(title)
    ax.legend()
    fig.savefig(path or os.path.join(out, "correlation.png"), dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True)
    parser.add_argument("--quantity", default="S")
    parser.add_argument("--run", action="append", nargs=3, metavar=("RUNDIR", "SNAPSHOT", "BANDS_JSON"), required=True,
                        help="a run, its analysed snapshot, and the band file whose plane's azimuth the slice follows")
    args = parser.parse_args()
    stress_strain([run for run, _, _ in args.run], args.out)
    stress_path([run for run, _, _ in args.run], args.out)
    for run, snapshot, bands in args.run:
        cross_sections(run, snapshot, args.quantity, args.out, azimuth_deg=band_azimuth(bands))
    correlation(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
