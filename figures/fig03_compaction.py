"""Fig. 3: axial upper-punch pressure against mean packing fraction, loading and unloading.

Marked besides: the stages A-D of case 1 (filled black dots, the run's snapshots) and, as open
diamonds in the case's colour labelled "He et al. (2015), Table 2", the published consolidation
pressure of each paper case at its target packing (studies/published.py): drawn for a run whose
case is a case of Table 2 with the same target packing. The table (CSV) holds them as rows of
series "published".

Snakemake script (rule fig03), or:
    /usr/bin/python3 figures/fig03_compaction.py OUT.pdf RUN1.h5 [RUN2.h5 ...]
where a run's case is read from its case<N> directory, else from its position (first = case 1).
"""
import sys
from pathlib import Path

import pandas as pd
from matplotlib.lines import Line2D

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from runs import STAGE_POINTS, Run

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "studies"))
import published  # noqa: E402 (the paper's values and their source)

MARKED_CASE = "1"  # the paper marks stages A-D on case 1 only
PUBLISHED_LABEL = "He et al. (2015), Table 2"


def published_point(run):
    """(packing, pressure [MPa]) of Table 2 for the run's case, or None when the case is not a
    case of Table 2 or its target packing is not the published one."""
    pub = published.TABLE2.get(str(run.case))
    target = run.target_packing
    if pub is None or target is None or abs(float(target) - pub["packing"]) > 1e-9:
        return None
    return pub["packing"], pub["pressure_pa"] / 1e6


def curves(run):
    """Rows (case, series, packing, pressure_mpa) of the loading and unloading curves and of the
    stage points A-D that the run holds."""
    rows = []
    for series, stage in (("loading", "compact"), ("unloading", "unload")):
        ts = run.timeseries.get(stage)
        if ts is None or ts.empty:
            continue
        rows.append(
            pd.DataFrame(
                {
                    "case": run.case,
                    "series": series,
                    "packing": ts["packing"].to_numpy(),
                    "pressure_mpa": ts["pressure_top"].to_numpy() / 1e6,
                }
            )
        )
    if run.case == MARKED_CASE:
        for point, label in STAGE_POINTS.items():
            snap = run.snapshot_attrs.get(label)
            if snap is not None:
                rows.append(
                    pd.DataFrame(
                        {
                            "case": [run.case],
                            "series": [point],
                            "packing": [float(snap["packing"])],
                            "pressure_mpa": [float(snap["pressure_top"]) / 1e6],
                        }
                    )
                )
    point = published_point(run)
    if point is not None:
        rows.append(pd.DataFrame({"case": [run.case], "series": ["published"],
                                  "packing": [point[0]], "pressure_mpa": [point[1]]}))
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def build_figure(runs):
    """runs: Run objects; returns (figure, table of everything plotted)."""
    fig, ax = style.figure()
    tables = []
    published_drawn = False
    for run in runs:
        table = curves(run)
        tables.append(table)
        color = style.case_color(run.case)
        target = run.target_packing
        label = f"case {run.case}" + (f" ($\\phi^*$ = {target:.3f})" if target is not None else "")
        for series, ls in (("loading", "-"), ("unloading", "--")):
            part = table[table["series"] == series] if not table.empty else table
            if part.empty:
                continue
            ax.plot(
                part["packing"],
                part["pressure_mpa"],
                ls=ls,
                color=color,
                label=label if series == "loading" else None,
            )
        points = table[table["series"].isin(list(STAGE_POINTS))] if not table.empty else table
        if not points.empty:
            ax.scatter(points["packing"], points["pressure_mpa"], s=14, color="k", zorder=3)
            for _, p in points.iterrows():
                ax.annotate(
                    p["series"],
                    (p["packing"], p["pressure_mpa"]),
                    xytext=(-8, 4),
                    textcoords="offset points",
                    fontsize=7,
                )
        pub = table[table["series"] == "published"] if not table.empty else table
        if not pub.empty:
            marker = ax.scatter(pub["packing"], pub["pressure_mpa"], s=28, marker="D",
                                facecolors="none", edgecolors=color, linewidths=1.0, zorder=4,
                                label=None if published_drawn else PUBLISHED_LABEL)
            marker.set_gid(f"published:case{run.case}")
            published_drawn = True
    ax.set_xlabel("mean packing fraction $\\phi$")
    ax.set_ylabel("axial pressure, upper punch [MPa]")
    ax.margins(y=0.08)  # room for the label of point C at the top
    ax.set_ylim(bottom=0)
    handles, labels = ax.get_legend_handles_labels()
    # Line style key once, not per case: solid = loading, dashed = unloading.
    if published_drawn:  # the published marker in grey: one key for every case's colour
        k = labels.index(PUBLISHED_LABEL)
        handles[k] = Line2D([], [], ls="", marker="D", markerfacecolor="none",
                            markeredgecolor="0.4", markersize=5)
    handles += [Line2D([], [], ls="-", color="0.4"), Line2D([], [], ls="--", color="0.4")]
    labels += ["loading", "unloading"]
    ax.legend(handles, labels, loc="upper left")
    table = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame()
    return fig, table


def make(out_pdf, runs, out_csv=None):
    fig, table = build_figure(runs)
    pdf, png = style.save(fig, out_pdf)
    csv = Path(out_csv) if out_csv else pdf.with_suffix(".csv")
    table.to_csv(csv, index=False)
    return pdf, png, csv


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    out, paths = argv[0], argv[1:]
    runs = [Run(p, case=None) for p in paths]
    for i, run in enumerate(runs, start=1):
        if run.case is None:
            run.case = str(i)
    for path in make(out, runs):
        print(path)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        runs = [Run(p, case=c) for p, c in zip(sm.input, sm.params.cases)]
        for path in make(sm.output.pdf, runs, sm.output.csv):
            log.write(f"wrote {path}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
