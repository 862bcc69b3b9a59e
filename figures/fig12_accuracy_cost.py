"""Fig. 12: what accuracy costs in time -- error of the headline outputs against wall time.

One panel per fidelity control of the accuracy-cost study (studies/config.yaml, `fidelity`):
horizontal axis the mean cost of a run of case 1 at that setting [s, log]: its wall time on one
idle core (column cost_s of the study's table: the CPU time of a one-thread run, which other
work on the machine does not inflate; the wall time of a multi-thread run); vertical axis the
magnitude of the relative error of each headline output against the control's reference (most
accurate) setting [%, log]: consolidation pressure at the target packing, compressive strength,
strain at the peak, broken-bond fraction at the peak (one colour each, points joined in order of
the factor). Error bars: one standard error from the seed scatter of the setting and of the
reference. Dotted lines in the output's colour: the seed-to-seed scatter (standard deviation /
mean) of the profile's own setting (factor 1) -- an error below it is not told apart from a
change of seed. Dashed black line: 5 %. The reference sits at the bottom edge (error 0), marked
with a star; the lines join the other settings. Each point is labelled with its setting (the control's scene value, or for the
particle count the number of particles).

Table (CSV): one row per plotted point: control, factor, setting, cost_s, output,
error_pct (signed), abs_error_pct, error_se_pct, scatter_pct, n_seeds, reference (bool).

Snakemake script (rule fig12: input.errors = tables/fidelity.csv), or:
    /usr/bin/python3 figures/fig12_accuracy_cost.py OUT.pdf FIDELITY.csv
"""
import math
import sys

import numpy as np
import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)

import matplotlib.pyplot as plt  # noqa: E402,I100
from matplotlib.ticker import FormatStrFormatter, NullFormatter  # noqa: E402

OUTPUTS = (
    ("consolidation_pressure_pa", "consolidation pressure", "#1f77b4", "o"),
    ("strength_pa", "strength", "#d62728", "s"),
    ("strain_at_peak", "strain at peak", "#2ca02c", "^"),
    ("broken_fraction_at_peak", "broken bonds at peak", "#9467bd", "D"),
)
# Drawn too in the panels of the controls that judge them (the fill's: the curve from stage A on)
CURVE = (
    ("pressure_at_stage_a_pa", "pressure at stage A", "#ff7f0e", "v"),
    ("pressure_at_stage_b_pa", "pressure at stage B", "#8c564b", "<"),
)
CURVE_CONTROLS = ("fill_gravity",)
TITLES = {
    "time_step": "time step / critical step",
    "compress_time_step": "time step of the compression",
    "compact_time_step": "time step of the compaction",
    "mass_scaling": "mass scaling (compaction)",
    "punch_speed": "punch speed (compression)",
    "particle_count": "particle count (die size)",
    "skin": "Verlet skin",
    "fill_gravity": "gravity of the fill",
}
FLOOR = 0.01  # [%] errors below this (the reference's 0) are drawn at the axis floor
COLUMNS = ["control", "factor", "setting", "cost_s", "output", "error_pct", "abs_error_pct",
           "error_se_pct", "scatter_pct", "n_seeds", "reference"]


def _setting_text(control, row):
    if control == "particle_count":
        return f"N={int(round(row['particles']))}"
    if control == "mass_scaling":
        return f"s={row['setting']:.0e}".replace("e+0", "e").replace("e+", "e")
    if control == "punch_speed":
        return f"{row['setting']:g} m/s"
    if control == "skin":
        return f"{row['skin_over_dmin']:.2g} d_min"
    if control == "fill_gravity":
        bo = float(row["bond_number_fill"])
        return f"{row['fill_gravity_g']:g} g, Bo {bo:.0f}" if bo >= 10 else \
            f"{row['fill_gravity_g']:g} g, Bo {bo:.2g}"
    return f"{row['setting']:.3g}"


def _outputs(control):
    return OUTPUTS + CURVE if control in CURVE_CONTROLS else OUTPUTS


def plotted_table(errors):
    rows = []
    for _, r in errors.iterrows():
        for key, _label, _c, _m in _outputs(r["control"]):
            err = 100.0 * float(r[f"{key}_error"])
            rows.append({
                "control": r["control"], "factor": float(r["factor"]),
                "setting": float(r["setting"]), "cost_s": float(r["cost_s"]),
                "output": key, "error_pct": err, "abs_error_pct": abs(err),
                "error_se_pct": 100.0 * float(r[f"{key}_error_se"]),
                "scatter_pct": 100.0 * float(r[f"{key}_scatter"]),
                "n_seeds": int(r["n_seeds"]),
                "reference": bool(float(r["factor"]) == float(r["reference"])),
            })
    return pd.DataFrame(rows, columns=COLUMNS)


def build_figure(errors):
    """errors: the study's fidelity.csv as a DataFrame. Returns (figure, plotted table). Lines
    carry gid "<control>:<output>"."""
    controls = list(dict.fromkeys(errors["control"]))
    ncol = min(3, len(controls))
    nrow = math.ceil(len(controls) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(style.DOUBLE_COLUMN, 0.3 * style.DOUBLE_COLUMN * nrow),
                             squeeze=False, gridspec_kw={"wspace": 0.32, "hspace": 0.55})
    table = plotted_table(errors)
    for ax, control in zip(axes.flat, controls):
        g = errors[errors["control"] == control].sort_values("factor")
        base = g[g["factor"] == 1.0]
        others = g[g["factor"] != g["reference"]]
        for key, label, color, marker in _outputs(control):
            t = others["cost_s"].to_numpy(float)
            err = 100.0 * np.abs(others[f"{key}_error"].to_numpy(float))
            se = 100.0 * others[f"{key}_error_se"].to_numpy(float)
            shown = np.maximum(err, FLOOR)
            ax.errorbar(t, shown, yerr=np.where(np.isfinite(se), se, 0), color=color, marker=marker,
                        ms=3, lw=0.9, capsize=1.5, elinewidth=0.6, label=label,
                        gid=f"{control}:{key}")
            if len(base):
                sc = 100.0 * float(base[f"{key}_scatter"].iloc[0])
                if np.isfinite(sc) and sc > 0:
                    ax.axhline(sc, color=color, lw=0.6, ls=":")
        ref = g[g["factor"] == g["reference"]]
        if len(ref):
            ax.plot(ref["cost_s"], [FLOOR] * len(ref), marker="*", ms=8, color="k", ls="none",
                    clip_on=False, zorder=5)
        for _, r in g.iterrows():
            y = max(100.0 * abs(float(r["strength_pa_error"])), FLOOR)
            ax.annotate(_setting_text(control, r), (float(r["cost_s"]), y), fontsize=5,
                        xytext=(2, 3), textcoords="offset points")
        ax.axhline(5.0, color="k", lw=0.7, ls="--")
        ax.set_xscale("log")
        costs = g["cost_s"].to_numpy(float)
        # under a decade of cost (the study at scale) there is no major tick: name the minor ones
        narrow = np.nanmax(costs) < 10 * np.nanmin(costs)
        ax.xaxis.set_minor_formatter(FormatStrFormatter("%g") if narrow else NullFormatter())
        ax.set_yscale("log")
        ax.set_ylim(FLOOR, 200)
        ax.set_xlabel("cost per run [s]")
        ax.set_ylabel("|error| [%]")
        ax.set_title(TITLES.get(control, control.replace("_", " ")))
    for ax in list(axes.flat)[len(controls):]:
        ax.axis("off")
    legend = {}  # every output drawn in some panel, once
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(lab, h)
    labels, handles = list(legend), list(legend.values())
    spare = len(controls) % ncol != 0  # an empty panel holds the legend
    fig.legend(handles, labels, loc="center" if spare else "lower center", ncol=1 if spare else 4,
               bbox_to_anchor=(0.83, 0.25) if spare else (0.5, 1.0))
    return fig, table


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    fig, table = build_figure(pd.read_csv(argv[1]))
    for p in style.write(fig, table, argv[0]):
        print(p)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        fig, table = build_figure(pd.read_csv(sm.input.errors))
        for p in style.write(fig, table, sm.output.pdf, sm.output.csv):
            log.write(f"wrote {p}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
