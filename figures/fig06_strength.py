"""Fig. 6: unconfined compression of the bonded compacts of every case.

(a) axial stress against axial strain, one line per case; an open circle marks the peak. A
dotted vertical line labelled "He et al. (2015): peak at ~4 %" marks the published strain of the
peak (studies/published.py; gid "published").
(b) compressive strength (peak axial stress) against the consolidation pressure of the die
compaction, one point per case, labelled with the case's target packing fraction phi*; a dotted
guide to the eye joins the cases in order of pressure.

Stress = punch force / the compact's cross-section at the start of the unconfined compression
(pi r_c^2, r_c its measured outer radius: figures/bonds.py), strain = punch displacement /
compact height at the start of the compression. The strength and its strain are the solver's peak,
tracked at every step; the plotted curve is the stored one (sampled every `output.every` steps),
whose own maximum is listed beside it in the table (curve_max_mpa) and can be a little lower.
Consolidation pressure = upper-punch pressure at the end of the die compaction.

Table (CSV): rows with panel "b", one per case (case, target_packing,
consolidation_pressure_mpa, strength_mpa, strain_at_peak, curve_max_mpa), then rows with panel
"a", the curves (case, strain, strain_pct, stress_mpa).

Snakemake script (rule fig06), or:
    /usr/bin/python3 figures/fig06_strength.py OUT.pdf RUN1.h5 [RUN2.h5 ...]
where a run's case is read from its case<N> directory, else from its position (first = case 1).
"""
import sys

from pathlib import Path

import numpy as np
import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from bonds import compression_curve, consolidation_pressure, strength
from runs import Run

import matplotlib.pyplot as plt  # noqa: E402,I100

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "studies"))
import published  # noqa: E402 (the paper's values and their source)

PUBLISHED_PEAK_LABEL = (f"He et al. (2015):\npeak at ~{100.0 * published.PEAK_STRAIN:g} % "
                        "strain")

COLUMNS = ["panel", "case", "target_packing", "consolidation_pressure_mpa", "strength_mpa",
           "strain_at_peak", "curve_max_mpa", "strain", "strain_pct", "stress_mpa"]


def case_tables(run):
    """(summary row dict, curve DataFrame) of one run."""
    strain, stress = compression_curve(run)
    peak, strain_at_peak = strength(run)
    summary = {
        "panel": "b",
        "case": run.case,
        "target_packing": run.target_packing,
        "consolidation_pressure_mpa": consolidation_pressure(run) / 1e6,
        "strength_mpa": peak / 1e6,
        "strain_at_peak": strain_at_peak,
        "curve_max_mpa": float(stress.max()) / 1e6 if stress.size else np.nan,
    }
    curve = pd.DataFrame({"panel": "a", "case": run.case, "strain": strain,
                          "strain_pct": 100.0 * strain, "stress_mpa": stress / 1e6})
    return summary, curve


def _label(run):
    target = run.target_packing
    return f"case {run.case}" + (f" ($\\phi^*$ = {target:.3f})" if target is not None else "")


def build_figure(runs):
    """runs: Run objects; returns (figure, table of everything plotted). Artists of a case carry
    gid "case<N>" (curve, peak marker, strength point)."""
    fig, (axa, axb) = plt.subplots(1, 2, figsize=(style.DOUBLE_COLUMN, 0.4 * style.DOUBLE_COLUMN),
                                   gridspec_kw={"wspace": 0.3})
    summaries, curves = [], []
    for run in runs:
        summary, curve = case_tables(run)
        summaries.append(summary)
        curves.append(curve)
        color = style.case_color(run.case)
        gid = f"case{run.case}"
        if not curve.empty:
            (line,) = axa.plot(curve["strain_pct"], curve["stress_mpa"], color=color,
                               label=_label(run))
            line.set_gid(gid)
        if np.isfinite(summary["strength_mpa"]):
            peak = axa.scatter([100.0 * summary["strain_at_peak"]], [summary["strength_mpa"]],
                               s=18, facecolors="none", edgecolors=color, zorder=3)
            peak.set_gid(gid)
        if np.isfinite(summary["strength_mpa"]) and np.isfinite(summary["consolidation_pressure_mpa"]):
            (point,) = axb.plot([summary["consolidation_pressure_mpa"]], [summary["strength_mpa"]],
                                "o", color=color, label=_label(run))
            point.set_gid(gid)
    table_b = pd.DataFrame(summaries, columns=COLUMNS[:7])
    valid = table_b.dropna(subset=["consolidation_pressure_mpa", "strength_mpa"])
    valid = valid.sort_values("consolidation_pressure_mpa")
    # Each point labelled below-right with its case's target packing: clear of the guide line,
    # which rises to the next (higher-pressure) case.
    for _, row in valid.iterrows():
        if pd.notna(row["target_packing"]):
            axb.annotate(f"{row['target_packing']:.3f}",
                         (row["consolidation_pressure_mpa"], row["strength_mpa"]),
                         xytext=(3, -10), textcoords="offset points", ha="left", fontsize=7)
    if len(valid) > 1:  # a guide to the eye through the cases, behind the points
        (trend,) = axb.plot(valid["consolidation_pressure_mpa"], valid["strength_mpa"], ":",
                            color="0.5", lw=0.8, zorder=1)
        trend.set_gid("trend")

    mark = axa.axvline(100.0 * published.PEAK_STRAIN, ls=":", color="0.3", lw=0.9, zorder=1)
    mark.set_gid("published")
    # left of the line, near the top: the curves rise through the peak after it
    axa.text(100.0 * published.PEAK_STRAIN - 0.1, 0.97, PUBLISHED_PEAK_LABEL,
             transform=axa.get_xaxis_transform(), fontsize=6, va="top", ha="right", color="0.3",
             gid="published")
    axa.set_xlabel("axial strain [%]")
    axa.set_ylabel("axial stress [MPa]")
    axa.set_xlim(left=0)
    axa.set_ylim(bottom=0)
    if any(line.get_gid() != "published" for line in axa.get_lines()):
        axa.legend(loc="lower right")
    axa.text(-0.16, 1.02, "(a)", transform=axa.transAxes, fontweight="bold")

    axb.set_xlabel("consolidation pressure [MPa]")
    axb.set_ylabel("compressive strength [MPa]")
    if not valid.empty:  # strength from zero; pressure over the cases' range, room for labels
        p = valid["consolidation_pressure_mpa"].to_numpy(dtype=float)
        pad = max(0.2 * (p.max() - p.min()), 0.1 * p.max())
        axb.set_xlim(max(0.0, p.min() - pad), p.max() + pad)
        axb.set_ylim(0, 1.2 * float(valid["strength_mpa"].max()))
    axb.text(-0.16, 1.02, "(b)", transform=axb.transAxes, fontweight="bold")
    if not valid.empty:
        axb.text(0.04, 0.94, "labels: target packing $\\phi^*$", transform=axb.transAxes,
                 fontsize=7, va="top")

    table = pd.concat([table_b] + curves, ignore_index=True) if curves else table_b
    return fig, table.reindex(columns=COLUMNS)


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    out, paths = argv[0], argv[1:]
    runs = [Run(p, case=None) for p in paths]
    for i, run in enumerate(runs, start=1):
        if run.case is None:
            run.case = str(i)
    fig, table = build_figure(runs)
    for path in style.write(fig, table, out):
        print(path)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        runs = [Run(p, case=c) for p, c in zip(sm.input, sm.params.cases)]
        fig, table = build_figure(runs)
        for path in style.write(fig, table, sm.output.pdf, sm.output.csv):
            log.write(f"wrote {path}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
