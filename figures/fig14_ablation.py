"""Fig. 14: which effect carries the time-step dependence -- the ablation of the time step.

One panel per headline output (consolidation pressure at the target packing, compressive
strength, strain at the peak, broken-bond fraction at the peak): the seed mean of each variant of
the ablation (studies/config.yaml, `ablation`: the profile's physics, then one effect changed at
a time) against the time-step fraction [log], error bars one standard error of the seed mean.
`paper` is the profile's own physics (constant-torque rolling with its rolling spring), drawn
first, in black; a line that stays flat within its error bars is converged in the time step. A
variant that changes only a later stage (the relaxation's damping) has the `paper` pressures.

Table (CSV): one row per plotted point: variant, dt_fraction, output, mean, se, n_seeds,
change_pct (against the variant's finest step), limit, order.

Snakemake script (rule fig14: input.table = tables/ablation.csv), or:
    /usr/bin/python3 figures/fig14_ablation.py OUT.pdf ABLATION.csv
"""
import math
import sys

import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)

import matplotlib.pyplot as plt  # noqa: E402,I100
from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator  # noqa: E402

OUTPUTS = (
    ("consolidation_pressure_pa", "consolidation pressure [MPa]", 1e-6),
    ("strength_pa", "compressive strength [MPa]", 1e-6),
    ("strain_at_peak", "strain at peak [%]", 100.0),
    ("broken_fraction_at_peak", "broken bonds at peak [%]", 100.0),
)
COLORS = ["#000000", "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
          "#17becf"]
COLUMNS = ["variant", "dt_fraction", "output", "mean", "se", "n_seeds", "change_pct", "limit",
           "order"]


def plotted_table(t):
    rows = []
    for _, r in t.iterrows():
        for key, _label, scale in OUTPUTS:
            n = int(r["n_seeds"])
            sd = float(r[f"{key}_scatter"]) * abs(float(r[key]))
            rows.append({
                "variant": r["variant"], "dt_fraction": float(r["dt_fraction"]), "output": key,
                "mean": scale * float(r[key]),
                "se": scale * sd / math.sqrt(n) if n > 1 and math.isfinite(sd) else float("nan"),
                "n_seeds": n, "change_pct": 100.0 * float(r[f"{key}_change"]),
                "limit": scale * float(r[f"{key}_limit"]), "order": float(r[f"{key}_order"]),
            })
    return pd.DataFrame(rows, columns=COLUMNS)


def build(t):
    table = plotted_table(t)
    variants = list(dict.fromkeys(t["variant"]))
    if "paper" in variants:  # the profile's own physics first, in black
        variants.remove("paper")
        variants.insert(0, "paper")
    fractions = sorted(set(table["dt_fraction"].round(6)))
    fig, axes = plt.subplots(2, 2, figsize=(style.DOUBLE_COLUMN, 0.62 * style.DOUBLE_COLUMN))
    for ax, (key, label, _scale) in zip(axes.flat, OUTPUTS):
        for k, v in enumerate(variants):
            d = table[(table["variant"] == v) & (table["output"] == key)].sort_values("dt_fraction")
            ax.errorbar(d["dt_fraction"], d["mean"], yerr=d["se"].fillna(0), marker="o",
                        color=COLORS[k % len(COLORS)], capsize=2, lw=1.6 if v == "paper" else 0.9,
                        label=v.replace("_", " "))
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(FixedLocator(fractions))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xlabel("time step / critical step")
        ax.set_ylabel(label)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig, table


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    fig, table = build(pd.read_csv(argv[1]))
    for p in style.write(fig, table, argv[0]):
        print(p)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        fig, table = build(pd.read_csv(sm.input.table))
        for p in style.write(fig, table, sm.output.pdf, sm.output.csv):
            log.write(f"wrote {p}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
