"""The paper's "reproduced vs reported" table and its numbers, from tables/reported.csv
(studies/summarise_reported.py). Files written into OUTDIR:

  table_reported.tex     tabular: per published value or claim of He et al. (2015) the quantity,
                         where the paper reports it, the published value, ours (+- the scatter,
                         or "one seed"), ours - published and the verdict.
  reported_numbers.tex   \\newcommand macros: the number of rows, of rows that agree, differ or
                         are neither (one seed, not comparable, not tested); the scatter's source;
                         the published values the text quotes (studies/published.py: Table 2's
                         die and bore, case 1's force and pressure, and the force over the die
                         and over the bore); with ROLLING.csv (docs/figures/rolling_at_scale.csv,
                         the rolling law's reading at the paper's scale, seed 1) per case and
                         rolling law RollingAtScale<Law>Case<N>PcMPa, ...ChangePct (against the
                         paper's constant torque), ...VsTableTwoPct and ...StageAChangePct.

Numbers are printed as paper/make_tables.py prints them (fmt: 3 significant figures).

Snakemake script (rule paper_reported_table), or:
    /usr/bin/python3 paper/make_reported_table.py OUTDIR REPORTED.csv [ROLLING.csv]
"""
import math
import re
import sys
from pathlib import Path

import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))
sys.path.insert(0, str(_HERE.parent / "studies"))

from make_tables import Macros, fmt, fmtp, tabular, tex_escape, write_files  # noqa: E402
import published  # noqa: E402 (the paper's values and their source)

GENERATED = ("table_reported.tex", "reported_numbers.tex")
REPORTED_COLUMNS = ("id", "quantity", "source", "unit", "published", "published_text", "ours",
                    "scatter", "scatter_source", "difference", "verdict")
UNIT_TEX = {"MPa": "\\,MPa", "%": "\\,\\%", "": ""}


def _finite(x):
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def read(path, columns, what):
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (the {what} table)")
    t = pd.read_csv(path, keep_default_na=False, na_values=[""])
    missing = [c for c in columns if c not in t.columns]
    if missing:
        raise ValueError(f"{path}: column(s) {', '.join(missing)} missing (the {what} table)")
    if t.empty:
        raise ValueError(f"{path}: no rows (the {what} table)")
    return t


_SYMBOLS = {"R\\textasciicircum{}2": "$R^2$", "lambda\\textasciicircum{}n": "$\\lambda^n$",
            "sigma\\_b": "$\\sigma_b$", "lambda": "$\\lambda$", "\\textasciitilde{}": "$\\sim$",
            "exponent n": "exponent $n$"}
_SYMBOL = re.compile("|".join(re.escape(k) for k in sorted(_SYMBOLS, key=len, reverse=True)))


def pretty(text):
    """Text of reported.csv as LaTeX: escaped, with its symbols in math (one pass)."""
    return _SYMBOL.sub(lambda m: _SYMBOLS[m.group()], tex_escape(text))


def cells(row):
    """[quantity, source, published, ours, difference, verdict] of one row, as LaTeX."""
    unit = UNIT_TEX.get(str(row["unit"]) if isinstance(row["unit"], str) else "",
                        f"\\,{tex_escape(row['unit'])}")
    if _finite(row["published"]):
        published = tex_escape(row["published_text"]) + unit
    else:
        published = tex_escape(row["published_text"])
    if _finite(row["ours"]):
        ours = fmt(row["ours"], 4 if row["scatter_source"] == "prescribed input" else 3)
        if _finite(row["scatter"]):
            ours += f" $\\pm$ {fmt(row['scatter'], 2)}"
        elif row["scatter_source"] == "one seed":
            ours += " (one seed)"
        ours += unit
    else:
        ours = "--"
    diff = fmt(row["difference"], 2) + unit if _finite(row["difference"]) else "--"
    return [pretty(row["quantity"]), tex_escape(row["source"]), published, ours, diff,
            pretty(row["verdict"])]


def table(reported):
    return tabular("p{0.28\\linewidth}lllrp{0.2\\linewidth}",
                   ["quantity", "in \\cite{he2015}", "published", "ours", "ours $-$ published",
                    "verdict"],
                   [cells(r) for _, r in reported.iterrows()]).replace(
        "paper/make_tables.py", "paper/make_reported_table.py", 1)


def numbers(reported):
    m = Macros()
    verdicts = reported["verdict"].astype(str)
    m.add("ReportedRows", str(len(reported)))
    m.add("ReportedAgree", str(int(verdicts.str.startswith("agrees").sum())),
          "rows whose verdict starts with 'agrees'")
    m.add("ReportedDiffer", str(int(verdicts.str.startswith("differs").sum())),
          "rows whose verdict starts with 'differs'")
    m.add("ReportedOther", str(int((~verdicts.str.startswith("agrees")
                                    & ~verdicts.str.startswith("differs")).sum())),
          "rows neither agreeing nor differing: one seed, not comparable, not tested")
    sources = sorted({s for s in reported["scatter_source"].astype(str)
                      if s.startswith("seed scatter")})
    m.add("ReportedScatterSource", tex_escape("; ".join(sources) if sources else "one seed"))
    # Published values (not runs): Table 2's pressures are force over a 1/2 inch bore.
    one = published.TABLE2["1"]
    die, bore = published.TABLE2_DIE_DIAMETER_M, published.TABLE2_BORE_DIAMETER_M
    m.add("PublishedDieMM", fmtp(die * 1e3), "Table 2 of he2015: the experiments' die")
    m.add("PublishedBoreMM", fmtp(bore * 1e3), "the bore of Table 2's pressures (1/2 inch)")
    m.add("PublishedCaseOneForceKN", fmtp(one["force_n"] / 1e3))
    m.add("PublishedCaseOnePressureMPa", f"{one['pressure_pa'] / 1e6:.2f}")
    m.add("PublishedCaseOneForceOverDieMPa", fmt(one["force_n"] / (math.pi * die ** 2 / 4) / 1e6),
          "4 kN / (pi (12.5 mm)^2 / 4)")
    m.add("PublishedCaseOneForceOverBoreMPa", fmt(one["force_n"] / (math.pi * bore ** 2 / 4) / 1e6),
          "4 kN / (pi (12.7 mm)^2 / 4)")
    m.add("PublishedPeakStrainPct", fmtp(100.0 * published.PEAK_STRAIN))
    return m


ROLLING_COLUMNS = ("case", "rolling", "consolidation_pressure_pa", "pressure_at_stage_a_pa")
ROLLING_NAMES = {"constant_torque": "ConstantTorque", "epsd": "Epsd", "off": "Off"}
CASE_WORDS = {1: "One", 2: "Two", 3: "Three"}


def rolling_numbers(m, rolling):
    """The rolling law's reading at scale: p_c per case and law, its change against the paper's
    constant torque of the same case, against Table 2, and the change of stage A's pressure."""
    paper = rolling[rolling["rolling"] == "constant_torque"].set_index("case")
    for _, r in rolling.iterrows():
        case, law = int(r["case"]), str(r["rolling"])
        if law not in ROLLING_NAMES:
            raise ValueError(f"rolling_at_scale: rolling {law!r} is not one of {sorted(ROLLING_NAMES)}")
        if case not in CASE_WORDS:
            raise ValueError(f"rolling_at_scale: case {case} is not one of {sorted(CASE_WORDS)}")
        name = f"RollingAtScale{ROLLING_NAMES[law]}Case{CASE_WORDS[case]}"
        pc = float(r["consolidation_pressure_pa"])
        m.add(f"{name}PcMPa", fmt(pc / 1e6), f"case {case}, rolling {law}, seed 1, 20 mean diameters")
        if case in paper.index and law != "constant_torque":
            ref = float(paper.loc[case, "consolidation_pressure_pa"])
            m.add(f"{name}ChangePct", f"{100 * (pc / ref - 1):+.0f}", "against the constant torque")
            pa, pa_ref = float(r["pressure_at_stage_a_pa"]), float(paper.loc[case, "pressure_at_stage_a_pa"])
            m.add(f"{name}StageAChangePct", f"{100 * (pa / pa_ref - 1):+.0f}")
        pub = published.TABLE2.get(str(case))
        if pub:
            m.add(f"{name}VsTableTwoPct", f"{100 * (pc / pub['pressure_pa'] - 1):+.0f}",
                  f"against Table 2's {pub['pressure_pa'] / 1e6:.2f} MPa")


def build(outdir, reported_csv, rolling_csv=None):
    reported = read(reported_csv, REPORTED_COLUMNS, "reproduced-vs-reported (reported.csv)")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    m = numbers(reported)
    if rolling_csv:
        rolling_numbers(m, read(rolling_csv, ROLLING_COLUMNS, "the rolling law at scale (rolling_at_scale.csv)"))
    text = m.text("Reproduced vs reported, read from reported.csv.")
    write_files(outdir, {
        "table_reported.tex": table(reported),
        "reported_numbers.tex": text.replace("paper/make_tables.py", "paper/make_reported_table.py",
                                             1),
    })
    return m


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    try:
        build(*argv)
    except (FileNotFoundError, ValueError) as e:
        sys.exit(f"make_reported_table.py: {e}")
    for name in GENERATED:
        print(Path(argv[0]) / name)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        m = build(Path(sm.output.table).parent, sm.input.reported, sm.input.get("rolling"))
        for name, (value, _) in m.items.items():
            log.write(f"{name} = {value}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
