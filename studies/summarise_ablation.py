"""Tables of the time-step ablation, read from its run files (nothing typed by hand).

ablation_runs.csv, one row per run: variant, factor, seed, the headline outputs and cost of
summarise_fidelity.run_row (consolidation_pressure_pa, strength_pa, strain_at_peak,
broken_fraction_at_peak, dt_fraction, steps, cost_s ...), changes (the variant's scene keys).

ablation.csv, one row per variant and factor (seeds pooled): n_seeds, dt_fraction, cost_s, and
for each output X:
  X, X_scatter            seed mean; seed standard deviation / mean
  X_change, X_change_se   (mean - mean at the variant's finest setting) / that mean, and its
                          standard error from the two settings' seed scatters
  X_limit, X_limit_se, X_order, X_trend, X_converging
                          the variant's limit as the time-step fraction goes to 0
                          (studies/convergence.py: a fit x = x0 + c dt^p over every run of
                          the variant; trend False: no slope beyond two standard errors, the
                          limit is the mean of every run)
  X_error, X_error_se     (mean - limit) / limit and its standard error (the setting's and the
                          limit's, as if independent)

Snakemake script (rule ablation_table), or:
    /usr/bin/python3 studies/summarise_ablation.py RUNS.csv TABLE.csv ROWS.json
with ROWS.json a list of {variant, factor, seed, run, changes}.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "figures"))
sys.path.insert(0, str(_HERE))

import convergence  # noqa: E402
import summarise_fidelity  # noqa: E402
from runs import Run  # noqa: E402

OUTPUTS = summarise_fidelity.OUTPUTS


def run_rows(rows):
    out = []
    for r in rows:
        row = summarise_fidelity.run_row(Run(r["run"]), "ablation", r["factor"], r["seed"], 0.0)
        row.pop("control")
        row.pop("reference")
        row.pop("setting")
        row = {"variant": r["variant"], **row,
               "changes": "; ".join(f"{k}={v}" for k, v in (r.get("changes") or {}).items())}
        out.append(row)
    return pd.DataFrame(out)


def table(runs):
    rows = []
    for variant, gv in runs.groupby("variant", sort=False):
        finest = gv[gv["factor"] == gv["factor"].min()]
        fits = {x: convergence.fit_limit(gv["dt_fraction"], gv[x]) for x in OUTPUTS}
        for factor, g in gv.groupby("factor", sort=False):
            row = {"variant": variant, "factor": float(factor), "n_seeds": len(g),
                   "dt_fraction": g["dt_fraction"].mean(), "cost_s": g["cost_s"].mean(),
                   "changes": g["changes"].iloc[0]}
            for x in OUTPUTS:
                m, sd = g[x].mean(), g[x].std(ddof=1) if len(g) > 1 else math.nan
                fm = finest[x].mean()
                sdf = finest[x].std(ddof=1) if len(finest) > 1 else math.nan
                row[x] = m
                row[f"{x}_scatter"] = sd / abs(m) if m else math.nan
                row[f"{x}_change"] = (m - fm) / fm if fm else math.nan
                row[f"{x}_change_se"] = (math.sqrt(sd**2 / len(g) + sdf**2 / len(finest)) / abs(fm)
                                         if fm else math.nan)
                if float(factor) == float(finest["factor"].iloc[0]):
                    row[f"{x}_change_se"] = 0.0
                f = fits[x]
                row[f"{x}_limit"] = f["limit"]
                row[f"{x}_limit_se"] = f["limit_se"]
                row[f"{x}_order"] = f["order"]
                row[f"{x}_trend"] = f["trend"]
                row[f"{x}_converging"] = f["converging"]
                lim = f["limit"]
                row[f"{x}_error"] = (m - lim) / lim if lim else math.nan
                row[f"{x}_error_se"] = (math.sqrt(sd**2 / len(g) + f["limit_se"] ** 2) / abs(lim)
                                        if lim else math.nan)
            rows.append(row)
    return pd.DataFrame(rows).sort_values(["variant", "factor"], kind="stable")


def write(runs_csv, table_csv, rows):
    runs = run_rows(rows)
    t = table(runs)
    for path, df in ((runs_csv, runs), (table_csv, t)):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(str(path) + ".tmp")
        df.to_csv(tmp, index=False, float_format="%.6g")
        tmp.replace(path)
    return runs, t


def summary(t):
    cols = ["variant", "dt_fraction", "n_seeds"] + [f"{x}_change" for x in OUTPUTS[:2]]
    return t[cols].to_string(index=False)


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    rows = json.loads(Path(argv[2]).read_text())
    _runs, t = write(argv[0], argv[1], rows)
    print(summary(t))


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        _runs, t = write(sm.output.runs, sm.output.table, sm.params.rows)
        log.write(summary(t) + "\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
