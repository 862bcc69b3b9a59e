"""Writes the reference a rerun is checked against (scripts/compare_reference.py): the tables of
a profile's cases and sweeps, copied into docs/reference/<profile>/tables/, and a provenance file
docs/reference/<profile>/provenance.json (git revision and whether the tree had changes, the
solver's version line, the CPU's model name from lscpu, the date, and the run times the tables
hold). Paths in the tables (started_from_state) are written relative to the result directory.

Regenerate the smoke reference with one command (rule reference_tables, studies/reported.smk):
    snakemake -j2 reference --forcerun reference_tables --config profile=smoke results=results/reference-run

or, from tables already made:
    /usr/bin/python3 scripts/write_reference.py RESULTS/<profile> docs/reference/<profile>

Every file is written to a temporary name and renamed when complete.
"""
import datetime
import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))
REPO = _HERE.parent

import compare_reference  # noqa: E402 (relative_path: the paths the comparison reads)

# The tables of the cases and sweeps (not the accuracy-cost study's, nor the stability map's).
CASE_TABLES = ("compaction.csv", "strength.csv")


def _run(cmd):
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=30, cwd=REPO)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def cpu_model():
    text = _run(["lscpu"]) or ""
    for line in text.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return "unknown (lscpu gave no model name)"


def provenance(tables, profile):
    """The provenance record: where, when and from what the tables were made."""
    strength = pd.read_csv(tables["strength.csv"]) if "strength.csv" in tables else None
    wall = {}
    if strength is not None and "wall_time_total_s" in strength:
        wall["cases"] = {str(c): float(t) for c, t in zip(strength["case"],
                                                         strength["wall_time_total_s"])}
    for name, path in tables.items():
        if name.startswith("sweep_"):
            t = pd.read_csv(path)
            if "wall_time_compress_s" in t:
                wall[name[:-4]] = {f"{v:g}": float(s) for v, s in zip(t["value"],
                                                                        t["wall_time_compress_s"])}
    status = _run(["git", "status", "--porcelain", "--untracked-files=no"])
    return {
        "profile": profile,
        "git_revision": _run(["git", "rev-parse", "HEAD"]) or "unknown",
        "git_note": "git_revision: the repository's HEAD when the reference was written; "
                    "git_tree_modified: whether tracked files had uncommitted changes then; "
                    "solver_version: the revision the solver (build/dem) was built from",
        "git_tree_modified": bool(status) if status is not None else None,
        "solver_version": _run([str(REPO / "build" / "dem"), "--version"]) or "unknown",
        "cpu_model": cpu_model(),
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "tables": sorted(tables),
        "wall_time_s": {
            "note": "per case: the run's wall time, its saved fill and compaction included; per "
                    "sweep point: its bond and compression stages (it continues case 1's "
                    "compaction)",
            **wall,
        },
    }


def write_text(path, text):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write(tables, out_dir, profile, figures=()):
    """tables: {name: path of the result's table}; out_dir: docs/reference/<profile>;
    figures: PNG previews copied into out_dir/figures/ (the README shows them)."""
    out_dir = Path(out_dir)
    missing = [str(p) for p in tables.values() if not Path(p).is_file()]
    if missing:
        raise FileNotFoundError(f"no such table(s): {', '.join(missing)}")
    for name, path in sorted(tables.items()):
        path = Path(path)
        text = path.read_text()
        t = pd.read_csv(path, dtype=str, keep_default_na=False)
        for col in compare_reference.PATH_COLUMNS:
            if col in t.columns:  # relative to the result directory: the same in any rerun
                t[col] = [compare_reference.relative_path(v, path.parent) for v in t[col]]
                text = t.to_csv(index=False)
        write_text(out_dir / "tables" / name, text)
    for fig in figures:
        fig = Path(fig)
        dst = out_dir / "figures" / fig.name
        dst.parent.mkdir(parents=True, exist_ok=True)
        tmp = dst.with_name(dst.name + ".tmp")
        tmp.write_bytes(fig.read_bytes())
        tmp.replace(dst)
    write_text(out_dir / "provenance.json",
               json.dumps(provenance(tables, profile), indent=2) + "\n")
    return out_dir


def tables_of(result_dir):
    """{name: path} of the case and sweep tables of a result directory (results/<profile>)."""
    d = Path(result_dir) / "tables"
    names = list(CASE_TABLES) + sorted(p.name for p in d.glob("sweep_*.csv"))
    return {n: d / n for n in names}


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    result, out = Path(argv[0]), Path(argv[1])
    figures = sorted((result / "figures").glob("fig*.png"))
    try:
        written = write(tables_of(result), out, result.name, figures)
    except FileNotFoundError as e:
        sys.exit(f"write_reference.py: {e}")
    print(written)


def run_from_snakemake(sm):
    tables = {Path(p).name: p for p in sm.input.tables}
    with open(sm.log[0], "w") as log:
        out = write(tables, Path(sm.output.provenance).parent, sm.params.profile,
                    list(sm.input.figures))
        log.write(f"wrote {out}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
