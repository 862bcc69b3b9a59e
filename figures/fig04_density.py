"""Fig. 4: density of the compact of case 1 at stages A-D.

(a) axisymmetric r-z map of the local packing fraction, (b) axial profile (packing fraction vs
height above the lower punch).

Binning: the die cylinder between the two punch faces is cut into equal-area annuli (radii
R sqrt(k/n_r)) times equal-height layers, both about BIN_DIAMETERS mean particle diameters wide.
A particle straddling bins is not assigned by its centre: its volume is sub-sampled by
SUBSAMPLES fixed quasi-random points uniformly filling its sphere, each carrying 1/SUBSAMPLES of
the particle volume, so every bin gets the part of the particle that lies in it (to the sampling
resolution). Points falling outside the binned cylinder (a particle pressed into a wall by its
contact overlap) are dropped; overlaps between particles are counted twice, as in the solver's
mean packing fraction. The map is mirrored about the die axis (r < 0 is the same data) to show a
full section. At stage D (after unloading) the upper bin edge is the top of the highest particle,
since the punch has left the compact.

Snakemake script (rule fig04), or:
    /usr/bin/python3 figures/fig04_density.py OUT.pdf RUN_OF_CASE1.h5
"""
import sys

import h5py
import numpy as np
import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from runs import STAGE_POINTS, single_run_script

import matplotlib.pyplot as plt  # noqa: E402,I100

BIN_DIAMETERS = 1.5  # bin width in mean particle diameters (radially and axially)
SUBSAMPLES = 128  # points per particle volume
MAP_CMAP = "viridis"


def _unit_ball_points(n, seed=12345):
    """n points filling the unit ball uniformly (fixed seed: the same figure on every run)."""
    rng = np.random.default_rng(seed)
    # Stratified in radius (u^(1/3)) and uniform on the sphere: less noise than plain Monte Carlo.
    u = (np.arange(n) + rng.random(n)) / n
    rr = np.cbrt(u)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v * rr[:, None]


_BALL = _unit_ball_points(SUBSAMPLES)


def read_snapshot(path, label):
    """Positions [m], radii [m] and the attributes of one snapshot, or None if absent."""
    with h5py.File(path, "r") as f:
        if f"snapshots/{label}" not in f:
            return None
        g = f[f"snapshots/{label}"]
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
        return {"x": g["position"][()], "r": g["radius"][()], "attrs": attrs}


def subsample(x, r):
    """Sample points (M, 3) and their volumes (M,) of the particles (x: (N, 3), r: (N,))."""
    pts = x[:, None, :] + r[:, None, None] * _BALL[None, :, :]
    vol = np.repeat(4.0 / 3.0 * np.pi * r**3 / SUBSAMPLES, SUBSAMPLES)
    return pts.reshape(-1, 3), vol


def column_bounds(snap):
    """(z_lo, z_hi) of the binned column: the punch faces, or the top of the highest particle
    once the upper punch has left (unloading)."""
    a = snap["attrs"]
    z_lo = float(a["bottom_z"])
    if a.get("stage") == "unload":
        return z_lo, float(np.max(snap["x"][:, 2] + snap["r"]))
    return z_lo, float(a["top_z"])


def density_map(snap, die_radius, bin_width):
    """Packing fraction in equal-area annuli x layers: (r_edges, z_edges, packing[n_z, n_r])."""
    z_lo, z_hi = column_bounds(snap)
    n_r = max(2, int(round(die_radius / bin_width)))
    n_z = max(2, int(round((z_hi - z_lo) / bin_width)))
    r_edges = die_radius * np.sqrt(np.arange(n_r + 1) / n_r)
    z_edges = np.linspace(z_lo, z_hi, n_z + 1)
    pts, vol = subsample(snap["x"], snap["r"])
    rad = np.hypot(pts[:, 0], pts[:, 1])
    solid, _, _ = np.histogram2d(pts[:, 2], rad, bins=[z_edges, r_edges], weights=vol)
    cell = np.pi * np.diff(r_edges**2)[None, :] * np.diff(z_edges)[:, None]
    return r_edges, z_edges, solid / cell


def axial_profile(snap, die_radius, bin_width):
    """Packing fraction of whole-section layers: (z_edges, packing[n_z])."""
    z_lo, z_hi = column_bounds(snap)
    n_z = max(2, int(round((z_hi - z_lo) / bin_width)))
    z_edges = np.linspace(z_lo, z_hi, n_z + 1)
    pts, vol = subsample(snap["x"], snap["r"])
    inside = np.hypot(pts[:, 0], pts[:, 1]) <= die_radius
    solid, _ = np.histogram(pts[inside, 2], bins=z_edges, weights=vol[inside])
    return z_edges, solid / (np.pi * die_radius**2 * np.diff(z_edges))


def tables(run):
    """Rows (panel, stage, snapshot, r_lo, r_hi, z_lo, z_hi, packing) of both panels [m]; the
    profile rows span r = 0..R."""
    die_radius = 0.5 * float(run.attrs["die_diameter"])
    rows = []
    for point, label in STAGE_POINTS.items():
        snap = read_snapshot(run.path, label)
        if snap is None:
            continue
        bin_width = BIN_DIAMETERS * 2.0 * float(np.mean(snap["r"]))
        r_e, z_e, rho = density_map(snap, die_radius, bin_width)
        for iz in range(len(z_e) - 1):
            for ir in range(len(r_e) - 1):
                rows.append(("a", point, label, r_e[ir], r_e[ir + 1], z_e[iz], z_e[iz + 1], rho[iz, ir]))
        z_e, prof = axial_profile(snap, die_radius, bin_width)
        for iz in range(len(z_e) - 1):
            rows.append(("b", point, label, 0.0, die_radius, z_e[iz], z_e[iz + 1], prof[iz]))
    cols = ["panel", "stage", "snapshot", "r_lo_m", "r_hi_m", "z_lo_m", "z_hi_m", "packing"]
    return pd.DataFrame(rows, columns=cols)


def build_figure(run):
    """run: the Run of case 1; returns (figure, table of everything plotted)."""
    table = tables(run)
    stages = [p for p in STAGE_POINTS if p in set(table["stage"])]
    n = max(1, len(stages))
    fig = plt.figure(figsize=(style.DOUBLE_COLUMN, 0.62 * style.DOUBLE_COLUMN))
    grid = fig.add_gridspec(2, n + 1, width_ratios=[1] * n + [0.06], height_ratios=[1.25, 1],
                            hspace=0.38, wspace=0.12)
    maps = table[table["panel"] == "a"]
    lo = float(np.floor(maps["packing"].min() * 20) / 20) if not maps.empty else 0.0
    hi = float(np.ceil(maps["packing"].max() * 20) / 20) if not maps.empty else 1.0
    z_max = float(maps["z_hi_m"].max()) * 1e3 if not maps.empty else 1.0
    mesh = None
    for k, point in enumerate(stages):
        ax = fig.add_subplot(grid[0, k])
        part = maps[maps["stage"] == point]
        r_e = np.unique(np.r_[part["r_lo_m"], part["r_hi_m"]]) * 1e3
        z_e = np.unique(np.r_[part["z_lo_m"], part["z_hi_m"]]) * 1e3
        rho = part.pivot_table(index="z_lo_m", columns="r_lo_m", values="packing").to_numpy()
        # Mirror about the axis: a full section of the axisymmetric map.
        x_e = np.r_[-r_e[::-1], r_e[1:]]
        full = np.c_[rho[:, ::-1], rho]
        mesh = ax.pcolormesh(x_e, z_e, full, cmap=MAP_CMAP, vmin=lo, vmax=hi, shading="flat")
        ax.axvline(0, color="w", lw=0.4, ls=":")
        ax.set_aspect("equal")
        ax.set_xlim(x_e[0], x_e[-1])
        ax.set_ylim(0, z_max)
        phi = run.snapshot_attrs.get(STAGE_POINTS[point], {}).get("packing")
        ax.set_title(f"{point}" + (f"  ($\\phi$ = {float(phi):.3f})" if phi is not None else ""))
        ax.set_xlabel("r [mm]")
        if k == 0:
            ax.set_ylabel("height z [mm]")
        else:
            ax.tick_params(labelleft=False)
    if mesh is not None:
        cax = fig.add_subplot(grid[0, n])
        fig.colorbar(mesh, cax=cax, label="packing fraction")
    fig.text(0.01, 0.97, "(a)", fontweight="bold")

    axb = fig.add_subplot(grid[1, :n])
    prof = table[table["panel"] == "b"]
    colors = plt.get_cmap("plasma")(np.linspace(0.0, 0.8, max(1, len(stages))))
    for color, point in zip(colors, stages):
        part = prof[prof["stage"] == point]
        z_mid = 0.5 * (part["z_lo_m"] + part["z_hi_m"]) * 1e3
        axb.plot(z_mid, part["packing"], "-o", ms=3, color=color, label=point)
    axb.set_xlabel("height above the lower punch z [mm]")
    axb.set_ylabel("packing fraction")
    axb.set_xlim(left=0)
    axb.legend(title="stage", loc="center left", bbox_to_anchor=(1.01, 0.5))
    axb.text(-0.08, 1.02, "(b)", transform=axb.transAxes, fontweight="bold")
    return fig, table


if "snakemake" in globals():
    single_run_script(build_figure, __doc__, sm=snakemake)  # noqa: F821 (injected by Snakemake)
elif __name__ == "__main__":
    single_run_script(build_figure, __doc__, argv=sys.argv[1:])
