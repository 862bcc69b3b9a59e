"""Fig. 11: compressive strength of case 1 against the bond parameters.

(a) compressive strength (peak axial stress, MPa) against the bond radius multiplier lambda,
(b) against the bond strength sigma_b (MPa); filled circles joined in order of the value. Below
each, a small panel sharing its horizontal axis shows the axial strain at the peak (%, open
squares), which the paper finds hardly changes with lambda.

The points are the sweeps' runs (each continues the same saved compaction of case 1 with its own
bonds and unconfined compression); a point's value is read from its run's scene (keys
bonds.radius_multiplier and bonds.strength unless given otherwise), its strength and peak strain
are the solver's peak, tracked at every step (compress stage attributes `strength`,
`strain_at_peak`), of stress = punch force / the compact's section at the start of the
compression (figures/bonds.py: the die-area stress times the area ratio) against strain = punch
displacement / compact height at the start of the compression -- the same numbers as the sweep
tables.

Table (CSV): one row per point: panel ("a" or "b"), sweep, key, value, value_plotted (the value
in the axis unit: lambda, or sigma_b in MPa), strength_mpa, strain_at_peak, strain_at_peak_pct.

Snakemake script (rule fig11: input.lam and input.sigma_b the two lists of runs, params.lam_key
and params.sigma_b_key the scene keys), or:
    /usr/bin/python3 figures/fig11_sweep_strength.py OUT.pdf --lambda RUN.h5 [RUN.h5 ...] \
        --sigma-b RUN.h5 [RUN.h5 ...] [--lambda-key bonds.radius_multiplier] \
        [--sigma-b-key bonds.strength]
"""
import sys

import numpy as np
import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from bonds import strength
from fig10_sweep_curves import LAMBDA_KEY, SIGMA_B_KEY, parse_args, scene_value
from runs import Run

import matplotlib.pyplot as plt  # noqa: E402,I100

COLUMNS = ["panel", "sweep", "key", "value", "value_plotted", "strength_mpa", "strain_at_peak",
           "strain_at_peak_pct"]
# (panel, sweep name, axis label, divisor of the value for the axis)
PANELS = (("a", "lambda", "bond radius multiplier $\\lambda$", 1.0),
          ("b", "sigma_b", "bond strength $\\sigma_b$ [MPa]", 1e6))


def sweep_table(runs, panel, sweep, key, divisor):
    rows = []
    for run in runs:
        value = scene_value(run, key)
        peak, strain_at_peak = strength(run)
        rows.append({"panel": panel, "sweep": sweep, "key": key, "value": value,
                     "value_plotted": value / divisor, "strength_mpa": peak / 1e6,
                     "strain_at_peak": strain_at_peak,
                     "strain_at_peak_pct": 100.0 * strain_at_peak})
    table = pd.DataFrame(rows, columns=COLUMNS)
    return table.sort_values("value", kind="stable").reset_index(drop=True)


def build_figure(lambda_runs, sigma_b_runs, lambda_key=LAMBDA_KEY, sigma_b_key=SIGMA_B_KEY):
    """Two lists of Run objects; returns (figure, table of everything plotted). The strength line
    of a sweep carries gid "<sweep>:strength", its peak-strain line "<sweep>:strain_at_peak"."""
    fig, axes = plt.subplots(2, 2, figsize=(style.DOUBLE_COLUMN, 0.5 * style.DOUBLE_COLUMN),
                             sharex="col", gridspec_kw={"height_ratios": [2.2, 1], "wspace": 0.3,
                                                        "hspace": 0.08})
    tables = []
    for col, ((panel, sweep, xlabel, divisor), runs, key) in enumerate(
            zip(PANELS, (lambda_runs, sigma_b_runs), (lambda_key, sigma_b_key))):
        top, bottom = axes[0, col], axes[1, col]
        t = sweep_table(runs, panel, sweep, key, divisor)
        ok = t.dropna(subset=["strength_mpa"])
        (line,) = top.plot(ok["value_plotted"], ok["strength_mpa"], "o-", color="#1f77b4")
        line.set_gid(f"{sweep}:strength")
        ok = t.dropna(subset=["strain_at_peak_pct"])
        (line,) = bottom.plot(ok["value_plotted"], ok["strain_at_peak_pct"], "s--", color="0.3",
                              mfc="none", lw=0.8)
        line.set_gid(f"{sweep}:strain_at_peak")
        top.set_ylabel("compressive strength [MPa]")
        top.set_ylim(bottom=0, top=1.15 * float(np.nanmax(t["strength_mpa"])) if len(t) else None)
        top.tick_params(labelbottom=False)
        bottom.set_xlabel(xlabel)
        bottom.set_ylabel("peak strain [%]")
        top_pct = float(np.nanmax(t["strain_at_peak_pct"])) if len(t) else 1.0
        bottom.set_ylim(0, 1.3 * top_pct if np.isfinite(top_pct) and top_pct > 0 else 1.0)
        if len(t):
            x = t["value_plotted"].to_numpy(dtype=float)
            pad = 0.08 * (x.max() - x.min()) if x.max() > x.min() else 0.1 * abs(x.max()) or 1.0
            bottom.set_xlim(x.min() - pad, x.max() + pad)
        top.text(-0.16, 1.03, f"({panel})", transform=top.transAxes, fontweight="bold")
        tables.append(t)
    fig.align_ylabels(axes[:, 0])
    fig.align_ylabels(axes[:, 1])
    return fig, pd.concat(tables, ignore_index=True).reindex(columns=COLUMNS)


def main(argv):
    if not argv:
        sys.exit(__doc__)
    args = parse_args(argv)
    fig, table = build_figure([Run(p, case="1") for p in args.lam],
                              [Run(p, case="1") for p in args.sigma_b],
                              args.lambda_key, args.sigma_b_key)
    for path in style.write(fig, table, args.out):
        print(path)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        fig, table = build_figure([Run(p, case="1") for p in sm.input.lam],
                                  [Run(p, case="1") for p in sm.input.sigma_b],
                                  sm.params.lam_key, sm.params.sigma_b_key)
        for path in style.write(fig, table, sm.output.pdf, sm.output.csv):
            log.write(f"wrote {path}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
