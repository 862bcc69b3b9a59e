"""Per-case table of the unconfined compression, read from the run files (nothing typed by hand).

Columns, one row per case:
  case, target_packing               the case row's prescribed packing (scene of the run)
  consolidation_pressure_pa          upper-punch pressure at the end of the die compaction
  packing_bonded                     mean packing (punch gap, die area) when the bonds were made
  bonds_created, bonds_per_particle  from the bond stage; radius_reading, bond_radius_mean_m
  strength_pa, strain_at_peak        peak of stress = punch force / the compact's initial
                                     cross-section against strain = punch displacement /
                                     initial compact height, tracked at every step (the study's
                                     definition, STUDY.md; figures/bonds.py strength())
  strength_die_area_pa               the same peak over the die area pi D^2/4 (the solver's
                                     compress stage attribute `strength`)
  compact_radius_m                   the compact's radius at the start of the compression: D/2
                                     times its radial spring-back (figures/bonds.py
                                     compact_radius(): 90th percentile of the centres' distance
                                     from the axis, at the start of the compression over in the
                                     die); compact_reach_m: the solver's largest reach
                                     (compress stage attribute compact_radius), for reference
  cross_section_compact_m2, cross_section_die_m2
                                     pi compact_radius^2 and pi D^2/4
  area_ratio                         cross_section_die_m2 / cross_section_compact_m2 =
                                     strength_pa / strength_die_area_pa
  broken_tension_at_peak, broken_shear_at_peak
                                     bonds broken up to the peak strain, by mode
  broken_fraction_at_peak            (tension + shear) / bonds_created at the peak
  broken_tension_end, broken_shear_end, broken_fraction_end
                                     the same at the final strain
  shear_share_at_peak                shear / (tension + shear) at the peak (NaN if none broke)
  strain_rate_per_s, final_strain    of the compress stage
  wall_time_relax_s, wall_time_compress_s, wall_time_total_s

Snakemake script (rule strength_table), or:
    /usr/bin/python3 studies/summarise_strength.py OUT.csv RUN1.h5 [RUN2.h5 ...]
where a run's case is read from its case<N> directory, else from its position (first = case 1).
"""
import math
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "figures"))
sys.path.insert(0, str(_HERE))

import summarise_compaction  # noqa: E402 (its per-case table plumbing)
from bonds import area_ratio, compact_radius, strength  # noqa: E402
from runs import _text  # noqa: E402


def _breaks(path):
    with h5py.File(path, "r") as f:
        if "bonds" not in f:
            raise ValueError(f"{path}: no /bonds group: the run has no bonds (bonds.model: off?)")
        g = f["bonds"]
        attrs = {k: _text(v) for k, v in g.attrs.items()}
        br = g["breaks"]
        table = pd.DataFrame({k: br[k][()] for k in ("strain", "mode", "angle_deg")})
    return attrs, table


def summarise(run):
    """One row (dict) of the table for a Run with a compress stage."""
    if "compress" not in run.timeseries:
        raise ValueError(f"{run.path}: no compress stage (stages: {run.stages})")
    attrs = run.stage_attrs("compress")
    bond_attrs, breaks = _breaks(run.path)
    created = float(bond_attrs["created"])
    ratio = area_ratio(run)  # raises, naming the file, when the compact's section is unknown
    strength_pa, peak = strength(run)
    upto = breaks[breaks["strain"] <= peak]
    t_peak, s_peak = int((upto["mode"] == 1).sum()), int((upto["mode"] == 2).sum())
    t_end, s_end = int((breaks["mode"] == 1).sum()), int((breaks["mode"] == 2).sum())
    bond_ts = run.timeseries.get("bond")
    row = {
        "case": run.case,
        "target_packing": run.target_packing,
        "consolidation_pressure_pa": float(run.timeseries["compact"]["pressure_top"].iloc[-1]),
        "packing_bonded": float(bond_ts["packing"].iloc[-1]) if bond_ts is not None else np.nan,
        "bonds_created": int(created),
        "bonds_per_particle": float(bond_attrs["bonds_per_particle"]),
        "radius_reading": bond_attrs["radius_reading"],
        "bond_radius_mean_m": float(bond_attrs["radius_mean"]),
        "strength_pa": strength_pa,
        "strain_at_peak": peak,
        "strength_die_area_pa": float(attrs["strength"]),
        "compact_radius_m": compact_radius(run)[0],
        "compact_reach_m": float(attrs["compact_radius"]),
        "cross_section_compact_m2": math.pi * compact_radius(run)[0] ** 2,
        "cross_section_die_m2": float(attrs["cross_section"]),
        "area_ratio": ratio,
        "broken_tension_at_peak": t_peak,
        "broken_shear_at_peak": s_peak,
        "broken_fraction_at_peak": (t_peak + s_peak) / created if created else np.nan,
        "broken_tension_end": t_end,
        "broken_shear_end": s_end,
        "broken_fraction_end": (t_end + s_end) / created if created else np.nan,
        "shear_share_at_peak": s_peak / (t_peak + s_peak) if t_peak + s_peak else np.nan,
        "strain_rate_per_s": float(attrs["strain_rate"]),
        "final_strain": float(attrs["final_strain"]),
        "wall_time_relax_s": float(run.stage_attrs("relax").get("wall_time_s", np.nan)),
        "wall_time_compress_s": float(attrs["wall_time_s"]),
        "wall_time_total_s": float(run.attrs["wall_time_s"]),
    }
    return row


if "snakemake" in globals():
    summarise_compaction.run_from_snakemake(snakemake, row=summarise)  # noqa: F821
elif __name__ == "__main__":
    summarise_compaction.main(sys.argv[1:], row=summarise, doc=__doc__)
