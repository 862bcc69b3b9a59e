"""Reproduced vs reported: every value and claim of He et al. (2015) against what the runs give.

Read from the result tables (nothing typed by hand but the published values, which live in
studies/published.py with their source):
  compaction.csv            consolidation pressure and packing reached per case (Table 2)
  strength.csv              peak strain, shear share of the broken bonds at the peak per case;
                            strength vs consolidation pressure (Fig. 6)
  sweep_<name>.csv          the bond sweeps: the one over bonds.radius_multiplier (lambda) and the
                            one over bonds.strength (sigma_b), told apart by their `key` column
  fig03_compaction.csv      the packing at stages A-D of case 1 (rows with series A, B, C, D)
  fig08_broken_bonds.csv    the strain of the snapshots A-D of the unconfined compression and the
                            bonds broken by then, by mode
  fidelity.csv (optional)   the accuracy-cost study: the seed scatter (std/mean) of the headline
                            outputs at the profile's own setting (factor 1), and the die-size
                            control's error at factor 1

Columns of reported.csv, one row per published quantity or claim:
  id            a stable name of the row (e.g. table2_case1_pressure)
  quantity      what is compared, in words
  source        where the paper reports it
  unit          of published, ours, scatter, difference, tolerance ("MPa", "%", "" for a pure
                number)
  published     the published value (NaN for a claim without a number); published_text: the
                same as text, or the claim
  ours          our measured value: the mean over seeds where a table has several (a `seed`
                column), else the one run's value
  n_seeds       number of runs behind `ours`
  scatter       one standard deviation of `ours` between seeds (or of the test statistic), in
                `unit`; NaN where none is known
  scatter_source
                where the scatter comes from: "N seeds" (std of the seeds here), "seed scatter of
                profile P (fidelity.csv, N seeds)" (the accuracy-cost study's relative scatter
                applied to this value), "binomial, N broken bonds", "prescribed input", or
                "one seed" (none known)
  difference    ours - published (NaN for a claim)
  tolerance     the band of the verdict: max(2 x scatter, half a unit of the published value's
                last digit)
  test          the criterion of the verdict, in words
  verdict       "agrees within scatter" when |difference| <= tolerance, "differs" otherwise;
                "one seed" when no scatter is known; for claims the words of their test
  from          the table and column(s) `ours` is read from

Snakemake script (rule reported_table), or:
    /usr/bin/python3 studies/summarise_reported.py OUT.csv --compaction C.csv --strength S.csv \\
        --sweep SWEEP.csv [--sweep SWEEP.csv ...] --stages FIG03.csv --failure FIG08.csv \\
        [--scatter FIDELITY.csv [--scatter-profile NAME]]
"""
import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))

import published as P  # noqa: E402

LAMBDA_KEY = "bonds.radius_multiplier"
SIGMA_B_KEY = "bonds.strength"
COLUMNS = ["id", "quantity", "source", "unit", "published", "published_text", "ours", "n_seeds",
           "scatter", "scatter_source", "difference", "tolerance", "test", "verdict", "from"]
# Half a unit of the last digit the paper prints, per kind of value (its own rounding).
RESOLUTION = {"pressure_mpa": 0.005, "packing": 0.0005, "strain_pct_2": 0.005,
              "strain_pct_1": 0.05, "peak_strain_pct": 0.5}
AGREES, DIFFERS, ONE_SEED = "agrees within scatter", "differs", "one seed"
PRESCRIBED = "prescribed input"  # scatter source of a value the run is set to reach


class InputError(ValueError):
    """A table that is missing, empty or lacks a column the comparison needs."""


def read_table(path, columns, what):
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file (the {what} table)")
    try:
        t = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError) as e:
        raise InputError(f"{path}: not a readable CSV ({e})") from None
    missing = [c for c in columns if c not in t.columns]
    if missing:
        raise InputError(f"{path}: column(s) {', '.join(missing)} missing (the {what} table)")
    if t.empty:
        raise InputError(f"{path}: no rows (the {what} table)")
    return t


# ---- the seed scatter ------------------------------------------------------------------------

def scatter_table(path, profile=None):
    """{output: relative seed scatter} of the profile's own setting (factor 1, several seeds) in
    an accuracy-cost table, plus "_n_seeds", "_source" and the die-size control's error ("_die");
    {} without a path, no scatters when the study ran one seed."""
    if path is None:
        return {}
    t = read_table(path, ["control", "factor", "n_seeds"], "accuracy-cost (fidelity.csv)")
    base = t[(np.isclose(t["factor"].astype(float), 1.0)) & (t["n_seeds"] > 1)]
    out = {"_n_seeds": int(t["n_seeds"].max())}
    if not base.empty:  # a study of one seed measured no scatter: the rows say "one seed"
        row = base.iloc[0]
        out["_n_seeds"] = int(row["n_seeds"])
        for col in t.columns:
            if col.endswith("_scatter"):
                out[col[: -len("_scatter")]] = float(row[col])
        where = f" of profile {profile}" if profile else ""
        out["_source"] = f"seed scatter{where} (fidelity.csv, {out['_n_seeds']} seeds)"
    die = t[t["control"] == "particle_count"]
    if not die.empty and "consolidation_pressure_pa_error" in die.columns:
        at1 = die[np.isclose(die["factor"].astype(float), 1.0)]
        ref = die[np.isclose(die["factor"].astype(float), die["reference"].astype(float))]
        if not at1.empty and not ref.empty and "die_over_d" in die.columns:
            out["_die"] = {
                "error": float(at1["consolidation_pressure_pa_error"].iloc[0]),
                "error_se": float(at1.get("consolidation_pressure_pa_error_se",
                                          pd.Series([np.nan])).iloc[0]),
                "d_from": float(at1["die_over_d"].iloc[0]),
                "d_to": float(ref["die_over_d"].iloc[0]),
            }
    return out


def value_and_scatter(values, output, scatter, factor=1.0):
    """(mean, scatter, n, source) of a quantity: the seeds' std when there are several, else the
    accuracy-cost study's relative scatter of `output` times the value, else NaN ("one seed")."""
    v = np.asarray(values, float) * factor
    v = v[np.isfinite(v)]
    if v.size == 0:
        return np.nan, np.nan, 0, "no value"
    mean = float(v.mean())
    if v.size > 1:
        return mean, float(v.std(ddof=1)), int(v.size), f"{v.size} seeds"
    if output in scatter:
        return mean, abs(mean) * scatter[output], 1, scatter["_source"]
    return mean, np.nan, 1, ONE_SEED


def per_case(table, case, column):
    """Values of `column` for `case` (one per seed if the table has a seed column)."""
    rows = table[table["case"].astype(str) == str(case)]
    return rows[column].to_numpy(dtype=float)


def compare(rid, quantity, source, unit, published, ours, scatter, n, scatter_source, resolution,
            origin, published_text=None):
    diff = ours - published
    tol = max(2.0 * scatter if math.isfinite(scatter) else 0.0, resolution)
    if not math.isfinite(ours):
        verdict = "no value"
    elif scatter_source == PRESCRIBED:  # a value the run is set to reach: a check of the input
        verdict = "agrees (prescribed input)" if abs(diff) <= tol else DIFFERS
    elif not math.isfinite(scatter):
        verdict = ONE_SEED
    else:
        verdict = AGREES if abs(diff) <= tol else DIFFERS
    return {"id": rid, "quantity": quantity, "source": source, "unit": unit,
            "published": published,
            "published_text": published_text if published_text is not None else f"{published:g}",
            "ours": ours, "n_seeds": n, "scatter": scatter, "scatter_source": scatter_source,
            "difference": diff, "tolerance": tol,
            "test": "|ours - published| <= max(2 scatter, half the published last digit)",
            "verdict": verdict, "from": origin}


def claim(rid, quantity, source, unit, published_text, ours, scatter, n, scatter_source, test,
          verdict, origin, tolerance=np.nan):
    return {"id": rid, "quantity": quantity, "source": source, "unit": unit, "published": np.nan,
            "published_text": published_text, "ours": ours, "n_seeds": n, "scatter": scatter,
            "scatter_source": scatter_source, "difference": np.nan, "tolerance": tolerance,
            "test": test, "verdict": verdict, "from": origin}


# ---- fits ----------------------------------------------------------------------------------------

def linear_fit(x, y):
    """(slope, intercept, R^2, residuals) of a least-squares straight line."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss if ss > 0 else np.nan
    return float(slope), float(intercept), r2, resid


def linear_claim(rid, quantity, source, x, y, rel_scatter, scatter_source, origin):
    """A claim "y grows (about) linearly with x": R^2 of the straight line is the value; the
    verdict: the line rises and every residual is within 2 seed scatters of its point."""
    if len(x) < 3:
        return claim(rid, quantity, source, "", "linear", np.nan, np.nan, len(x), scatter_source,
                     "needs 3 points or more", f"not tested ({len(x)} points)", origin)
    slope, _, r2, resid = linear_fit(x, y)
    x, y = np.asarray(x, float), np.asarray(y, float)
    test = ("R^2 of a straight line; agrees if its slope exceeds 2 standard errors (from the seed "
            "scatter) and every residual is within 2 seed scatters of its point")
    if rel_scatter is None:
        verdict = ONE_SEED
        worst = rises = np.nan
    else:
        band = 2.0 * rel_scatter * np.abs(y)
        worst = float(np.max(np.abs(resid) / band))  # residual in units of the band
        se_slope = rel_scatter * float(np.mean(np.abs(y))) / math.sqrt(
            float(np.sum((x - x.mean()) ** 2)))
        rises = slope / se_slope  # the slope in standard errors
        if rises <= 2.0:
            verdict = DIFFERS + " (no significant rise)"
        else:
            verdict = AGREES if worst <= 1.0 else DIFFERS + " (not a straight line)"
    row = claim(rid, quantity, source, "", "linear", r2, np.nan, len(x), scatter_source, test,
                verdict, origin, tolerance=worst)
    if math.isfinite(worst):
        row["test"] += (f"; slope / se = {rises:.3g}, worst residual / (2 scatter) = "
                        f"{worst:.3g}")
    return row


def power_law_claim(rid, quantity, source, x, y, rel_scatter, scatter_source, origin):
    """A claim "y grows non-linearly with x": the exponent n of y ~ x^n (log-log straight line)
    is the value, its standard error from the seed scatter of y (relative scatter s:
    se = s / sqrt(sum (ln x - mean)^2)); agrees if y rises and |n - 1| > 2 se."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0)
    x, y = x[ok], y[ok]
    if x.size < 3:
        return claim(rid, quantity, source, "", "non-linear", np.nan, np.nan, int(x.size),
                     scatter_source, "needs 3 positive points or more",
                     f"not tested ({x.size} points)", origin)
    lx, ly = np.log(x), np.log(y)
    n = float(np.polyfit(lx, ly, 1)[0])
    test = "exponent n of strength ~ lambda^n; agrees if it rises and |n - 1| > 2 se(n)"
    if rel_scatter is None:
        se, verdict = np.nan, ONE_SEED
    else:
        se = rel_scatter / math.sqrt(float(np.sum((lx - lx.mean()) ** 2)))
        if n <= 0:
            verdict = "differs (does not rise)"
        else:
            verdict = (AGREES + " (non-linear)" if abs(n - 1.0) > 2.0 * se
                       else DIFFERS + " (linear within scatter)")
    return claim(rid, quantity, source, "", "non-linear", n, se, int(x.size), scatter_source,
                 test, verdict, origin, tolerance=2.0 * se)


# ---- the rows ----------------------------------------------------------------------------------

def sweep_by_key(sweeps, key):
    for path, t in sweeps:
        if (t["key"].astype(str) == key).all():
            return path, t.sort_values("value")
    return None, None


def build(compaction, strength, sweeps, stages, failure, scatter):
    """The rows of reported.csv (a DataFrame). compaction, strength, stages, failure: DataFrames;
    sweeps: [(path name, DataFrame)]; scatter: scatter_table()'s dict."""
    rows = []
    src = scatter.get("_source", ONE_SEED)

    # Table 2: consolidation pressure and mean packing per case.
    for case, pub in P.TABLE2.items():
        if not (compaction["case"].astype(str) == case).any():
            continue
        pressures = per_case(compaction, case, "consolidation_pressure_pa")
        mean, sc, n, how = value_and_scatter(pressures, "consolidation_pressure_pa", scatter, 1e-6)
        rows.append(compare(f"table2_case{case}_pressure",
                            f"consolidation pressure, case {case} ({pub['force_n'] / 1e3:g} kN)",
                            "Table 2", "MPa", pub["pressure_pa"] / 1e6, mean, sc, n, how,
                            RESOLUTION["pressure_mpa"],
                            "compaction.csv: consolidation_pressure_pa",
                            published_text=f"{pub['pressure_pa'] / 1e6:.2f}"))
        v = per_case(compaction, case, "packing_reached")
        rows.append(compare(f"table2_case{case}_packing", f"mean packing, case {case}", "Table 2",
                            "", pub["packing"], float(np.mean(v)), np.nan, len(v),
                            PRESCRIBED, RESOLUTION["packing"],
                            "compaction.csv: packing_reached",
                            published_text=f"{pub['packing']:.3f}"))

    # Stages A-D of case 1 in the die compaction (Fig. 3).
    marked = stages[stages["case"].astype(str) == P.COMPACTION_STAGES_CASE]
    for stage in ("A", "B", "C", "D"):
        at = marked[marked["series"].astype(str) == stage]
        ours = float(at["packing"].iloc[0]) if not at.empty else np.nan
        if stage in P.COMPACTION_STAGES:
            rows.append(compare(f"stage_{stage}_packing",
                                f"packing at compaction stage {stage}, case "
                                f"{P.COMPACTION_STAGES_CASE}", "Figs. 3-5", "",
                                P.COMPACTION_STAGES[stage], ours, np.nan, 1, PRESCRIBED,
                                RESOLUTION["packing"], "fig03_compaction.csv: packing",
                                published_text=f"{P.COMPACTION_STAGES[stage]:.3f}"))
        else:
            rows.append(claim(f"stage_{stage}_packing",
                              f"packing at compaction stage {stage} (end of unloading), case "
                              f"{P.COMPACTION_STAGES_CASE}", "Figs. 3-5", "",
                              "end of unloading (no number given)", ours, np.nan, 1, ONE_SEED,
                              "no published number", "not compared",
                              "fig03_compaction.csv: packing"))

    # The peak strain of the unconfined compression, per case (Fig. 6a).
    for case in strength["case"].astype(str).drop_duplicates():
        mean, sc, n, how = value_and_scatter(per_case(strength, case, "strain_at_peak"),
                                             "strain_at_peak", scatter, 100.0)
        rows.append(compare(f"peak_strain_case{case}", f"axial strain at the stress peak, case "
                            f"{case}", "Sect. 3.2, Fig. 6a", "%", 100.0 * P.PEAK_STRAIN, mean,
                            sc, n, how, RESOLUTION["peak_strain_pct"],
                            "strength.csv: strain_at_peak",
                            published_text=f"around {100.0 * P.PEAK_STRAIN:g}"))

    # Stages A-D of the unconfined compression (Figs. 7-8): their strains, and the failure mode.
    failure = failure.sort_values("strain").reset_index(drop=True)
    for k, (stage, strain) in enumerate(P.FAILURE_STAGES.items()):
        row = failure.iloc[k] if k < len(failure) else None
        ours = 100.0 * float(row["strain"]) if row is not None else np.nan
        digits = len(f"{100.0 * strain:g}".split(".")[-1])
        rows.append(compare(f"failure_stage_{stage}_strain",
                            f"strain of failure stage {stage}, case 1", "Figs. 7-8", "%",
                            100.0 * strain, ours, np.nan, 1, PRESCRIBED,
                            RESOLUTION["strain_pct_2" if digits >= 2 else "strain_pct_1"],
                            "fig08_broken_bonds.csv: strain",
                            published_text=f"{100.0 * strain:g}"))
        total = int(row["broken_total"]) if row is not None else 0
        if total == 0:
            rows.append(claim(f"failure_stage_{stage}_shear_share",
                              f"shear share of the broken bonds at stage {stage}, case 1",
                              "Fig. 8", "%", "shear", np.nan, np.nan, 1, "no bond broken",
                              "share of shear breaks > 50 %", "not tested (no bond broken yet)",
                              "fig08_broken_bonds.csv: broken_shear / broken_total"))
            continue
        rows.append(shear_claim(f"failure_stage_{stage}_shear_share",
                                f"shear share of the broken bonds at stage {stage}, case 1",
                                "Fig. 8", int(row["broken_shear"]), total,
                                "fig08_broken_bonds.csv: broken_shear / broken_total"))
    for case in strength["case"].astype(str).drop_duplicates():
        at = strength[strength["case"].astype(str) == case]
        shear = int(at["broken_shear_at_peak"].sum())
        total = shear + int(at["broken_tension_at_peak"].sum())
        if total:
            rows.append(shear_claim(f"peak_shear_share_case{case}",
                                    f"shear share of the bonds broken by the peak, case {case}",
                                    "Sect. 3.3, Fig. 8", shear, total,
                                    "strength.csv: broken_shear_at_peak / broken_*_at_peak"))

    rel = scatter.get("strength_pa")
    # Strength against consolidation pressure over the cases (Fig. 6b).
    by_case = strength.groupby(strength["case"].astype(str))[["consolidation_pressure_pa",
                                                             "strength_pa"]].mean()
    rows.append(linear_claim("strength_vs_pressure_linear", "strength vs consolidation pressure "
                             f"({len(by_case)} cases): R^2 of a straight line",
                             "Sect. 3.2, Fig. 6b",
                             by_case["consolidation_pressure_pa"].to_numpy(),
                             by_case["strength_pa"].to_numpy(), rel, src if rel else ONE_SEED,
                             "strength.csv: consolidation_pressure_pa, strength_pa"))

    # The bond sweeps (Fig. 11).
    lpath, lam = sweep_by_key(sweeps, LAMBDA_KEY)
    if lam is not None:
        rows.append(power_law_claim("strength_vs_lambda_nonlinear",
                                    "strength vs lambda: exponent n of strength ~ lambda^n",
                                    "Sect. 3.3, Fig. 11a", lam["value"].to_numpy(),
                                    lam["strength_pa"].to_numpy(), rel,
                                    src if rel else ONE_SEED, f"{lpath}: value, strength_pa"))
        eps = lam["strain_at_peak"].to_numpy(dtype=float)
        spread = float((eps.max() - eps.min()) / eps.mean())
        rel_std = float(eps.std(ddof=1) / eps.mean()) if eps.size > 1 else np.nan
        s_eps = scatter.get("strain_at_peak")
        test = (f"(max - min) / mean of the peak strain over the sweep; agrees if its relative "
                f"std ({100.0 * rel_std:.3g} %) <= 2 seed scatters")
        if s_eps is None:
            verdict = ONE_SEED
        else:
            verdict = AGREES if rel_std <= 2.0 * s_eps else DIFFERS
        rows.append(claim("peak_strain_vs_lambda_spread",
                          f"spread of the peak strain over the lambda sweep ({eps.size} points)",
                          "Sect. 3.3, Fig. 11a", "%", "almost unchanged", 100.0 * spread,
                          100.0 * s_eps if s_eps is not None else np.nan, int(eps.size),
                          src if s_eps is not None else ONE_SEED, test, verdict,
                          f"{lpath}: strain_at_peak",
                          tolerance=200.0 * s_eps if s_eps is not None else np.nan))
    spath, sig = sweep_by_key(sweeps, SIGMA_B_KEY)
    if sig is not None:
        rows.append(linear_claim("strength_vs_sigma_b_linear",
                                 f"strength vs sigma_b ({len(sig)} points): R^2 of a straight line",
                                 "Sect. 3.3, Fig. 11b", sig["value"].to_numpy(),
                                 sig["strength_pa"].to_numpy(), rel, src if rel else ONE_SEED,
                                 f"{spath}: value, strength_pa"))

    # The die-size check (Sect. 2): our accuracy-cost study's particle-count control.
    die = scatter.get("_die")
    lo, hi = P.DIE_SIZE_RANGE_D
    if die is None:
        rows.append(claim("die_size_pressure_change", "change of the consolidation pressure with "
                          "the die size", "Sect. 2", "%",
                          f"< {100 * P.DIE_SIZE_CHANGE_MAX:g} % ({lo:g} to {hi:g} d)", np.nan,
                          np.nan, 0, ONE_SEED, "the accuracy-cost study's particle_count control",
                          "not in this result set (see docs/accuracy-cost.md)",
                          "fidelity.csv (not given)"))
    else:
        test = (f"consolidation pressure at {die['d_from']:.3g} d against {die['d_to']:.3g} d "
                f"(die size in mean diameters); the paper's check spans {lo:g} to {hi:g} d")
        if die["d_from"] >= lo:
            se = die["error_se"] if math.isfinite(die["error_se"]) else 0.0
            tol = 100.0 * (P.DIE_SIZE_CHANGE_MAX + 2.0 * se)
            verdict = AGREES if abs(100.0 * die["error"]) <= tol else DIFFERS
        else:
            verdict = (f"not comparable (ours {die['d_from']:.3g} to {die['d_to']:.3g} d, "
                       f"below the paper's {lo:g} to {hi:g} d)")
        rows.append(claim("die_size_pressure_change", "change of the consolidation pressure with "
                          "the die size", "Sect. 2", "%",
                          f"< {100 * P.DIE_SIZE_CHANGE_MAX:g} % ({lo:g} to {hi:g} d)",
                          100.0 * die["error"], 100.0 * die["error_se"], scatter["_n_seeds"],
                          "standard error, fidelity.csv (particle_count control)", test, verdict,
                          "fidelity.csv: particle_count, consolidation_pressure_pa_error"))
    return pd.DataFrame(rows, columns=COLUMNS)


def shear_claim(rid, quantity, source, shear, total, origin):
    """Shear share of `total` broken bonds against the claim "mostly shear": its binomial
    standard error sqrt(p (1-p) / n) is the scatter; agrees if p > 50 % by more than 2 of them,
    within scatter of an even split if |p - 50 %| <= 2 of them, else differs (tension)."""
    p = shear / total
    se = math.sqrt(max(p * (1.0 - p), 0.25 / total) / total)  # not 0 at p = 0 or 1
    if p - 0.5 > 2.0 * se:
        verdict = AGREES + " (shear dominates)"
    elif abs(p - 0.5) <= 2.0 * se:
        verdict = "within scatter of an even split"
    else:
        verdict = DIFFERS + " (tension dominates)"
    return claim(rid, quantity, source, "%", "shear (primary mode)", 100.0 * p, 100.0 * se, 1,
                 f"binomial, {total} broken bonds", "share of shear breaks > 50 % by more than "
                 "2 binomial standard errors", verdict, origin, tolerance=200.0 * se)


# ---- input and output ----------------------------------------------------------------------------

def read_inputs(compaction, strength, sweeps, stages, failure, scatter=None, scatter_profile=None):
    comp = read_table(compaction, ["case", "consolidation_pressure_pa", "packing_reached"],
                      "compaction")
    stre = read_table(strength, ["case", "consolidation_pressure_pa", "strength_pa",
                                 "strain_at_peak", "broken_tension_at_peak",
                                 "broken_shear_at_peak"], "strength")
    sw = [(Path(p).name, read_table(p, ["key", "value", "strength_pa", "strain_at_peak"],
                                    "sweep")) for p in sweeps]
    st = read_table(stages, ["case", "series", "packing"], "Fig. 3 (fig03_compaction.csv)")
    fa = read_table(failure, ["strain", "broken_tension", "broken_shear", "broken_total"],
                    "Fig. 8 (fig08_broken_bonds.csv)")
    return comp, stre, sw, st, fa, scatter_table(scatter, scatter_profile)


def write(out_csv, table):
    """The table to out_csv through a temporary name, renamed when written."""
    out = Path(out_csv)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    table.to_csv(tmp, index=False, float_format="%.6g")
    os.replace(tmp, out)
    return out


def make(out_csv, **inputs):
    table = build(*read_inputs(**inputs))
    return write(out_csv, table), table


def parse_args(argv):
    p = argparse.ArgumentParser(description="Reproduced vs reported (He et al. 2015).")
    p.add_argument("out")
    p.add_argument("--compaction", required=True)
    p.add_argument("--strength", required=True)
    p.add_argument("--sweep", action="append", default=[], metavar="SWEEP.csv")
    p.add_argument("--stages", required=True, metavar="FIG03.csv")
    p.add_argument("--failure", required=True, metavar="FIG08.csv")
    p.add_argument("--scatter", metavar="FIDELITY.csv")
    p.add_argument("--scatter-profile")
    return p.parse_args(argv)


def main(argv):
    a = parse_args(argv)
    try:
        out, table = make(a.out, compaction=a.compaction, strength=a.strength, sweeps=a.sweep,
                          stages=a.stages, failure=a.failure, scatter=a.scatter,
                          scatter_profile=a.scatter_profile)
    except InputError as e:
        sys.exit(f"summarise_reported.py: {e}")
    with pd.option_context("display.width", 200, "display.max_colwidth", 40):
        print(table[["id", "published_text", "ours", "scatter", "verdict"]].to_string(index=False))
    print(out)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        scatter = sm.input.get("scatter") if hasattr(sm.input, "get") else None
        out, table = make(sm.output.csv, compaction=sm.input.compaction,
                          strength=sm.input.strength, sweeps=list(sm.input.sweeps),
                          stages=sm.input.stages, failure=sm.input.failure,
                          scatter=scatter or None, scatter_profile=sm.params.scatter_profile)
        log.write(table.to_string(index=False) + "\n")
        log.write(f"wrote {out}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
