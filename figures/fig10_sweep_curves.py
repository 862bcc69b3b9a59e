"""Fig. 10: unconfined compression of case 1 with other bond parameters.

(a) axial stress against axial strain for every point of the bond-radius-multiplier sweep
(lambda = R_b / R_c), (b) the same for every point of the bond-strength sweep (sigma_b); one line
per point, labelled with its value and coloured from low (light) to high (dark); an open circle
marks each point's peak (its compressive strength).

Every point continues the same saved compaction of case 1 (fill, die compaction, unloading,
relaxation) with its own bonds and unconfined compression. A point's value is read from its run's
scene (keys bonds.radius_multiplier and bonds.strength unless given otherwise). Stress = punch
force / the compact's section at the start of the compression (figures/bonds.py: the solver's
die-area stress times the area ratio), strain = punch displacement / compact height at the start
of the compression; the curve is the stored one (every `output.every` steps), the peak the
solver's, tracked at every step.

Table (CSV): one row per stored sample: panel ("a" or "b"), sweep, key, value, strain, strain_pct,
stress_mpa; then one row per point with the peak (panel, sweep, key, value, strength_mpa,
strain_at_peak; the curve columns empty).

Snakemake script (rule fig10: input.lam and input.sigma_b the two lists of runs, params.lam_key
and params.sigma_b_key the scene keys), or:
    /usr/bin/python3 figures/fig10_sweep_curves.py OUT.pdf --lambda RUN.h5 [RUN.h5 ...] \
        --sigma-b RUN.h5 [RUN.h5 ...] [--lambda-key bonds.radius_multiplier] \
        [--sigma-b-key bonds.strength]
"""
import argparse
import sys

import numpy as np
import pandas as pd

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from bonds import compression_curve, strength
from runs import Run

import matplotlib.pyplot as plt  # noqa: E402,I100

LAMBDA_KEY = "bonds.radius_multiplier"
SIGMA_B_KEY = "bonds.strength"
COLUMNS = ["panel", "sweep", "key", "value", "strain", "strain_pct", "stress_mpa", "strength_mpa",
           "strain_at_peak"]
# (panel, sweep name, axis/legend symbol, unit divisor, unit shown)
PANELS = (("a", "lambda", "$\\lambda$", 1.0, ""), ("b", "sigma_b", "$\\sigma_b$", 1e6, " MPa"))


def scene_value(run, key):
    """Value of a dotted scene key (e.g. bonds.strength) in a run's scene, as float."""
    node = run.scene
    for part in key.split("."):
        node = node[part]
    return float(node)


def point_label(symbol, value, divisor, unit):
    return f"{symbol} = {value / divisor:g}{unit}"


def sweep_tables(runs, sweep, key, panel):
    """(curves, peaks) DataFrames of one sweep's runs, by increasing value."""
    curves, peaks = [], []
    for run in runs:
        value = scene_value(run, key)
        strain, stress = compression_curve(run)
        peak, strain_at_peak = strength(run)
        curves.append(pd.DataFrame({"panel": panel, "sweep": sweep, "key": key, "value": value,
                                    "strain": strain, "strain_pct": 100.0 * strain,
                                    "stress_mpa": stress / 1e6}))
        peaks.append({"panel": panel, "sweep": sweep, "key": key, "value": value,
                      "strength_mpa": peak / 1e6, "strain_at_peak": strain_at_peak})
    order = np.argsort([p["value"] for p in peaks], kind="stable")
    return [curves[k] for k in order], [peaks[k] for k in order]


def build_figure(lambda_runs, sigma_b_runs, lambda_key=LAMBDA_KEY, sigma_b_key=SIGMA_B_KEY):
    """Two lists of Run objects; returns (figure, table of everything plotted). The line and peak
    marker of a point carry gid "<sweep>:<value %g>"."""
    fig, axes = plt.subplots(1, 2, figsize=(style.DOUBLE_COLUMN, 0.4 * style.DOUBLE_COLUMN),
                             gridspec_kw={"wspace": 0.3})
    tables = []
    for ax, (panel, sweep, symbol, divisor, unit), runs, key in zip(
            axes, PANELS, (lambda_runs, sigma_b_runs), (lambda_key, sigma_b_key)):
        curves, peaks = sweep_tables(runs, sweep, key, panel)
        cmap = plt.get_cmap("viridis")
        n = len(curves)
        for k, (curve, peak) in enumerate(zip(curves, peaks)):
            # Light (low value) to dark (high value); the yellow end of viridis is left out.
            color = cmap(0.8 * (1.0 - k / (n - 1))) if n > 1 else cmap(0.4)
            gid = f"{sweep}:{peak['value']:g}"
            if not curve.empty:
                (line,) = ax.plot(curve["strain_pct"], curve["stress_mpa"], color=color,
                                  label=point_label(symbol, peak["value"], divisor, unit))
                line.set_gid(gid)
            if np.isfinite(peak["strength_mpa"]):
                marker = ax.scatter([100.0 * peak["strain_at_peak"]], [peak["strength_mpa"]], s=18,
                                    facecolors="none", edgecolors=color, zorder=3)
                marker.set_gid(gid)
        ax.set_xlabel("axial strain [%]")
        ax.set_ylabel("axial stress [MPa]")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        if ax.get_lines():
            ax.legend(loc="upper left")  # the curves rise to the right: the corner is free
        ax.text(-0.16, 1.02, f"({panel})", transform=ax.transAxes, fontweight="bold")
        tables.extend(curves)
        tables.append(pd.DataFrame(peaks, columns=COLUMNS))
    table = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=COLUMNS)
    return fig, table.reindex(columns=COLUMNS)


def parse_args(argv):
    p = argparse.ArgumentParser(description="Fig. 10: stress-strain curves of the bond sweeps.")
    p.add_argument("out", help="output PDF (PNG and CSV are written beside it)")
    p.add_argument("--lambda", dest="lam", nargs="+", required=True, metavar="RUN.h5",
                   help="runs of the bond radius multiplier sweep")
    p.add_argument("--sigma-b", dest="sigma_b", nargs="+", required=True, metavar="RUN.h5",
                   help="runs of the bond strength sweep")
    p.add_argument("--lambda-key", default=LAMBDA_KEY)
    p.add_argument("--sigma-b-key", default=SIGMA_B_KEY)
    return p.parse_args(argv)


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
