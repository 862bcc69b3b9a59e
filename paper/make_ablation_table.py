"""The paper's ablation inputs, from tables/ablation.csv (nothing typed by hand).

Writes into OUTDIR:
  table_ablation.tex    one row per variant of the time-step ablation: what it changes, and for
                        the consolidation pressure and the strength the seed mean at the
                        profile's step (factor 1), the change from that step to the finest
                        (% +- one standard error) and the fitted limit as dt -> 0 with its order
                        ("flat": no trend beyond two standard errors; "none": no converging fit)
  ablation_numbers.tex  macros: per variant and output the change (factor 1 -> finest) and its
                        standard error [%], the fractions compared, the seeds

Snakemake script (rule paper_ablation_table), or:
    /usr/bin/python3 paper/make_ablation_table.py OUTDIR ABLATION.csv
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

OUTPUTS = (("consolidation_pressure_pa", "$p_c$", 1e-6), ("strength_pa", "$\\sigma_c$", 1e-6))
GENERATED = ("table_ablation.tex", "ablation_numbers.tex")


def _pm(value, se, sig=3):
    if not math.isfinite(value):
        return "--"
    cell = fmt(value, sig)
    return cell + (f"$\\pm${fmt(se, 2)}" if math.isfinite(se) and se > 0 else "")


def _limit(r, x, scale):
    if not bool(r[f"{x}_converging"]):
        return "none"
    lim = _pm(scale * float(r[f"{x}_limit"]), scale * float(r[f"{x}_limit_se"]))
    order = float(r[f"{x}_order"])
    return lim + (" (flat)" if not math.isfinite(order) else f" ($p$={fmt(order, 2)})")


def _rows(t):
    """(variant, its factor-1 row, its finest row) in the table's order."""
    for variant, g in t.groupby("variant", sort=False):
        one = g[g["factor"] == 1.0]
        if one.empty:
            continue
        yield variant, one.iloc[0], g.sort_values("factor").iloc[0]


def table_ablation(t):
    rows = []
    for variant, one, finest in _rows(t):
        n = int(one["n_seeds"])
        cells = [tex_escape(variant.replace("_", " ")),
                 tex_escape(str(one["changes"])) if isinstance(one["changes"], str) else "--"]
        for x, _lab, scale in OUTPUTS:
            sd = float(one[f"{x}_scatter"]) * abs(float(one[x]))
            cells.append(_pm(scale * float(one[x]), scale * sd / math.sqrt(n) if n > 1 else math.nan))
            # the change going from the profile's step to the finest: (finest - one) / one;
            # its standard error is the table's (the same two seed scatters)
            ch = (float(finest[x]) - float(one[x])) / float(one[x])
            se = float(one[f"{x}_change_se"])
            cells.append(f"{100 * ch:+.1f}$\\pm${100 * se:.1f}" if math.isfinite(se) else "--")
            cells.append(_limit(one, x, scale))
        rows.append(cells)
    head = ["variant", "changes"]
    for _x, lab, _s in OUTPUTS:
        head += [f"{lab} [MPa]", "$\\to$ finest [\\%]", "limit [MPa]"]
    return tabular("ll" + "rrr" * len(OUTPUTS), head, rows)


def numbers(t):
    m = Macros()
    dt = t.groupby("factor")["dt_fraction"].mean()
    m.add("AblationFraction", fmt(float(dt.loc[1.0]), 2), "the profile's time-step fraction")
    m.add("AblationFinestFraction", fmt(float(dt.min()), 2), "the finest fraction of the study")
    m.add("AblationSeeds", f"{int(t['n_seeds'].max())}", "seeds per setting")
    m.add("AblationVariants", f"{t['variant'].nunique()}", "variants")
    for variant, one, finest in _rows(t):
        for x, _lab, _s in OUTPUTS:
            ch = (float(finest[x]) - float(one[x])) / float(one[x])
            name = f"Ablation{camel(variant)}{camel(x.replace('_pa', ''))}"
            m.add(f"{name}ChangePct", f"{100 * ch:+.1f}", "factor 1 -> finest step [%]")
            m.add(f"{name}ChangeSePct", f"{100 * float(one[f'{x}_change_se']):.1f}")
    return m


def build(outdir, ablation_csv):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    t = pd.read_csv(ablation_csv)
    m = numbers(t)
    write_files(outdir, {"table_ablation.tex": table_ablation(t),
                         "ablation_numbers.tex": m.text("Numbers of the time-step ablation.")})
    return m


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    build(argv[0], argv[1])
    for name in GENERATED:
        print(Path(argv[0]) / name)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        m = build(Path(sm.output.table).parent, sm.input.table)
        for name, (value, _) in m.items.items():
            log.write(f"{name} = {value}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
