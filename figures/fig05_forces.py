"""Fig. 5: normal contact forces of case 1 at stages A-D.

(a) the normal contact-force network: a segment between the centres of two touching particles,
projected onto the vertical x-z plane, for every contact whose midpoint lies in the slab
|y| < SLAB_DIAMETERS mean particle diameters; width and colour by f = F_n/<F_n>.
(b) the distribution P(f) of f = F_n/<F_n>, log-linear axes.

Which contacts count: particle-particle contacts (j >= 0; wall contacts are skipped) that touch
(overlap > 0) and carry a normal force (F_n > 0). The last condition drops contacts of the
Thornton-Ning law that still overlap but have unloaded to zero force (overlap below the plastic
overlap; many after unloading, stage D): their number is in the CSV (n_zero_force). <F_n> is the
mean over all counted contacts of the snapshot, not only those of the slab.

Snakemake script (rule fig05), or:
    /usr/bin/python3 figures/fig05_forces.py OUT.pdf RUN_OF_CASE1.h5
"""
import sys

import h5py
import numpy as np
import pandas as pd
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from runs import STAGE_POINTS, single_run_script

import matplotlib.pyplot as plt  # noqa: E402,I100

SLAB_DIAMETERS = 1.0  # half-thickness of the section slab, in mean particle diameters
F_BIN = 0.2  # bin width of P(f)
F_COLOR_MAX = 3.0  # colour scale of the network: f = 0 .. F_COLOR_MAX (shared by A-D)
NETWORK_CMAP = "inferno_r"


def read_forces(path, label):
    """Touching, loaded particle-particle contacts of one snapshot with their centres, or None.
    Returns dict(xi, xj: (M, 3) [m], fn: (M,) [N], n_touching, n_zero_force, attrs, r)."""
    with h5py.File(path, "r") as f:
        if f"snapshots/{label}" not in f or f"contacts/{label}" not in f:
            return None
        s, c = f[f"snapshots/{label}"], f[f"contacts/{label}"]
        ids, x, r = s["id"][()], s["position"][()], s["radius"][()]
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in s.attrs.items()}
        i, j, fn, ov = c["i"][()], c["j"][()], c["fn"][()], c["overlap"][()]
    touching = (j >= 0) & (ov > 0)
    loaded = touching & (fn > 0)
    order = np.argsort(ids)
    row_i = order[np.searchsorted(ids, i[loaded], sorter=order)]
    row_j = order[np.searchsorted(ids, j[loaded], sorter=order)]
    return {
        "xi": x[row_i],
        "xj": x[row_j],
        "fn": fn[loaded],
        "n_touching": int(touching.sum()),
        "n_zero_force": int((touching & ~loaded).sum()),
        "attrs": attrs,
        "r": r,
    }


def section(forces):
    """Segments (M, 2, 2) [m] in the x-z plane of the slab contacts and their f."""
    f = forces["fn"] / forces["fn"].mean()
    half = SLAB_DIAMETERS * 2.0 * float(np.mean(forces["r"]))
    mid_y = 0.5 * (forces["xi"][:, 1] + forces["xj"][:, 1])
    keep = np.abs(mid_y) < half
    segs = np.stack([forces["xi"][keep][:, [0, 2]], forces["xj"][keep][:, [0, 2]]], axis=1)
    order = np.argsort(f[keep])  # strong chains drawn last, on top
    return segs[order], f[keep][order], half


def distribution(f):
    """P(f) on bins of width F_BIN: (edges, pdf, counts)."""
    top = max(F_BIN, np.ceil(f.max() / F_BIN) * F_BIN)
    edges = np.arange(0.0, top + 0.5 * F_BIN, F_BIN)
    counts, edges = np.histogram(f, bins=edges)
    return edges, counts / (f.size * F_BIN), counts


def build_figure(run):
    """run: the Run of case 1; returns (figure, table of what is plotted: P(f) bins of panel b
    and one row of counts per stage for panel a)."""
    die_radius = 0.5 * float(run.attrs["die_diameter"])
    data = {}
    for point, label in STAGE_POINTS.items():
        forces = read_forces(run.path, label)
        if forces is not None and forces["fn"].size:
            data[point] = (label, forces)
    n = max(1, len(data))
    fig = plt.figure(figsize=(style.DOUBLE_COLUMN, 0.66 * style.DOUBLE_COLUMN))
    grid = fig.add_gridspec(2, n + 1, width_ratios=[1] * n + [0.06], height_ratios=[1.3, 1],
                            hspace=0.38, wspace=0.12)
    norm = Normalize(0.0, F_COLOR_MAX)
    cmap = plt.get_cmap(NETWORK_CMAP)
    z_max = max((float(fo["attrs"]["top_z"]) for _, fo in data.values()), default=1e-3) * 1e3
    rows = []
    lines = None
    axb = fig.add_subplot(grid[1, :n])
    colors = plt.get_cmap("plasma")(np.linspace(0.0, 0.8, n))
    for k, (point, (label, forces)) in enumerate(data.items()):
        segs, f, half = section(forces)
        ax = fig.add_subplot(grid[0, k])
        lines = LineCollection(segs * 1e3, array=f, cmap=cmap, norm=norm,
                               linewidths=0.2 + 0.6 * np.minimum(f, F_COLOR_MAX + 1), capstyle="round")
        ax.add_collection(lines)
        bottom, top = float(forces["attrs"]["bottom_z"]) * 1e3, float(forces["attrs"]["top_z"]) * 1e3
        r_mm = die_radius * 1e3
        ax.plot([-r_mm, -r_mm], [bottom, z_max], color="0.6", lw=0.8)
        ax.plot([r_mm, r_mm], [bottom, z_max], color="0.6", lw=0.8)
        ax.plot([-r_mm, r_mm], [bottom, bottom], color="0.3", lw=1.2)
        if forces["attrs"].get("stage") != "unload":  # the upper punch has left at D
            ax.plot([-r_mm, r_mm], [top, top], color="0.3", lw=1.2)
        ax.set_xlim(-1.05 * r_mm, 1.05 * r_mm)
        ax.set_ylim(bottom - 0.02 * z_max, 1.02 * z_max)
        ax.set_aspect("equal")
        phi = forces["attrs"].get("packing")
        ax.set_title(f"{point}" + (f"  ($\\phi$ = {float(phi):.3f})" if phi is not None else ""))
        ax.set_xlabel("x [mm]")
        if k == 0:
            ax.set_ylabel("height z [mm]")
        else:
            ax.tick_params(labelleft=False)

        f_all = forces["fn"] / forces["fn"].mean()
        edges, pdf, counts = distribution(f_all)
        mid = 0.5 * (edges[1:] + edges[:-1])
        seen = counts > 0
        axb.plot(mid[seen], pdf[seen], "-o", ms=3, color=colors[k], label=point)
        rows.append({"panel": "a", "stage": point, "snapshot": label,
                     "mean_fn_n": float(forces["fn"].mean()), "n_contacts": int(forces["fn"].size),
                     "n_zero_force": forces["n_zero_force"], "n_segments": int(len(segs)),
                     "slab_half_width_m": half})
        for lo, hi, p, c in zip(edges[:-1], edges[1:], pdf, counts):
            rows.append({"panel": "b", "stage": point, "snapshot": label, "f_lo": lo, "f_hi": hi,
                         "pdf": p, "count": int(c)})
    if lines is not None:
        cax = fig.add_subplot(grid[0, n])
        fig.colorbar(lines, cax=cax, extend="max", label="$f = F_n/\\langle F_n\\rangle$")
    fig.text(0.01, 0.97, "(a)", fontweight="bold")
    axb.set_yscale("log")
    axb.set_xlabel("$f = F_n/\\langle F_n\\rangle$")
    axb.set_ylabel("$P(f)$")
    axb.set_xlim(left=0)
    axb.legend(title="stage", loc="upper right")
    axb.text(-0.08, 1.02, "(b)", transform=axb.transAxes, fontweight="bold")
    cols = ["panel", "stage", "snapshot", "f_lo", "f_hi", "pdf", "count", "mean_fn_n",
            "n_contacts", "n_zero_force", "n_segments", "slab_half_width_m"]
    return fig, pd.DataFrame(rows, columns=cols)


if "snakemake" in globals():
    single_run_script(build_figure, __doc__, sm=snakemake)  # noqa: F821 (injected by Snakemake)
elif __name__ == "__main__":
    single_run_script(build_figure, __doc__, argv=sys.argv[1:])
