"""Per-case table of the die compaction, read from the run files (nothing typed by hand).

Columns, one row per case:
  case, target_packing               the case row's prescribed packing (scene of the run)
  packing_reached                    mean packing of the compact stage's last sample
  consolidation_pressure_pa          upper-punch force / (pi D^2/4) at that sample
  upper_punch_force_n                upper-punch axial force at that sample
  inertial_number_max, energy_ratio_max
                                     maxima over the compact stage after the first 10 % of the
                                     punch travel (samples with top_z <= z_0 - 0.1 (z_0 - z_end)):
                                     the start, where the punch meets a loose bed that carries
                                     almost no stress, is left out because both ratios diverge
                                     there (I ~ p^-1/2, elastic energy -> 0). Samples where a ratio
                                     is undefined (NaN: no punch pressure) are skipped.
  inertial_number_at_target, energy_ratio_at_target
                                     the same ratios at the last compact sample
  packing_after_unloading            mean packing of the unload stage's last sample
  punch_velocity_m_s, mass_scaling   of the compact stage (stage attributes)
  particles                          particle count of the run
  wall_time_<stage>_s                stage attribute wall_time_s of every stage
  wall_time_total_s                  the run's wall_time_s

The inertial number is the solver's: (|v_punch|/gap) d_mean sqrt(rho s / p_top), with the
mass-scaling factor s; the energy ratio is kinetic / elastic contact energy.

Snakemake script (rule compaction_table), or:
    /usr/bin/python3 studies/summarise_compaction.py OUT.csv RUN1.h5 [RUN2.h5 ...]
where a run's case is read from its case<N> directory, else from its position (first = case 1).
"""
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "figures"))

from runs import Run  # noqa: E402

SKIP_TRAVEL = 0.10  # fraction of the compaction's punch travel left out of the maxima


def _max(values):
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else float("nan")


def summarise(run):
    """One row (dict) of the table for a Run."""
    ts = run.timeseries["compact"]
    last = ts.iloc[-1]
    z0, z_end = float(ts["top_z"].iloc[0]), float(last["top_z"])
    late = ts[ts["top_z"] <= z0 - SKIP_TRAVEL * (z0 - z_end)]
    compact_attrs = run.stage_attrs("compact")
    row = {
        "case": run.case,
        "target_packing": run.target_packing,
        "packing_reached": float(last["packing"]),
        "consolidation_pressure_pa": float(last["pressure_top"]),
        "upper_punch_force_n": float(last["force_top"]),
        "inertial_number_max": _max(late["inertial_number"]),
        "energy_ratio_max": _max(late["energy_ratio"]),
        "inertial_number_at_target": float(last["inertial_number"]),
        "energy_ratio_at_target": float(last["energy_ratio"]),
        "packing_after_unloading": (
            float(run.timeseries["unload"]["packing"].iloc[-1])
            if "unload" in run.timeseries else float("nan")
        ),
        "punch_velocity_m_s": float(compact_attrs["punch_velocity"]),
        "mass_scaling": float(compact_attrs["mass_scaling"]),
        "particles": int(float(run.attrs["particles"])),
    }
    for stage in run.stages:
        row[f"wall_time_{stage}_s"] = float(run.stage_attrs(stage)["wall_time_s"])
    row["wall_time_total_s"] = float(run.attrs["wall_time_s"])
    return row


def table(runs, row=summarise):
    return pd.DataFrame([row(r) for r in runs])


def write(out_csv, runs, row=summarise):
    """One row per run (row: a summarise function of a Run) to out_csv; shared by the per-case
    tables (this one, summarise_strength.py)."""
    out = Path(out_csv)
    out.parent.mkdir(parents=True, exist_ok=True)
    t = table(runs, row)
    tmp = out.with_name(out.name + ".tmp")  # renamed when complete
    t.to_csv(tmp, index=False, float_format="%.6g")
    os.replace(tmp, out)
    return out, t


def main(argv, row=summarise, doc=__doc__):
    if len(argv) < 2:
        sys.exit(doc)
    runs = [Run(p) for p in argv[1:]]
    for i, run in enumerate(runs, start=1):
        if run.case is None:
            run.case = str(i)
    out, t = write(argv[0], runs, row)
    print(t.to_string(index=False))
    print(out)


def run_from_snakemake(sm, row=summarise):
    with open(sm.log[0], "w") as log:
        runs = [Run(p, case=c) for p, c in zip(sm.input, sm.params.cases)]
        out, t = write(sm.output.csv, runs, row)
        log.write(t.to_string(index=False) + "\n")
        log.write(f"wrote {out}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
