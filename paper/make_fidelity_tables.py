"""The paper's accuracy-cost inputs, from the study's tables (nothing typed by hand).

Writes into OUTDIR:
  table_accuracy.tex   one row per control and setting of tables/fidelity.csv: the setting, the
                       seeds, the mean cost per run (cost_s: a one-thread run's CPU time, else its wall
                       time), the error of each headline output
                       against the control's reference (%, +- one standard error), and a mark
                       where every error is within 5 % (the cheapest such setting in bold)
  table_profiles.tex   every profile on the study's axes (tables/profiles.csv): settings, the
                       study's largest error there and the verdict against 5 %
  table_fill.tex       the fill's controls (gravity, generated packing): Bond number, loose
                       packing, cost, the errors of the compaction curve at stages A and B, of
                       p_c and of the strength (the outputs they are judged on)
  table_at_scale.tex   the study at scale (fidelity.at_scale: controls of the compaction, the
                       compression and the fill on the paper's profile itself), as
                       table_accuracy; "--" where the profile's paper has none
  fidelity_numbers.tex macros: per control the cheapest setting within 5 % and its saving in
                       cost against the reference; the seed scatter of the profile's own
                       runs; the stability map's counts (tables/stability_map.csv)

Snakemake script (rule paper_fidelity_tables), or:
    /usr/bin/python3 paper/make_fidelity_tables.py OUTDIR FIDELITY.csv STABILITY_MAP.csv
(the study's case is taken to be 1 and its profile smoke from the command line)
"""
import math
import sys
from pathlib import Path

import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))

from make_tables import Macros, camel, fmt, tabular, tex_escape, write_files  # noqa: E402

OUTPUTS = (
    ("consolidation_pressure_pa", "$p_c$"),
    ("strength_pa", "$\\sigma_c$"),
    ("strain_at_peak", "$\\varepsilon_p$"),
    ("broken_fraction_at_peak", "$f_b$"),
)
LABELS = {
    "time_step": "time step / critical step",
    "compress_time_step": "time step of the compression / critical step",
    "compact_time_step": "time step of the compaction / critical step",
    "mass_scaling": "mass scaling $s$ (die compaction)",
    "punch_speed": "punch speed, compression [m/s]",
    "particle_count": "particles $N$ ($D \\propto N^{1/3}$)",
    "skin": "Verlet skin / $d_{\\min}$",
    "fill_gravity": "gravity of the fill [$g$]",
    "fill_packing": "packing of the generated bed",
}
# The fill's controls: judged on the compaction curve from stage A on and the strength
FILL_OUTPUTS = (
    ("pressure_at_stage_a_pa", "$p_A$"),
    ("pressure_at_stage_b_pa", "$p_B$"),
    ("consolidation_pressure_pa", "$p_c$"),
    ("strength_pa", "$\\sigma_c$"),
)
GENERATED = ("table_accuracy.tex", "fidelity_numbers.tex", "table_profiles.tex", "table_fill.tex",
             "table_at_scale.tex")


def table_profiles(profiles):
    """Each profile on the study's axes: its settings, the study's largest error there, and the
    verdict against 5 % (with two standard errors of the seed scatter)."""
    rows = []
    for _, r in profiles.iterrows():
        rows.append([f"\\texttt{{{tex_escape(r['profile'])}}}", f"{int(r['particles'])}",
                     fmt(r["die_over_d"], 2), fmt(r["dt_fraction"], 2), fmt(r["v_sqrt_s_m_s"], 2),
                     fmt(r["compress_strain_rate_est"], 3), fmt(r["max_abs_error_pct"], 2),
                     tex_escape(str(r["worst"]).replace("_", " ")), tex_escape(r["verdict"]),
                     fmt(r.get("max_abs_diff_vs_paper_pct", float("nan")), 2),
                     tex_escape(str(r.get("verdict_vs_paper", "--")))])
    head = ["profile", "$N$", "$D/\\langle d\\rangle$", "$\\Delta t/\\Delta t_c$",
            "$v\\sqrt{s}$ [m/s]", "$\\dot\\varepsilon$ [1/s]", "max.\\ error [\\%]",
            "largest", "verdict", "vs.\\ paper [\\%]", "verdict"]
    return tabular("lrrrrrrllrl", head, rows)


def setting_cell(control, r):
    if control == "particle_count":
        return f"{int(round(r['particles'])):d}"
    if control == "skin":
        return fmt(r["skin_over_dmin"], 2)
    if control == "fill_gravity":
        return fmt(r["fill_gravity_g"], 3)
    if control == "mass_scaling":
        e = math.log10(r["setting"])
        return f"$10^{{{e:.0f}}}$" if abs(e - round(e)) < 1e-6 else fmt(r["setting"], 2)
    return fmt(r["setting"], 3)


def pct_cell(err, se):
    if not math.isfinite(err):
        return "--"
    if err == 0:
        return "ref."
    cell = f"{100 * err:+.1f}"
    if math.isfinite(se):
        cell += f"$\\pm${100 * se:.1f}"
    return cell


def within_mark(r):
    """ref. for the reference setting, a check where the control's outputs are within 5 %, in
    bold for the cheapest such setting."""
    ref = float(r["factor"]) == float(r["reference"])
    mark = "ref." if ref else ("\\ensuremath{\\surd}" if bool(r["within_5pct"]) else "")
    if bool(r["cheapest_within_5pct"]):
        mark = "\\textbf{" + (mark or "\\ensuremath{\\surd}") + "}"
    return mark


OUTPUT_LABELS = dict(OUTPUTS + FILL_OUTPUTS)


def verdict_cell(r):
    """The verdict with the seed scatter (summarise_fidelity.verdict): "within" (every judged
    |error| + 2 SE <= 5 %), "exceeds" or "open" (not resolved by the seeds) with the outputs
    concerned; "--" where the table has no verdict."""
    v = r.get("verdict")
    if float(r["factor"]) == float(r["reference"]):
        return "ref."
    if not isinstance(v, str):
        return "--"
    if v == "within":
        return "within"
    names = r.get("exceeding" if v == "exceeds" else "unresolved")
    labels = ", ".join(OUTPUT_LABELS.get(x, tex_escape(x)) for x in str(names).split(";")
                       if isinstance(names, str) and x)
    return ("exceeds" if v == "exceeds" else "open") + (f": {labels}" if labels else "")


def table_accuracy(errors, outputs=OUTPUTS):
    """One row per control and setting; an output no setting of the control moves (a control
    of the compression leaves p_c alone: every error exactly 0) reads "=" beside its reference.
    The last columns: the strict mark (every mean error within 5 %) and the verdict with two
    standard errors (verdict_cell)."""
    rows = []
    for control, g in errors.groupby("control", sort=False):
        unmoved = {x for x, _ in outputs if (g[f"{x}_error"].astype(float) == 0).all()}
        for _, r in g.sort_values("factor").iterrows():
            mark = within_mark(r)
            ref = float(r["factor"]) == float(r["reference"])
            cells = [LABELS.get(control, tex_escape(control)), setting_cell(control, r),
                     f"{int(r['n_seeds'])}", fmt(r["cost_s"], 3)]
            cells += ["=" if x in unmoved and not ref else
                      pct_cell(float(r[f"{x}_error"]), float(r[f"{x}_error_se"])) for x, _ in outputs]
            rows.append(cells + [mark, verdict_cell(r)])
    head = ["control", "setting", "seeds", "cost [s]"] + [f"{lab} [\\%]" for _, lab in outputs]
    head += ["$\\le$5\\,\\%", "with 2\\,SE"]
    return tabular("llrr" + "r" * len(outputs) + "cl", head, rows)


def study_head(m, errors, name, scatter_name, outputs):
    """{name}Seeds, {name}Runs (the factor-1 runs counted once), {name}BaseWallS and the seed
    scatter of each output at the profile's own setting, {scatter_name}SeedScatter<Output>Pct."""
    base = errors[errors["factor"] == 1.0].iloc[0]
    m.add(f"{name}Seeds", f"{int(base['n_seeds'])}", "seeds per setting")
    runs = errors["n_seeds"].sum() - (errors["factor"] == 1.0).sum() * base["n_seeds"] + base["n_seeds"]
    m.add(f"{name}Runs", f"{int(runs)}", "runs of the study")
    m.add(f"{name}BaseWallS", fmt(base["cost_s"], 3), "s, the profile's own setting")
    for x, _ in outputs:
        sc = float(base[x + "_scatter"])
        m.add(f"{scatter_name}SeedScatter{camel(x)}Pct", f"{100 * sc:.1f}" if math.isfinite(sc) else "--")


def at_scale_numbers(m, errors, profile, post_peak=0.0):
    """Macros of the study at scale: its profile, seeds, runs, the post_peak_fraction its
    compressions stop at (AtScalePostPeak, only where they do), and per control the reference,
    the cheapest setting within 5 % and the largest error of the profile's own setting."""
    m.add("AtScaleRan", "1" if errors is not None else "0", "1: the paper has the study at scale")
    m.add("AtScaleProfile", tex_escape(str(profile or "--")), "the profile of the study at scale")
    if errors is None:
        return
    if post_peak and float(post_peak) > 0:
        m.add("AtScalePostPeak", f"{float(post_peak):g}",
              "the study's compressions stop below this fraction of their peak")
    study_head(m, errors, "AtScale", "AtScale", OUTPUTS)
    for control, g in errors.groupby("control", sort=False):
        name = "AtScale" + camel(control)
        ref = g[g["factor"] == g["reference"]]
        own = g[g["factor"] == 1.0]
        # a control whose reference has not run yet (a table assembled from part of the runs)
        m.add(f"{name}ReferenceSetting", setting_cell(control, ref.iloc[0]) if len(ref) else "--")
        errs = [abs(float(own[f"{x}_error"].iloc[0])) for x, _ in OUTPUTS] if len(own) else []
        ok = bool(errs) and all(math.isfinite(e) for e in errs)
        at = max(range(len(errs)), key=errs.__getitem__) if ok else None
        m.add(f"{name}OwnMaxErrorPct", f"{100 * errs[at]:.1f}" if ok else "--",
              "largest |error| of the profile's own setting against the reference")
        se = float(own[f"{OUTPUTS[at][0]}_error_se"].iloc[0]) if ok else float("nan")
        m.add(f"{name}OwnMaxErrorSePct", f"{100 * se:.1f}" if math.isfinite(se) else "--",
              "its standard error")
        m.add(f"{name}OwnMaxErrorOutput", OUTPUTS[at][1] if ok else "--", "the output it is of")
        best = g[g["cheapest_within_5pct"]]
        m.add(f"{name}CheapestSetting", setting_cell(control, best.iloc[0]) if len(best) else "--")


def table_fill(errors):
    """The fill's controls (fill_*): per setting the Bond number of the fill, the loose packing
    the punch finds, the cost and the errors of the compaction curve at stages A and B, of the
    consolidation pressure and of the strength; "--" when the study ran none."""
    fill = errors[errors["control"].astype(str).str.startswith("fill_")]
    if not len(fill):
        return "--\n"
    rows = []
    for control, g in fill.groupby("control", sort=False):
        for _, r in g.sort_values("factor").iterrows():
            mark = within_mark(r)
            cells = [LABELS.get(control, tex_escape(control)), setting_cell(control, r),
                     fmt(r["bond_number_fill"], 3), f"{int(r['n_seeds'])}",
                     fmt(r["packing_loose"], 3), fmt(r["cost_s"], 3)]
            cells += [pct_cell(float(r[f"{x}_error"]), float(r[f"{x}_error_se"]))
                      for x, _ in FILL_OUTPUTS]
            rows.append(cells + [mark])
    head = ["control", "setting", "Bo", "seeds", "$\\phi_0$", "cost [s]"]
    head += [f"{lab} [\\%]" for _, lab in FILL_OUTPUTS] + ["$\\le$5\\,\\%"]
    return tabular("llrrrr" + "r" * len(FILL_OUTPUTS) + "c", head, rows)


def numbers(errors, stability, case, profile):
    m = Macros()
    m.add("FidelityCase", tex_escape(str(case)), "the case the study reruns")
    m.add("FidelityProfile", tex_escape(str(profile)), "the profile the study varies")
    study_head(m, errors, "Fidelity", "", OUTPUTS)
    for control, g in errors.groupby("control", sort=False):
        name = camel(control)
        refs = g[g["factor"] == g["reference"]]
        ref = refs.iloc[0] if len(refs) else None  # None: its reference has not run yet
        m.add(f"{name}ReferenceSetting", setting_cell(control, ref) if ref is not None else "--")
        m.add(f"{name}ReferenceWallS", fmt(ref["cost_s"], 3) if ref is not None else "--")
        best = g[g["cheapest_within_5pct"]]
        if len(best) and ref is not None:
            b = best.iloc[0]
            m.add(f"{name}CheapestSetting", setting_cell(control, b))
            m.add(f"{name}CheapestWallS", fmt(b["cost_s"], 3))
            m.add(f"{name}CheapestSaving", fmt(ref["cost_s"] / b["cost_s"], 2),
                  "reference cost / cheapest cost")
        else:
            m.add(f"{name}CheapestSetting", "--")
            m.add(f"{name}CheapestWallS", "--")
            m.add(f"{name}CheapestSaving", "--")
    for control in LABELS:  # the paper names every control; one the study left out reads "--"
        if control not in set(errors["control"]):
            for what in ("ReferenceSetting", "ReferenceWallS", "CheapestSetting", "CheapestWallS",
                         "CheapestSaving"):
                m.add(f"{camel(control)}{what}", "--")
    if stability is not None:
        accepted = stability[stability["outcome"] != "refused"] if "outcome" in stability else stability
        override = stability["override"].astype(str).str.lower().isin(["true", "1"])
        plain = stability[~override]
        m.add("StabilityRuns", f"{len(stability)}")
        m.add("StabilityAccepted", f"{int((plain['outcome'] != 'refused').sum())}")
        m.add("StabilityAcceptedBlewUp",
              f"{int(plain['outcome'].isin(['stopped', 'unstable_silent']).sum())}")
        m.add("StabilityRefused", f"{int((plain['outcome'] == 'refused').sum())}")
        ov = stability[override]
        stopped = ov[ov["outcome"].isin(["stopped", "unstable_silent"])]
        m.add("StabilityOverrideRuns", f"{len(ov)}")
        m.add("StabilityLowestUnstableFraction",
              fmt(float(stopped["fraction"].min()), 3) if len(stopped) else "--")
        stable_ov = ov[ov["outcome"] == "stable"]
        m.add("StabilityHighestStableOverrideFraction",
              fmt(float(stable_ov["fraction"].max()), 3) if len(stable_ov) else "--")
        del accepted
    return m


def build(outdir, errors_csv, stability_csv=None, case="1", profile="smoke", profiles_csv=None,
          at_scale_csv=None, at_scale_profile=None, at_scale_post_peak=0.0):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    errors = pd.read_csv(errors_csv)
    stability = pd.read_csv(stability_csv) if stability_csv else None
    at_scale = pd.read_csv(at_scale_csv) if at_scale_csv else None
    m = numbers(errors, stability, case, profile)
    at_scale_numbers(m, at_scale, at_scale_profile, at_scale_post_peak)
    files = {
        "table_accuracy.tex": table_accuracy(errors),
        "fidelity_numbers.tex": m.text("Numbers of the accuracy-cost study and the stability map."),
        "table_profiles.tex": (table_profiles(pd.read_csv(profiles_csv)) if profiles_csv
                               else "--\n"),
        "table_fill.tex": table_fill(errors),
        "table_at_scale.tex": (table_accuracy(at_scale) if at_scale is not None else "--\n"),
    }
    write_files(outdir, files)
    return m


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    build(argv[0], argv[1], argv[2] if len(argv) == 3 else None)
    for name in GENERATED:
        print(Path(argv[0]) / name)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        at_scale = sm.input.get("at_scale") or None
        m = build(Path(sm.output.table).parent, sm.input.errors, sm.input.stability,
                  sm.params.case, sm.params.study_profile, sm.input.profiles,
                  at_scale, sm.params.at_scale_profile if at_scale else None,
                  getattr(sm.params, "at_scale_post_peak", 0.0))
        for name, (value, _) in m.items.items():
            log.write(f"{name} = {value}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
