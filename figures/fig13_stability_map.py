"""Fig. 13: stability map of the solver against the time-step fraction (of the critical step).

(a) fraction against the stiffness contrast Y_b / Y of a bonded compact (log axes), (b) fraction
against the overlap depth of a die compaction (max overlap/R* of the last snapshot's touching
pairs, that of the packing's smallest stable fraction; the target packing written at the right).
One marker per outcome: stable (circle), stopped with a diagnostic (square), finished but failing
the sanity checks (triangle), refused (cross), error (diamond); filled: no override, open: with
time_step.unsafe_override. Above fraction 1 (dashed line) every scene is refused without the
override (the cross inside each open marker). The solid line joins, row by row, the smallest
override fraction that stopped; the dotted line the smallest that was not stable, where the two
differ.

Reads only the CSV of studies/stability_map.py.

Table (CSV): one row per marker: panel, series (outcome, with ":override"), fraction, y, contrast,
target_packing, override, exit_code, outcome; and one per point of the boundary lines: series
first_stop or first_not_stable.

Snakemake script (rule fig13: input.csv, output.pdf/.png/.csv), or:
    /usr/bin/python3 figures/fig13_stability_map.py OUT.pdf STABILITY_MAP.csv
"""
import sys

import numpy as np
import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)

import matplotlib.pyplot as plt  # noqa: E402,I100
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FixedLocator, NullLocator  # noqa: E402

OUTCOMES = {  # outcome: (marker, colour, legend text)
    "stable": ("o", "#2ca02c", "stable (exit 0, sane)"),
    "stopped": ("s", "#d62728", "stopped (exit 3, diagnostic)"),
    "unstable_silent": ("^", "#ff7f0e", "unstable_silent (exit 0, not sane)"),
    "refused": ("x", "0.35", "refused (exit 2)"),
    "error": ("D", "k", "error"),
}
COLUMNS = ["panel", "series", "fraction", "y", "contrast", "target_packing", "override",
           "exit_code", "outcome"]
XLABEL = "time-step fraction $\\Delta t / \\Delta t_{crit}$"
YLABEL = {"contrast": "stiffness contrast $Y_b / Y$",
          "overlap": "max overlap reached $\\delta / R^*$"}
PANEL_LETTER = {"contrast": "a", "overlap": "b"}


def _bool(v):
    return str(v).strip().lower() in ("true", "1", "yes")


def read(path):
    t = pd.read_csv(path)
    t["override"] = t["override"].map(_bool)
    return t


def cell_rows(t):
    """Per cell (row of a panel): its key column, the plotted y and the row label."""
    out = {}
    for panel, part in t.groupby("panel", sort=False):
        key = "contrast" if panel == "contrast" else "target_packing"
        rows = []
        for value, cell in part.groupby(key):
            if panel == "contrast":
                y = float(value)
            else:
                ok = cell[(cell["outcome"] == "stable")].sort_values("fraction")
                ok = ok.dropna(subset=["overlap_depth_max"])
                y = float(ok["overlap_depth_max"].iloc[0]) if len(ok) else np.nan
            rows.append((float(value), y))
        out[panel] = (key, sorted(rows, key=lambda r: r[0]))
    return out


def boundary(cell, outcomes):
    """Smallest fraction of a cell's runs with the override (or accepted) with an outcome in
    `outcomes`."""
    ran = cell[cell["override"] | (cell["fraction"] <= 1)]
    hit = ran[ran["outcome"].isin(outcomes)]
    return float(hit["fraction"].min()) if len(hit) else np.nan


def draw_panel(ax, t, panel, key, rows):
    part = t[t["panel"] == panel]
    yof = dict(rows)
    table = []
    for (outcome, override), grp in part.groupby(["outcome", "override"], sort=False):
        marker, color, _ = OUTCOMES.get(outcome, OUTCOMES["error"])
        y = grp[key].astype(float).map(yof)
        refused = outcome == "refused"
        (line,) = ax.plot(grp["fraction"], y, ls="none", marker=marker, color=color,
                          mfc=color if (not override or refused) else "none",
                          ms=2.8 if refused else 5, mew=0.7 if refused else 0.9,
                          zorder=4 if refused else 3)
        series = outcome + (":override" if override else "")
        line.set_gid(f"{PANEL_LETTER[panel]}:{series}")
        for (_, r), yy in zip(grp.iterrows(), y):
            table.append({"panel": panel, "series": series, "fraction": r["fraction"], "y": yy,
                          "contrast": r["contrast"], "target_packing": r["target_packing"],
                          "override": bool(r["override"]), "exit_code": r["exit_code"],
                          "outcome": outcome})
    # boundaries: the first stop, and the first outcome that is not stable where it differs
    lines = {}
    for series, outcomes in (("first_stop", ["stopped"]),
                             ("first_not_stable", ["stopped", "unstable_silent", "error"])):
        pts = []
        for value, y in rows:
            x = boundary(part[part[key].astype(float) == value], outcomes)
            if np.isfinite(x) and np.isfinite(y):
                pts.append((x, y, value))
        lines[series] = pts
    if lines["first_not_stable"] == lines["first_stop"]:
        del lines["first_not_stable"]
    for series, pts in lines.items():
        if not pts:
            continue
        (line,) = ax.plot([p[0] for p in pts], [p[1] for p in pts],
                          ls="-" if series == "first_stop" else ":", color="#7f0000", lw=1.0,
                          zorder=2)
        line.set_gid(f"{PANEL_LETTER[panel]}:{series}")
        for x, y, value in pts:
            table.append({"panel": panel, "series": series, "fraction": x, "y": y,
                          "contrast": value if panel == "contrast" else np.nan,
                          "target_packing": value if panel == "overlap" else np.nan,
                          "override": True, "exit_code": np.nan, "outcome": ""})
    ax.axvspan(1.0, 1e3, color="0.92", zorder=0, lw=0)
    line = ax.axvline(1.0, ls="--", color="k", lw=0.8, zorder=1)
    line.set_gid(f"{PANEL_LETTER[panel]}:refusal_line")
    ax.text(1.04, 1.01, "refused above", transform=ax.get_xaxis_transform(), fontsize=6,
            va="bottom")
    ax.set_xscale("log")
    fr = sorted(part["fraction"].unique())
    if fr:
        ax.set_xlim(min(fr) / 1.25, max(fr) * 1.25)
    ticks = [f for f in (0.25, 0.5, 1, 2, 3, 5) if not fr or min(fr) / 1.3 <= f <= max(fr) * 1.3]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([f"{f:g}" for f in ticks])
    ax.set_xlabel(XLABEL)
    ax.set_ylabel(YLABEL[panel])
    ys = [y for _, y in rows if np.isfinite(y)]
    if panel == "contrast":
        ax.set_yscale("log")
        if ys:
            ax.set_ylim(min(ys) / 3, max(ys) * 3)
    else:
        if ys:
            pad = 0.12 * (max(ys) - min(ys)) if max(ys) > min(ys) else 0.1
            ax.set_ylim(min(ys) - pad, max(ys) + pad)
        for value, y in rows:
            if np.isfinite(y):
                ax.annotate(f"$\\phi^*$ {value:.2f}", (1.0, y), xycoords=("axes fraction", "data"),
                            xytext=(3, 0), textcoords="offset points", va="center", fontsize=6)
    ax.text(-0.2, 1.05, f"({PANEL_LETTER[panel]})", transform=ax.transAxes, fontweight="bold")
    return table


def build_figure(t):
    """t: the stability-map table; returns (figure, table of everything plotted)."""
    fig, axes = plt.subplots(1, 2, figsize=(style.DOUBLE_COLUMN, 0.42 * style.DOUBLE_COLUMN),
                             gridspec_kw={"wspace": 0.42})
    cells = cell_rows(t)
    table = []
    for ax, panel in zip(axes, ("contrast", "overlap")):
        if panel not in cells:
            ax.set_xlabel(XLABEL)
            ax.set_ylabel(YLABEL[panel])
            continue
        key, rows = cells[panel]
        table += draw_panel(ax, t, panel, key, rows)
    present = set(t["outcome"])
    handles = [Line2D([], [], ls="none", marker=m, color=c, mfc=c, label=text)
               for o, (m, c, text) in OUTCOMES.items() if o in present]
    handles.append(Line2D([], [], ls="none", marker="o", color="0.3", mfc="none",
                          label="open: unsafe_override"))
    drawn = {r["series"] for r in table}
    if "first_stop" in drawn:
        handles.append(Line2D([], [], ls="-", color="#7f0000", label="first stop (override)"))
    if "first_not_stable" in drawn:
        handles.append(Line2D([], [], ls=":", color="#7f0000", label="first not stable"))
    fig.legend(handles=handles, loc="lower center", ncol=4, bbox_to_anchor=(0.5, -0.02),
               frameon=False)
    fig.subplots_adjust(bottom=0.3)
    return fig, pd.DataFrame(table, columns=COLUMNS)


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    fig, table = build_figure(read(argv[1]))
    for path in style.write(fig, table, argv[0]):
        print(path)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        fig, table = build_figure(read(sm.input.csv))
        for path in style.write(fig, table, sm.output.pdf, sm.output.csv):
            log.write(f"wrote {path}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
