"""Fig. 8: broken bonds of the compact of case 1 at the strains of Fig. 7.

Grouped bars at each strain snapshot of the unconfined compression (the paper's 1.1, 2.51, 4.56
and 6.13 %; those the run holds; a group taken at one of the published stages,
studies/published.py, carries its letter A-D above it and the title says so): the number of
bonds broken in tension, in shear and in total up to that strain (breaks of the break log
/bonds/breaks with strain <= the strain the snapshot was taken at). The right axis reads the same bars as a fraction of the bonds created in the bond
stage (/bonds attribute `created`).

Table (CSV), one row per strain: snapshot, published_stage (A-D, empty if none), strain,
strain_pct, broken_tension, broken_shear, broken_total, bonds_created, fraction_tension,
fraction_shear, fraction_total.

Snakemake script (rule fig08), or:
    /usr/bin/python3 figures/fig08_broken_bonds.py OUT.pdf RUN_OF_CASE1.h5
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from bonds import COMPRESS, bonds_created, breaks, count_breaks, stage_letters, strain_snapshots
from runs import single_run_script

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "studies"))
import published  # noqa: E402 (the paper's values and their source)

PUBLISHED_NOTE = published.FAILURE_STAGES_NOTE

MAX_STRAINS = 4
SERIES = (("tension", "#d62728"), ("shear", "#1f77b4"), ("total", "0.35"))


def counts(run):
    """Table of the broken bonds at the strain snapshots (columns as in the module docstring)."""
    log = breaks(run.path)
    created = bonds_created(run.path)
    rows = []
    snapshots = strain_snapshots(run, COMPRESS)[:MAX_STRAINS]
    letters = stage_letters(snapshots, published.FAILURE_STAGES)
    for label, strain in snapshots:
        tension, shear = count_breaks(log, strain)
        total = tension + shear
        frac = (lambda k: k / created) if created else (lambda k: np.nan)
        rows.append({"snapshot": label, "published_stage": letters.get(label, ""),
                     "strain": strain, "strain_pct": 100.0 * strain,
                     "broken_tension": tension, "broken_shear": shear, "broken_total": total,
                     "bonds_created": created, "fraction_tension": frac(tension),
                     "fraction_shear": frac(shear), "fraction_total": frac(total)})
    cols = ["snapshot", "published_stage", "strain", "strain_pct", "broken_tension",
            "broken_shear", "broken_total", "bonds_created", "fraction_tension", "fraction_shear",
            "fraction_total"]
    return pd.DataFrame(rows, columns=cols)


def build_figure(run):
    """run: the Run of case 1; returns (figure, table). The bars of a series form one
    BarContainer labelled "tension", "shear" or "total"."""
    table = counts(run)
    created = int(table["bonds_created"].iloc[0]) if not table.empty else bonds_created(run.path)
    fig, ax = style.figure()
    x = np.arange(len(table))
    width = 0.8 / len(SERIES)
    for k, (name, color) in enumerate(SERIES):
        ax.bar(x + (k - 1) * width, table[f"broken_{name}"].to_numpy(), width, color=color,
               label=name)
    ax.set_xticks(x, [f"{s:.2f}" for s in table["strain_pct"]])
    ax.set_xlabel("axial strain [%]")
    ax.set_ylabel("number of broken bonds")
    ax.set_xlim(-0.6, max(len(table), 1) - 0.4)
    top = float(table["broken_total"].max()) if not table.empty else 0.0
    ax.set_ylim(0, max(1.0, 1.15 * top))
    stages = [str(s) if isinstance(s, str) else "" for s in table["published_stage"]]
    for k, letter in enumerate(stages):
        if letter:
            ax.text(x[k], 1.0, letter, transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontweight="bold", gid="published_stage")
    if any(stages):
        ax.set_title(PUBLISHED_NOTE, fontsize=7, pad=12)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="upper left", title=f"{created} bonds created")
    if created:
        ax.tick_params(axis="y", right=False)  # the right axis is the fraction
        sec = ax.secondary_yaxis("right", functions=(lambda n: 100.0 * n / created,
                                                     lambda f: f * created / 100.0))
        sec.set_ylabel("broken fraction of the bonds [%]")
        sec.tick_params(direction="in")
    return fig, table


if "snakemake" in globals():
    single_run_script(build_figure, __doc__, sm=snakemake)  # noqa: F821 (injected by Snakemake)
elif __name__ == "__main__":
    single_run_script(build_figure, __doc__, argv=sys.argv[1:])
