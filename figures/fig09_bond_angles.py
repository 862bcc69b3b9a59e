"""Fig. 9: angular distribution of the bonds of case 1 broken up to the stress peak.

Histogram of theta_b, the angle between the axis of a broken bond and the vertical at its break
(0 deg: a vertical bond, along the loading axis; 90 deg: a horizontal one), in BIN_DEG bins over
0-90 deg: bars for the bonds broken in tension and in shear, the outline for their total. Breaks
counted: those of the break log /bonds/breaks with strain <= the strain at the stress peak
(compress stage attribute `strain_at_peak`). If no bond broke by the peak, all breaks up to the
end of the compression are counted instead; the title and the table (column `basis`, "peak" or
"end") say which. The counts are not normalised by the orientations of the bonds that existed:
bonds oriented at random would already put sin(theta_b) more of them near 90 deg than near 0.

Table (CSV), one row per bin: theta_lo_deg, theta_hi_deg, tension, shear, total, basis,
strain_limit (strain up to which breaks are counted), strain_at_peak, n_breaks (counted).

Snakemake script (rule fig09), or:
    /usr/bin/python3 figures/fig09_bond_angles.py OUT.pdf RUN_OF_CASE1.h5
"""
import sys

import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from bonds import breaks, compression_curve, strength
from runs import single_run_script

BIN_DEG = 10.0
EDGES = np.arange(0.0, 90.0 + 0.5 * BIN_DEG, BIN_DEG)
COLORS = {"tension": "#d62728", "shear": "#1f77b4"}


def counted_breaks(run):
    """(breaks counted, basis "peak"/"end", strain limit, strain at peak)."""
    log = breaks(run.path)
    _, peak = strength(run)
    upto = log[log["strain"] <= peak] if np.isfinite(peak) else log.iloc[:0]
    if len(upto):
        return upto, "peak", peak, peak
    strain, _ = compression_curve(run)  # the strain the compression ended at
    limit = float(strain[-1]) if strain.size else float(log["strain"].max()) if len(log) else np.nan
    return log, "end", limit, peak


def histogram(run):
    """Table of the bins (columns as in the module docstring)."""
    upto, basis, limit, peak = counted_breaks(run)
    angle = upto["angle_deg"].to_numpy(dtype=float)
    mode = upto["mode"].to_numpy()
    # np.histogram puts 90 deg exactly into the last bin.
    tension, _ = np.histogram(angle[mode == 1], bins=EDGES)
    shear, _ = np.histogram(angle[mode == 2], bins=EDGES)
    return pd.DataFrame({
        "theta_lo_deg": EDGES[:-1], "theta_hi_deg": EDGES[1:], "tension": tension,
        "shear": shear, "total": tension + shear, "basis": basis, "strain_limit": limit,
        "strain_at_peak": peak, "n_breaks": len(upto)})


def build_figure(run):
    """run: the Run of case 1; returns (figure, table). Bars: one BarContainer per mode,
    labelled "tension" and "shear"; the total is the step line labelled "total"."""
    table = histogram(run)
    fig, ax = style.figure()
    lo, hi = table["theta_lo_deg"].to_numpy(), table["theta_hi_deg"].to_numpy()
    mid, width = 0.5 * (lo + hi), 0.4 * (hi - lo)
    ax.bar(mid - 0.5 * width, table["tension"], width, color=COLORS["tension"], label="tension")
    ax.bar(mid + 0.5 * width, table["shear"], width, color=COLORS["shear"], label="shear")
    ax.stairs(table["total"].to_numpy(), EDGES, color="k", lw=1.0, label="total")
    ax.set_xlim(0, 90)
    ax.set_xticks(EDGES)
    ax.set_xlabel("bond angle to the vertical $\\theta_b$ [deg]")
    ax.set_ylabel("number of broken bonds")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylim(0, max(1.0, 1.15 * float(table["total"].max())))
    n, basis = int(table["n_breaks"].iloc[0]), table["basis"].iloc[0]
    limit, peak = float(table["strain_limit"].iloc[0]), float(table["strain_at_peak"].iloc[0])
    if basis == "peak":
        title = f"{n} bonds broken by the stress peak ($\\varepsilon$ = {100 * peak:.2f} %)"
    elif n:
        title = (f"none broken by the peak ($\\varepsilon$ = {100 * peak:.2f} %): "
                 f"all {n} up to $\\varepsilon$ = {100 * limit:.2f} %")
    else:
        title = "no bond broke in the compression"
    ax.set_title(title)
    ax.legend(loc="upper left")
    return fig, table


if "snakemake" in globals():
    single_run_script(build_figure, __doc__, sm=snakemake)  # noqa: F821 (injected by Snakemake)
elif __name__ == "__main__":
    single_run_script(build_figure, __doc__, argv=sys.argv[1:])
