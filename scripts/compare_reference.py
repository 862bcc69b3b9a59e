"""Checks a rerun against a committed reference: a result directory's tables against
docs/reference/<profile>/tables/ (scripts/write_reference.py, rule reference_tables, writes it).

    /usr/bin/python3 scripts/compare_reference.py RESULT REFERENCE [--scatter FIDELITY.csv]

RESULT: a profile's result directory (results/<profile>, with tables/ in it) or its tables/
directory; REFERENCE: the same for the reference (docs/reference/<profile>). Every table of the
reference (tables/*.csv) is compared with the result's table of the same name, row by row (rows
matched by their key columns: case; sweep and value for a sweep table), column by column. Per
quantity (table and column) one line, the worst of its rows:

  equal bits           every value the same as printed in the CSV (the tables hold 6
                       significant figures: the same bits to that precision)
  within seed scatter  not equal, but |ours - reference| <= 2 x the seed scatter (the accuracy-
                       cost study's std/mean at the profile's own setting, fidelity.csv, times
                       the reference value), for the quantities whose scatter the study measured
                       (SCATTER_OF); the others must be equal
  different            anything else, and a row or column of the reference the result lacks
  not compared         run times and other cost columns (wall_time_*, cpu_time, ...)

Exits 0 when nothing is different, 1 when something is (or a table, row or column is missing),
2 on bad input (no such directory, an unreadable table). Paths in a table (started_from_state) are
compared relative to their result directory. The scatter table defaults to the reference profile's own
(its provenance.json names the profile): docs/figures/fidelity_at_scale.csv for `paper` (the study
at the paper's scale, two seeds), docs/figures/fidelity.csv for the others (the accuracy-cost
study as committed, measured on the smoke profile); --scatter none: none, every quantity must then
be equal.
"""
import argparse
import json
import math
import sys
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCATTER = REPO / "docs" / "figures" / "fidelity.csv"
# A profile whose own seed scatter was measured apart: the study at the paper's scale (two seeds
# of the paper profile's case 1) for the paper profile.
PROFILE_SCATTER = {"paper": REPO / "docs" / "figures" / "fidelity_at_scale.csv"}
KEY_COLUMNS = ("sweep", "key", "value", "case")  # those a table has identify its rows
PATH_COLUMNS = ("started_from_state",)
# A column measured with the seed scatter of an output of the accuracy-cost study (fidelity.csv).
SCATTER_OF = {
    "consolidation_pressure_pa": "consolidation_pressure_pa",
    "upper_punch_force_n": "consolidation_pressure_pa",
    "strength_pa": "strength_pa",
    "strength_die_area_pa": "strength_pa",
    "strain_at_peak": "strain_at_peak",
    "broken_fraction_at_peak": "broken_fraction_at_peak",
    "broken_tension_at_peak": "broken_fraction_at_peak",
    "broken_shear_at_peak": "broken_fraction_at_peak",
}
EQUAL, WITHIN, DIFFERENT, SKIPPED = ("equal bits", "within seed scatter", "different",
                                     "not compared")
RANK = {SKIPPED: 0, EQUAL: 1, WITHIN: 2, DIFFERENT: 3}


class BadInput(Exception):
    pass


def is_cost(column):
    """Run-time and cost columns: they change from run to run and are never compared."""
    return (column.startswith("wall_time") or "cpu_time" in column
            or column.endswith("steps_per_s") or column == "cost_s")


def tables_dir(path):
    path = Path(path)
    if (path / "tables").is_dir():
        return path / "tables"
    if path.is_dir() and path.name == "tables":
        return path
    raise BadInput(f"{path}: neither a result directory with tables/ in it nor a tables/ "
                   "directory")


def relative_path(value, tables):
    """A path a table holds, relative to the result directory of `tables` (tables/..): the
    same state in another result directory reads the same."""
    if not isinstance(value, str) or not value:
        return value
    root = str(tables.parent.resolve()).rstrip("/") + "/"
    text = str(Path(value).resolve()) if Path(value).is_absolute() else value
    if text.startswith(root):
        return text[len(root):]
    # a path of another result directory: keep it from its profile directory down
    parts = Path(value).parts
    for marker in ("compacted", "fill", "sweeps"):
        if marker in parts:
            return str(Path(*parts[parts.index(marker):]))
    return value


def read(path, tables):
    try:
        t = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: not a readable CSV ({e})") from None
    for col in PATH_COLUMNS:
        if col in t.columns:
            t[col] = [relative_path(v, tables) for v in t[col]]
    keys = [c for c in KEY_COLUMNS if c in t.columns]
    if keys and t.duplicated(subset=keys).any():
        raise BadInput(f"{path}: rows with the same key ({', '.join(keys)}): cannot match rows")
    return t, keys


def scatters(path):
    """{output: relative seed scatter} at the profile's own setting (factor 1, several seeds)."""
    if path is None:
        return {}, "none"
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"{path}: no such scatter table (fidelity.csv of the accuracy-cost study; "
                       "--scatter none for none)")
    t = pd.read_csv(path)
    if not {"factor", "n_seeds"} <= set(t.columns):
        raise BadInput(f"{path}: columns factor, n_seeds missing: not an accuracy-cost table")
    base = t[(t["factor"].astype(float) == 1.0) & (t["n_seeds"] > 1)]
    if base.empty:
        return {}, f"none ({path} has no row at factor 1 with more than one seed)"
    row = base.iloc[0]
    out = {c[: -len("_scatter")]: float(row[c]) for c in t.columns if c.endswith("_scatter")}
    return out, f"{path} ({int(row['n_seeds'])} seeds)"


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def compare_value(ref, ours, column, rel):
    """(verdict, note) of one cell."""
    if ref == ours:
        return EQUAL, ""
    a, b = number(ref), number(ours)
    if a is None or b is None:
        return DIFFERENT, f"{ref!r} -> {ours!r}"
    if math.isnan(a) and math.isnan(b):
        return EQUAL, ""
    if a == b:  # the same number, printed differently (1e+07 / 10000000)
        return EQUAL, ""
    change = (b - a) / abs(a) if a else math.inf
    note = f"{ref} -> {ours} ({100.0 * change:+.3g} %)"
    if rel is not None and math.isfinite(b) and abs(b - a) <= 2.0 * rel * abs(a):
        return WITHIN, note + f", 2 x scatter {200.0 * rel:.3g} %"
    if rel is None:
        return DIFFERENT, note + " (no seed scatter known for this quantity: must be equal)"
    return DIFFERENT, note + f", more than 2 x scatter {200.0 * rel:.3g} %"


def compare(result, reference, scatter_path=DEFAULT_SCATTER, out=sys.stdout):
    """Prints a line per quantity; returns the number of different or missing quantities."""
    res_tables, ref_tables = tables_dir(result), tables_dir(reference)
    refs = sorted(ref_tables.glob("*.csv"))
    if not refs:
        raise BadInput(f"{ref_tables}: no tables (*.csv) to compare with")
    rel, source = scatters(scatter_path)
    print(f"reference {ref_tables}\nresult    {res_tables}\nseed scatter: {source}", file=out)
    failures = 0
    for ref_path in refs:
        name = ref_path.name
        res_path = res_tables / name
        if not res_path.is_file():
            print(f"{name}: {DIFFERENT}: table missing from the result ({res_path})", file=out)
            failures += 1
            continue
        ref, keys = read(ref_path, ref_tables)
        res, res_keys = read(res_path, res_tables)
        if keys != res_keys:
            print(f"{name}: {DIFFERENT}: key columns {res_keys} != the reference's {keys}",
                  file=out)
            failures += 1
            continue
        ref_rows = {tuple(r[k] for k in keys): r for _, r in ref.iterrows()} if keys else \
            {(str(i),): r for i, r in ref.iterrows()}
        res_rows = {tuple(r[k] for k in keys): r for _, r in res.iterrows()} if keys else \
            {(str(i),): r for i, r in res.iterrows()}
        for key in ref_rows:
            if key not in res_rows:
                print(f"{name} row {dict(zip(keys, key))}: {DIFFERENT}: row missing from the "
                      "result", file=out)
                failures += 1
        for column in ref.columns:
            if column in keys:
                continue
            if is_cost(column):
                print(f"{name} {column}: {SKIPPED} (run time)", file=out)
                continue
            if column not in res.columns:
                print(f"{name} {column}: {DIFFERENT}: column missing from the result", file=out)
                failures += 1
                continue
            r = rel.get(SCATTER_OF.get(column, ""))
            worst, notes = EQUAL, []
            for key, ref_row in ref_rows.items():
                if key not in res_rows:
                    continue
                verdict, note = compare_value(ref_row[column], res_rows[key][column], column, r)
                if RANK[verdict] > RANK[worst]:
                    worst = verdict
                if note:
                    notes.append(f"[{', '.join(f'{k}={v}' for k, v in zip(keys, key))}] {note}")
            line = f"{name} {column}: {worst}"
            if notes and worst != EQUAL:
                line += "\n    " + "\n    ".join(notes)
            print(line, file=out)
            failures += worst == DIFFERENT
        for column in res.columns:
            if column not in ref.columns:
                print(f"{name} {column}: new in the result, not in the reference (not compared)",
                      file=out)
    print(f"{failures} quantit{'y' if failures == 1 else 'ies'} different or missing" if failures
          else "no quantity different", file=out)
    return failures


def reference_profile(reference):
    """The profile a reference directory was written for (its provenance.json), or None."""
    ref = Path(reference)
    for d in (ref, ref.parent):
        try:
            return json.loads((d / "provenance.json").read_text()).get("profile")
        except (OSError, ValueError, AttributeError):
            continue
    return None


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("result", help="results/<profile> (or its tables/)")
    p.add_argument("reference", help="docs/reference/<profile> (or its tables/)")
    p.add_argument("--scatter",
                   help="fidelity.csv with the seed scatter; 'none' for none (default: the "
                        f"reference profile's own, {', '.join(f'{k}: {v.relative_to(REPO)}' for k, v in PROFILE_SCATTER.items())}; "
                        f"else {DEFAULT_SCATTER.relative_to(REPO)})")
    a = p.parse_args(argv)
    if a.scatter is None:
        a.scatter = str(PROFILE_SCATTER.get(reference_profile(a.reference), DEFAULT_SCATTER))
    scatter = None if a.scatter.lower() == "none" else a.scatter
    try:
        failures = compare(a.result, a.reference, scatter)
    except BadInput as e:
        print(f"compare_reference.py: {e}", file=sys.stderr)
        return 2
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
