"""Writes the generated LaTeX inputs of the paper from the run files and their manifests.

Nothing here is typed by hand: every number comes from a run (HDF5 attributes and time series,
read with the same functions as the pipeline's tables, studies/summarise_*.py) or from its
manifest (run.manifest.json beside run.h5). Files written into OUTDIR:

  numbers.tex         \\newcommand macros for every number the text quotes: the profile's
                      particle count, die, physics and loading parameters (from case 1's scene),
                      per case (\\CaseOne..., \\CaseTwo...) the target and reached packing,
                      consolidation pressure and punch force, strength, peak strain, bonds, broken
                      fractions, quasi-static checks, wall time; per sweep (\\SweepLambda...,
                      \\SweepSigmaB...) its range, the strength at both ends, trend words and the
                      spread of the peak strain; the run-time totals; the reference set-up
                      (\\Ref...: the same case in the profile `paper`, Table 1 of the paper).
  table_cases.tex     tabular: per case target packing, consolidation pressure and force,
                      strength, peak strain, bonds made, bonds broken at the peak by mode (% of
                      the bonds made).
  table_sweeps.tex    tabular: the same per sweep point.
  table_runtimes.tex  tabular: per run the wall time of every stage, the total, threads,
                      particles and resumes, from the manifests. A case or sweep point continues
                      saved states (the shared fill, fill/seed<S>/; its case's compaction,
                      compaction/case<N>/seed<S>/, which may continue another case's; its
                      unloading and relaxation, compacted/case<N>/seed<S>/): its manifest repeats
                      their stages (and counts them in its total); here they are left out of its
                      row and shown once, in the row of the run that saved the state
                      (run.manifest.json beside it).
  table_params.tex    tabular: the physical parameters of case 1's run (the paper's Table 1).
  profile.tex         tabular: the fidelity of the profile against the reference set-up (the
                      first case's scene in the profile `paper`: N, D, mass scaling and the
                      punch speeds of Table 1 of the paper), with the quasi-static checks.

Numbers are printed to 3 significant figures unless said otherwise (fmt()); the macro holds the
printed digits, so the text, the tables and the test read the same value.

Snakemake script (rule paper_tables), or:
    /usr/bin/python3 paper/make_tables.py OUTDIR --profile NAME --cases RUN.h5 [RUN.h5 ...] \\
        [--sweep NAME KEY RUN.h5 [RUN.h5 ...]] ... [--reference studies/config.yaml \\
        [--reference-profile paper]]
where a case run's id is read from its case<N> directory, else from its position, and KEY is the
scene key a sweep sets (e.g. bonds.strength).
"""
import argparse
import json
import math
import os
import re
import sys
from pathlib import Path

import numpy as np
import yaml

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "figures"))
sys.path.insert(0, str(_HERE.parent / "studies"))

from bonds import STRESS_DEFINITION  # noqa: E402
from runs import Run  # noqa: E402
import summarise_compaction  # noqa: E402
import summarise_strength  # noqa: E402
import summarise_sweep  # noqa: E402
import make_scene  # noqa: E402

# The profile of the full set-up (Table 1 of the paper), against which a profile's fidelity is set.
REFERENCE_PROFILE = "paper"
SIG = 3  # significant figures of every printed number unless a call says otherwise
GENERATED = ("numbers.tex", "table_cases.tex", "table_sweeps.tex", "table_runtimes.tex",
             "table_params.tex", "profile.tex")
STAGE_ORDER = ("fill", "compact", "unload", "relax", "bond", "compress")
# How a swept key is shown: (symbol in LaTeX math, divisor, unit in LaTeX text)
KEY_DISPLAY = {
    "bonds.radius_multiplier": ("\\lambda", 1.0, ""),
    "bonds.strength": ("\\sigma_b", 1e6, "MPa"),
    "bonds.youngs_modulus": ("Y_b", 1e6, "MPa"),
    "bonds.stiffness_ratio": ("k_n/k_t", 1.0, ""),
}
_DIGITS = ("Zero", "One", "Two", "Three", "Four", "Five", "Six", "Seven", "Eight", "Nine")


# ---- formatting -----------------------------------------------------------------------------

def fmt(x, sig=SIG, trim=False):
    """x rounded to `sig` significant figures, as LaTeX that works in text and math mode: plain
    digits for 1e-3 <= |x| < 1e5 (1234.5 -> 1230, 0.0123 -> 0.0123), else m\\times10^{e};
    "--" for NaN/None. trim: drop trailing zeros (for set parameters: 0.3, not 0.300)."""
    if x is None or not math.isfinite(float(x)):
        return "--"
    x = float(x)
    if x == 0.0:
        return "0"
    exp = math.floor(math.log10(abs(x)))
    x = round(x, sig - 1 - exp)
    if x != 0.0:
        exp = math.floor(math.log10(abs(x)))  # 9.996 -> 10.0 moves the exponent
    if -3 <= exp < 5:
        text = f"{x:.{max(0, sig - 1 - exp)}f}"
        if trim and "." in text:
            text = text.rstrip("0").rstrip(".")
        return "\\ensuremath{-}" + text[1:] if text.startswith("-") else text
    mant = f"{x / 10.0 ** exp:.{sig - 1}f}"
    if trim and "." in mant:
        mant = mant.rstrip("0").rstrip(".")
    if mant == "1":
        return f"\\ensuremath{{10^{{{exp}}}}}"
    return f"\\ensuremath{{{mant}\\times10^{{{exp}}}}}"


def fmtp(x, sig=4):
    """A set parameter (scene input): up to 4 significant figures, no trailing zeros."""
    return fmt(x, sig, trim=True)


def fmt_int(n):
    """An integer with thousands separators (10{,}000)."""
    return f"{int(round(float(n))):,}".replace(",", "{,}")


def fmt_seconds(t):
    """A wall time [s]: 3 significant figures, "<0.01" below 0.01 s."""
    return "$<$0.01" if 0 <= float(t) < 0.01 else fmt(t)


def fmt_pct(x, sig=SIG):
    """A fraction as per cent, `sig` significant figures."""
    return fmt(100.0 * x, sig) if x is not None and math.isfinite(float(x)) else "--"


_TEX_SPECIAL = {"\\": "\\textbackslash{}", "_": "\\_", "%": "\\%", "&": "\\&", "#": "\\#",
                "$": "\\$", "{": "\\{", "}": "\\}", "~": "\\textasciitilde{}",
                "^": "\\textasciicircum{}"}


def tex_escape(text):
    """Text with LaTeX's special characters escaped, in one pass."""
    return re.sub(r"[\\_%&#$\{\}~^]", lambda m: _TEX_SPECIAL[m.group()], str(text))


def camel(name):
    """A macro-safe CamelCase name: letters only, digits spelled out (sigma_b -> SigmaB,
    1 -> One)."""
    parts = re.split(r"[^A-Za-z0-9]+", str(name))
    out = ""
    for p in parts:
        p = re.sub(r"\d", lambda m: _DIGITS[int(m.group())], p)
        out += p[:1].upper() + p[1:]
    if not out or not out.isalpha():
        raise ValueError(f"cannot make a macro name of {name!r}")
    return out


class Macros:
    def __init__(self):
        self.items = {}

    def add(self, name, value, comment=""):
        if not re.fullmatch(r"[A-Za-z]+", name):
            raise ValueError(f"bad macro name {name!r}")
        if name in self.items:
            raise ValueError(f"macro {name} defined twice")
        self.items[name] = (str(value), comment)

    def text(self, header):
        lines = [f"% {header}", "% Generated by paper/make_tables.py; do not edit."]
        for name, (value, comment) in self.items.items():
            note = f"  % {comment}" if comment else ""
            lines.append(f"\\newcommand{{\\{name}}}{{{value}}}{note}")
        return "\n".join(lines) + "\n"


def trend_word(x, y, up="rises", down="falls", flat="hardly changes", tol=0.02):
    """How y goes with x: `up` / `down` when the end points differ by more than tol of the
    larger |y| and the change is monotonic in the sense of the end points, else a mixed word."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(y) < 2:
        return flat
    y = y[np.argsort(x)]
    change = y[-1] - y[0]
    if abs(change) <= tol * max(abs(y).max(), 1e-300):
        return flat
    d = np.diff(y)
    if change > 0:
        return up if np.all(d >= -tol * abs(y).max()) else f"{up} overall, not monotonically,"
    return down if np.all(d <= tol * abs(y).max()) else f"{down} overall, not monotonically,"


# ---- reading the runs --------------------------------------------------------------------------

def manifest_of(run_path):
    path = Path(run_path).with_name("run.manifest.json")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no manifest beside {run_path} (the solver writes it)")
    return json.loads(path.read_text())


_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def numeric(node):
    """A scene with number-like strings made floats: YAML 1.1 (PyYAML) reads 9.0e9 as a string,
    the solver (yaml-cpp) as a number."""
    if isinstance(node, dict):
        return {k: numeric(v) for k, v in node.items()}
    if isinstance(node, list):
        return [numeric(v) for v in node]
    if isinstance(node, str) and _NUMBER.match(node):
        return float(node)
    return node


def scene_value(scene, key):
    return summarise_sweep.value_at(scene, key)


def state_label(state):
    """Row label of the run that saved `state`: results/<profile>/fill/seed<S>/state.h5 is a
    shared fill, .../compaction/case<N>/seed<S>/state.h5 a compaction (saved at its target, which
    a case with a higher one compacts on from), .../compacted/case<N>/seed<S>/state.h5 its
    unloading and relaxation, which later stages continue."""
    parts = Path(state).parts
    if "fill" in parts:
        return f"fill ({tex_escape(Path(state).parent.name)})"
    for kind, label in (("compaction", "compaction"), ("compacted", "unloading")):
        if kind in parts:
            i = parts.index(kind)
            return f"{label} (" + ", ".join(tex_escape(x) for x in parts[i + 1:-1]) + ")"
    return tex_escape(Path(state).parent.name)


def summarise(run):
    """One row: the compaction table's and the strength table's columns of a run."""
    row = dict(summarise_compaction.summarise(run))
    row.update(summarise_strength.summarise(run))
    created = row["bonds_created"]
    for mode in ("tension", "shear"):
        broken = row[f"broken_{mode}_at_peak"]
        row[f"broken_{mode}_fraction_at_peak"] = broken / created if created else np.nan
    return row


def case_runs(paths):
    runs = [Run(p) for p in paths]
    for i, run in enumerate(runs, start=1):
        if run.case is None:
            run.case = str(i)
    return runs


# ---- the generated files -----------------------------------------------------------------------

def _result_row(label_cells, r):
    return label_cells + [
        fmt(r["target_packing"]),
        fmt(r["consolidation_pressure_pa"] / 1e6),
        fmt(r["upper_punch_force_n"]),
        fmt(r["strength_pa"] / 1e6),
        fmt_pct(r["strain_at_peak"]),
        fmt_int(r["bonds_created"]),
        fmt_pct(r["broken_tension_fraction_at_peak"]),
        fmt_pct(r["broken_shear_fraction_at_peak"]),
    ]


_RESULT_HEAD = ["$\\phi^*$", "$p_c$ [MPa]", "$F_c$ [N]", "$\\sigma_c$ [MPa]",
                "$\\varepsilon_\\mathrm{peak}$ [\\%]", "bonds", "tension [\\%]", "shear [\\%]"]


def tabular(spec, head, rows, extra_head=None):
    """A booktabs tabular; rows: lists of cells, or the string "midrule"."""
    lines = [f"\\begin{{tabular}}{{{spec}}}", "\\toprule"]
    if extra_head:
        lines.append(extra_head)
    lines.append(" & ".join(head) + " \\\\")
    lines.append("\\midrule")
    for row in rows:
        lines.append("\\midrule" if row == "midrule" else " & ".join(row) + " \\\\")
    lines += ["\\bottomrule", "\\end{tabular}"]
    return "% Generated by paper/make_tables.py; do not edit.\n" + "\n".join(lines) + "\n"


def table_cases(rows):
    body = [_result_row([str(r["case"])], r) for r in rows]
    extra = ("\\multicolumn{7}{c}{} & \\multicolumn{2}{c}{broken at peak} \\\\ "
             "\\cmidrule(lr){8-9}")
    return tabular("r" + "r" * 8, ["case"] + _RESULT_HEAD, body, extra_head=extra)


def sweep_value_cell(key, value):
    symbol, divisor, unit = KEY_DISPLAY.get(key, (f"\\texttt{{{tex_escape(key)}}}", 1.0, ""))
    return f"${symbol}={fmtp(value / divisor)}$" + (f"\\,{unit}" if unit else "")


def table_sweeps(sweeps):
    body = []
    for k, (name, key, rows) in enumerate(sweeps):
        if k:
            body.append("midrule")
        for r in rows:
            body.append(_result_row([sweep_value_cell(key, r["value"])], r))
    if not body:
        body = [["\\multicolumn{9}{c}{no sweep in this result set}"]]
    extra = ("\\multicolumn{7}{c}{} & \\multicolumn{2}{c}{broken at peak} \\\\ "
             "\\cmidrule(lr){8-9}")
    return tabular("l" + "r" * 8, ["point"] + _RESULT_HEAD, body, extra_head=extra)


def runtime_rows(entries):
    """entries: (label, manifest, first own stage index). Returns (stage names, rows, total s)."""
    names = []
    for _, m, _ in entries:
        for s in m["stages"]:
            if s["name"] not in names:
                names.append(s["name"])
    names.sort(key=lambda n: STAGE_ORDER.index(n) if n in STAGE_ORDER else len(STAGE_ORDER))
    rows, grand = [], 0.0
    for label, m, first in entries:
        own = {s["name"]: float(s["wall_time_s"]) for s in m["stages"][first:]}
        total = float(m["wall_time_s"]) if first == 0 else sum(own.values())
        grand += total
        cells = [label] + [fmt_seconds(own[n]) if n in own else "--" for n in names]
        cells += [fmt_seconds(total), fmt_int(m["threads"]), fmt_int(m["particles"]),
                  fmt_int(m.get("resumed", 0))]
        rows.append(cells)
    return names, rows, grand


def table_runtimes(names, rows):
    head = ["run"] + [tex_escape(n) for n in names] + ["total", "threads", "$N$", "resumed"]
    extra = (f"& \\multicolumn{{{len(names)}}}{{c}}{{wall time per stage [s]}} & [s] & & & \\\\ "
             f"\\cmidrule(lr){{2-{len(names) + 1}}}")
    return tabular("l" + "r" * (len(names) + 4), head, rows, extra_head=extra)


def table_params(scene):
    p, c = scene["particles"], scene["contact"]
    cap, b = scene.get("capillary", {}), scene.get("bonds", {})
    rows = [
        ["die diameter $D$", f"{fmtp(scene['die']['diameter'] * 1e3)} mm"],
        ["particle number $N$", fmt_int(p["count"])],
        ["particle diameter $d$",
         f"{fmtp(p['diameter_min'] * 1e6)}--{fmtp(p['diameter_max'] * 1e6)} \\textmu m, uniform"],
        ["particle density $\\rho$", f"{fmtp(p['density'], 4)} kg/m$^3$"],
        ["Young's modulus $Y$", f"{fmtp(p['youngs_modulus'] / 1e9)} GPa"],
        ["yield pressure $p_y$", f"{fmtp(c.get('yield_pressure', float('nan')) / 1e6)} MPa"],
        ["Poisson ratio $\\nu$", fmtp(p["poisson_ratio"])],
        ["sliding friction, particle--particle", fmtp(c["friction_particle"])],
        ["sliding friction, particle--wall", fmtp(c["friction_wall"])],
        ["rolling friction $\\mu_r$", fmtp(c.get("rolling_friction", float("nan")))],
        ["surface tension $\\gamma$", f"{fmtp(cap.get('surface_tension', float('nan')))} N/m"],
        ["liquid content $V_L$", f"{fmtp(100 * cap.get('liquid_content', float('nan')))} \\%"],
        ["bond radius multiplier $\\lambda$", fmtp(b.get("radius_multiplier", float("nan")))],
        ["bond Young's modulus $Y_b$", f"{fmtp(b.get('youngs_modulus', float('nan')) / 1e6)} MPa"],
        ["bond stiffness ratio $k_n/k_t$", fmtp(b.get("stiffness_ratio", float("nan")))],
        ["bond strength $\\sigma_b$", f"{fmtp(b.get('strength', float('nan')) / 1e6)} MPa"],
        ["bond radius reading $R_c$", tex_escape(b.get("radius_reading", "--"))],
    ]
    return tabular("lr", ["parameter", "value"], rows)


def _stage(scene, kind):
    """Settings of the first stage of type `kind` in a scene, {} if none."""
    for s in scene.get("stages", []):
        if s.get("type") == kind:
            return s
    return {}


def fidelity(run, comp_row, reference):
    """[(quantity, this profile, reference)] rows of the fidelity table, as printed cells."""
    scene = numeric(run.scene)
    ref_scene = numeric((reference or {}).get("scene"))
    d_mean = 0.5 * (scene["particles"]["diameter_min"] + scene["particles"]["diameter_max"])

    def ref(fn):
        if ref_scene is None:
            return "--"
        try:
            return fn()
        except (KeyError, TypeError):
            return "--"

    comp, ref_comp = _stage(scene, "compact"), _stage(ref_scene or {}, "compact")
    press, ref_press = _stage(scene, "compress"), _stage(ref_scene or {}, "compress")
    v_s = comp["velocity"] * math.sqrt(comp.get("mass_scaling", 1.0))

    def ref_d():
        rp = ref_scene["particles"]
        return 0.5 * (rp["diameter_min"] + rp["diameter_max"])

    cattrs, pattrs = run.stage_attrs("compact"), run.stage_attrs("compress")
    case = tex_escape(run.case)
    return [
        ["particle number $N$", fmt_int(scene["particles"]["count"]),
         ref(lambda: fmt_int(ref_scene["particles"]["count"]))],
        ["die diameter $D$ [mm]", fmtp(scene["die"]["diameter"] * 1e3),
         ref(lambda: fmtp(ref_scene["die"]["diameter"] * 1e3))],
        ["$D/\\langle d\\rangle$", fmt(scene["die"]["diameter"] / d_mean),
         ref(lambda: fmt(ref_scene["die"]["diameter"] / ref_d()))],
        ["mass scaling $s$ (die compaction)", fmtp(comp.get("mass_scaling", 1.0)),
         ref(lambda: fmtp(ref_comp.get("mass_scaling", 1.0)))],
        ["punch speed $v$, die compaction [mm/s]", fmtp(comp["velocity"] * 1e3),
         ref(lambda: fmtp(ref_comp["velocity"] * 1e3))],
        ["$v\\sqrt{s}$ [m/s]", fmt(v_s),
         ref(lambda: fmt(ref_comp["velocity"] * math.sqrt(ref_comp.get("mass_scaling", 1.0))))],
        ["punch speed, unconfined compression [m/s]", fmtp(press["velocity"]),
         ref(lambda: fmtp(ref_press["velocity"]))],
        ["axial strain rate [1/s]", fmt(float(pattrs.get("strain_rate", float("nan")))), "--"],
        ["time step / critical step", fmtp(scene["time_step"]["fraction"]),
         ref(lambda: fmtp(ref_scene["time_step"]["fraction"]))],
        ["time step, die compaction [s]", fmt(float(cattrs.get("dt", float("nan")))), "--"],
        ["time step, unconfined compression [s]", fmt(float(pattrs.get("dt", float("nan")))), "--"],
        [f"inertial number at $\\phi^*$ (case {case})",
         fmt(comp_row["inertial_number_at_target"]), "--"],
        [f"kinetic/elastic energy at $\\phi^*$ (case {case})",
         fmt(comp_row["energy_ratio_at_target"]), "--"],
    ]


def build(outdir, profile, case_paths, sweeps=(), reference=None):
    """Writes GENERATED into outdir; sweeps: [(name, key, [run paths])]. Returns the macros."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    runs = case_runs(case_paths)
    if not runs:
        raise ValueError("no case runs given")
    rows = [summarise(r) for r in runs]
    first_run, first_row = runs[0], rows[0]
    scene = numeric(first_run.scene)
    m = Macros()

    # The profile and its scene (case 1, or the first case given).
    p, c = scene["particles"], scene["contact"]
    cap, b = scene.get("capillary", {}), scene.get("bonds", {})
    d_mean = 0.5 * (p["diameter_min"] + p["diameter_max"])
    m.add("ProfileName", tex_escape(profile), "fidelity profile of every run")
    m.add("FirstCase", tex_escape(first_run.case), "case the scene numbers come from")
    m.add("ParticleCount", fmt_int(float(first_run.attrs.get("particles", p["count"]))))
    m.add("DieDiameterMM", fmtp(scene["die"]["diameter"] * 1e3))
    m.add("DieInMeanDiameters", fmt(scene["die"]["diameter"] / d_mean, 2))
    m.add("DiameterMinUM", fmtp(p["diameter_min"] * 1e6, 2))
    m.add("DiameterMaxUM", fmtp(p["diameter_max"] * 1e6, 2))
    m.add("ParticleDensity", fmtp(p["density"], 4), "kg/m^3")
    m.add("YoungsModulusGPa", fmtp(p["youngs_modulus"] / 1e9))
    m.add("PoissonRatio", fmtp(p["poisson_ratio"]))
    m.add("YieldPressureMPa", fmtp(c.get("yield_pressure", float("nan")) / 1e6))
    m.add("FrictionParticle", fmtp(c["friction_particle"]))
    m.add("FrictionWall", fmtp(c["friction_wall"]))
    m.add("RollingFriction", fmtp(c.get("rolling_friction", float("nan"))))
    m.add("SurfaceTension", fmtp(cap.get("surface_tension", float("nan"))), "N/m")
    m.add("LiquidContentPct", fmtp(100 * cap.get("liquid_content", float("nan"))))
    m.add("ContactAngle", fmtp(cap.get("contact_angle", 0.0)))
    s_min = float(first_run.attrs.get("capillary_s_min", float("nan")))
    m.add("CapillarySminNM", fmt(s_min * 1e9), "nm")
    m.add("BondRadiusMultiplier", fmtp(b.get("radius_multiplier", float("nan"))))
    m.add("BondYoungsModulusMPa", fmtp(b.get("youngs_modulus", float("nan")) / 1e6))
    m.add("BondStiffnessRatio", fmtp(b.get("stiffness_ratio", float("nan"))))
    m.add("BondStrengthMPa", fmtp(b.get("strength", float("nan")) / 1e6))
    m.add("BondRadiusReading", tex_escape(b.get("radius_reading", "--")))
    m.add("TimeStepFraction", fmtp(scene["time_step"]["fraction"]))
    m.add("Gravity", fmtp(scene.get("gravity", 0.0)))
    fill, comp = _stage(scene, "fill"), _stage(scene, "compact")
    unload, relax = _stage(scene, "unload"), _stage(scene, "relax")
    press = _stage(scene, "compress")
    m.add("FillPacking", fmtp(fill.get("packing", float("nan"))))
    m.add("FillGravityScale", fmtp(fill.get("gravity_scale", 1.0)))
    m.add("FillDamping", fmtp(fill.get("local_damping", float("nan"))))
    m.add("MassScaling", fmtp(comp.get("mass_scaling", 1.0)))
    m.add("PunchVelocityCompactMMs", fmtp(comp["velocity"] * 1e3))
    m.add("PunchVelocityUnloadMMs", fmtp(unload.get("velocity", float("nan")) * 1e3))
    m.add("VelocitySqrtScaling", fmt(comp["velocity"] * math.sqrt(comp.get("mass_scaling", 1.0))))
    packings = list(comp.get("snapshot_packings", []))
    for letter, value in zip("AB", packings):
        m.add(f"StagePacking{letter}", fmtp(value))
    m.add("RelaxSteps", fmt_int(relax.get("steps", 0)))
    m.add("RelaxDamping", fmtp(relax.get("local_damping", 0.0)))
    m.add("PunchVelocityCompress", fmtp(press["velocity"]), "m/s")
    m.add("FinalStrainPct", fmtp(100 * press.get("final_strain", float("nan"))))
    strains = [fmtp(100 * v) for v in press.get("snapshot_strains", [])]
    for k, value in enumerate(strains, start=1):
        m.add(f"SnapshotStrain{camel(str(k))}Pct", value)
    m.add("SnapshotStrainsPct", ", ".join(strains[:-1]) + (" and " if len(strains) > 1 else "")
          + (strains[-1] if strains else "--"), "the compress stage's snapshot strains, per cent")
    m.add("SnapshotCount", fmt_int(len(strains)))
    pattrs = first_run.stage_attrs("compress")
    m.add("StrainRate", fmt(float(pattrs.get("strain_rate", float("nan")))), "1/s")
    cattrs = first_run.stage_attrs("compact")
    m.add("TimeStepCompact", fmt(float(cattrs.get("dt", float("nan")))), "s")
    m.add("TimeStepCompress", fmt(float(pattrs.get("dt", float("nan")))), "s")
    # The solver's own definitions (run and stage attributes), quoted verbatim.
    m.add("PackingDefinition", tex_escape(first_run.attrs.get("packing_definition", "--")))
    # The stress of every figure and table is the study's (figures/bonds.py); the solver's own
    # stress (its time series, its `strength` attribute) is over the die area.
    m.add("StressDefinition", tex_escape(STRESS_DEFINITION))
    m.add("SolverStressDefinition", tex_escape(pattrs.get("stress_definition", "--")))
    m.add("StrainDefinition", tex_escape(pattrs.get("strain_definition", "--")))
    m.add("SolverVersion", tex_escape(first_run.attrs.get("solver_version", "--")))
    m.add("GitRevision", tex_escape(first_run.attrs.get("git_revision", "--")))
    m.add("CaseCount", fmt_int(len(rows)))

    # Per case.
    for run, r in zip(runs, rows):
        n = "Case" + camel(run.case)
        m.add(f"{n}TargetPacking", fmt(r["target_packing"]))
        m.add(f"{n}PackingReached", fmt(r["packing_reached"], 4))
        m.add(f"{n}PackingUnloaded", fmt(r["packing_after_unloading"]))
        m.add(f"{n}PackingBonded", fmt(r["packing_bonded"]))
        m.add(f"{n}ConsolidationPressureMPa", fmt(r["consolidation_pressure_pa"] / 1e6))
        m.add(f"{n}PunchForceN", fmt(r["upper_punch_force_n"]))
        m.add(f"{n}StrengthMPa", fmt(r["strength_pa"] / 1e6),
              "peak punch force / the compact's section at the start of the compression")
        m.add(f"{n}StrengthDieAreaMPa", fmt(r["strength_die_area_pa"] / 1e6),
              "peak punch force / (pi D^2/4): compress stage attribute strength")
        m.add(f"{n}StrengthAreaRatio", fmt(r["area_ratio"]),
              "strength over the compact's section / over the die area")
        m.add(f"{n}CompactRadiusUM", fmt(r["compact_radius_m"] * 1e6),
              "the compact's outer radius at the start of the compression, micrometres")
        m.add(f"{n}PeakStrainPct", fmt_pct(r["strain_at_peak"]))
        m.add(f"{n}BondsCreated", fmt_int(r["bonds_created"]))
        m.add(f"{n}BondsPerParticle", fmt(r["bonds_per_particle"]))
        m.add(f"{n}BrokenAtPeak", fmt_int(r["broken_tension_at_peak"] + r["broken_shear_at_peak"]))
        m.add(f"{n}BrokenPctAtPeak", fmt_pct(r["broken_fraction_at_peak"]))
        m.add(f"{n}BrokenTensionPctAtPeak", fmt_pct(r["broken_tension_fraction_at_peak"]))
        m.add(f"{n}BrokenShearPctAtPeak", fmt_pct(r["broken_shear_fraction_at_peak"]))
        m.add(f"{n}ShearSharePctAtPeak", fmt_pct(r["shear_share_at_peak"]))
        m.add(f"{n}BrokenPctEnd", fmt_pct(r["broken_fraction_end"]))
        m.add(f"{n}InertialNumber", fmt(r["inertial_number_at_target"]))
        m.add(f"{n}EnergyRatio", fmt(r["energy_ratio_at_target"]))
        m.add(f"{n}InertialNumberMax", fmt(r["inertial_number_max"]))
        m.add(f"{n}EnergyRatioMax", fmt(r["energy_ratio_max"]))
        m.add(f"{n}WallTimeS", fmt(r["wall_time_total_s"]))
        share = r["shear_share_at_peak"]
        m.add(f"{n}DominantMode", "--" if not math.isfinite(share) else
              ("shear" if share > 0.5 else "tension" if share < 0.5 else "tension and shear alike"))
    m.add("QuasiStaticSkipPct", fmtp(100 * summarise_compaction.SKIP_TRAVEL),
          "share of the punch travel left out of the quasi-static maxima, per cent")
    pressures = [r["consolidation_pressure_pa"] for r in rows]
    strengths = [r["strength_pa"] for r in rows]
    m.add("StrengthVsPressureTrend", trend_word(pressures, strengths))
    m.add("CaseStrengthMinMPa", fmt(min(strengths) / 1e6))
    m.add("CaseStrengthMaxMPa", fmt(max(strengths) / 1e6))
    m.add("CasePressureMinMPa", fmt(min(pressures) / 1e6))
    m.add("CasePressureMaxMPa", fmt(max(pressures) / 1e6))
    ratios = [r["area_ratio"] for r in rows]
    m.add("StrengthAreaRatioMin", fmt(min(ratios)), "strength_pa / strength_die_area_pa, cases")
    m.add("StrengthAreaRatioMax", fmt(max(ratios)))

    # Sweeps.
    sweep_tables, entries_sweeps = [], []
    for name, key, paths in sweeps:
        srows = []
        for path in paths:
            run = Run(path, case="1")
            r = summarise(run)
            r["value"] = float(scene_value(numeric(run.scene), key))
            r["_run"] = run
            srows.append(r)
        srows.sort(key=lambda r: r["value"])
        sweep_tables.append((name, key, srows))
        if not srows:
            continue
        symbol, divisor, unit = KEY_DISPLAY.get(key, (f"\\texttt{{{tex_escape(key)}}}", 1.0, ""))
        n = "Sweep" + camel(name)
        values = [r["value"] for r in srows]
        s = [r["strength_pa"] for r in srows]
        eps = [r["strain_at_peak"] for r in srows]
        m.add(f"{n}Points", fmt_int(len(srows)))
        m.add(f"{n}Symbol", symbol)
        m.add(f"{n}Unit", unit)
        m.add(f"{n}ValueMin", fmtp(values[0] / divisor))
        m.add(f"{n}ValueMax", fmtp(values[-1] / divisor))
        m.add(f"{n}StrengthAtMinMPa", fmt(s[0] / 1e6))
        m.add(f"{n}StrengthAtMaxMPa", fmt(s[-1] / 1e6))
        m.add(f"{n}StrengthRatio", fmt(s[-1] / s[0] if s[0] else float("nan")))
        m.add(f"{n}Trend", trend_word(values, s))
        m.add(f"{n}PeakStrainMinPct", fmt_pct(min(eps)))
        m.add(f"{n}PeakStrainMaxPct", fmt_pct(max(eps)))
        mean_eps = float(np.mean(eps))
        spread = (max(eps) - min(eps)) / mean_eps if mean_eps else float("nan")
        m.add(f"{n}PeakStrainSpreadPct", fmt_pct(spread),
              "(max - min) / mean of the peak strain, per cent")
        if len(srows) >= 3:
            fit = np.polyfit(values, s, 1)
            resid = np.asarray(s) - np.polyval(fit, values)
            ss = float(np.sum((np.asarray(s) - np.mean(s)) ** 2))
            r2 = 1.0 - float(np.sum(resid ** 2)) / ss if ss > 0 else float("nan")
            m.add(f"{n}LinearRsq", fmt(r2), "R^2 of a straight-line fit of strength vs value")
        else:
            m.add(f"{n}LinearRsq", "--")
        for r in srows:
            entries_sweeps.append((sweep_value_cell(key, r["value"]), r["_run"]))

    # Run times, from the manifests: every run once with the stages it ran itself; a saved state
    # a run continues (--start-from) adds the row of the run that saved it, once.
    entries = []
    seen_states, seen_runs = set(), set()

    def add_run(label, run_path):
        if str(run_path) in seen_runs:  # a sweep point that is a case run: in the case's row
            return
        seen_runs.add(str(run_path))
        m = manifest_of(run_path)
        state = m.get("started_from_state")
        if state and state not in seen_states:
            seen_states.add(state)
            try:
                add_run(state_label(state), Path(state).with_name("run.h5"))
            except FileNotFoundError:
                pass
        first = int(m.get("stages_inherited", 0)) if state else 0
        inherited = int(m.get("stage_steps_inherited", 0)) if state else 0
        if inherited and int(m["stages"][first]["steps"]) == inherited:
            first += 1  # it ended the saved run's compaction where that run had stopped it
        elif inherited:
            # it compacted on from the saved run's compaction: the stage's time before is that run's
            m = json.loads(json.dumps(m))
            saved = manifest_of(Path(state).with_name("run.h5"))
            m["stages"][first]["wall_time_s"] = max(0.0, float(m["stages"][first]["wall_time_s"]) -
                                                   float(saved["stages"][first]["wall_time_s"]))
        entries.append((label, m, first))

    for run in runs:
        add_run(f"case {tex_escape(run.case)}", run.path)
    for label, run in entries_sweeps:
        add_run(label, run.path)
    names, rt_rows, grand = runtime_rows(entries)
    m.add("RunCount", fmt_int(len(entries)))
    m.add("TotalWallTimeS", fmt(grand))
    m.add("TotalWallTimeMin", fmt(grand / 60.0))
    threads = sorted({int(e[1]["threads"]) for e in entries})
    m.add("ThreadsPerRun", ", ".join(str(t) for t in threads))
    m.add("ResumedRuns", fmt_int(sum(1 for e in entries if int(e[1].get("resumed", 0)))))

    # The reference set-up: the scene of the same case in the reference profile (Table 1).
    if reference and reference.get("scene"):
        rs = numeric(reference["scene"])
        rc = _stage(rs, "compact")
        m.add("RefProfileName", tex_escape(reference.get("name", "--")))
        m.add("RefParticleCount", fmt_int(rs["particles"]["count"]))
        m.add("RefDieDiameterMM", fmtp(rs["die"]["diameter"] * 1e3))
        m.add("RefMassScaling", fmtp(rc.get("mass_scaling", 1.0)))
        m.add("RefPunchVelocityCompactMMs", fmtp(rc.get("velocity", float("nan")) * 1e3))

    files = {
        "numbers.tex": m.text(f"Numbers of the {profile} profile, read from its runs."),
        "table_cases.tex": table_cases(rows),
        "table_sweeps.tex": table_sweeps(sweep_tables),
        "table_runtimes.tex": table_runtimes(names, rt_rows),
        "table_params.tex": table_params(scene),
        "profile.tex": tabular("lrr", ["quantity", f"profile \\texttt{{{tex_escape(profile)}}}",
                                       f"profile \\texttt{{{tex_escape(reference['name'])}}}"
                                       if reference else "reference"],
                               fidelity(first_run, first_row, reference)),
    }
    write_files(outdir, files)
    return m


def write_files(outdir, files):
    """Each {name: text} to outdir/name through a temporary name, renamed when written."""
    for fname, text in files.items():
        tmp = Path(outdir) / (fname + ".tmp")
        tmp.write_text(text)
        os.replace(tmp, Path(outdir) / fname)


def parse_args(argv):
    p = argparse.ArgumentParser(description="Generated LaTeX inputs of the paper.")
    p.add_argument("outdir")
    p.add_argument("--profile", required=True)
    p.add_argument("--cases", nargs="+", required=True, metavar="RUN.h5")
    p.add_argument("--sweep", nargs="+", action="append", default=[],
                   metavar="NAME KEY RUN.h5", help="a sweep: its name, scene key and runs")
    p.add_argument("--reference", metavar="CONFIG.yaml",
                   help="config of the study (studies/config.yaml): the reference set-up is the "
                        "first case's scene in its profile --reference-profile")
    p.add_argument("--reference-profile", default=REFERENCE_PROFILE)
    args = p.parse_args(argv)
    for s in args.sweep:
        if len(s) < 3:
            p.error(f"--sweep {' '.join(s)}: give NAME KEY RUN.h5 [RUN.h5 ...]")
    return args


def main(argv):
    if not argv:
        sys.exit(__doc__)
    args = parse_args(argv)
    reference = None
    if args.reference:
        config = yaml.safe_load(Path(args.reference).read_text())
        case = case_runs(args.cases)[0].case
        reference = {"name": args.reference_profile,
                     "scene": make_scene.from_config(config, args.reference_profile, case)}
    sweeps = [(s[0], s[1], s[2:]) for s in args.sweep]
    build(args.outdir, args.profile, args.cases, sweeps, reference)
    for name in GENERATED:
        print(Path(args.outdir) / name)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        sweeps = [(name, key, list(getattr(sm.input, f"sweep_{name}")))
                  for name, key in sm.params.sweeps]
        ref = sm.params.reference
        reference = {"name": ref["name"],
                     "scene": make_scene.build_scene(ref["base"], ref["profile"], ref["case"])}
        m = build(Path(sm.output.numbers).parent, sm.params.profile, list(sm.input.cases), sweeps,
                  reference)
        for name, (value, _) in m.items.items():
            log.write(f"{name} = {value}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
