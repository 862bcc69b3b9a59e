"""Where the wall time of a result set went: every run under a results directory once, with the
stages it ran itself (a run that continues a saved state, --start-from, repeats that state's
stages in its manifest, and the steps of a compaction it continues; they are counted in the row
of the run that saved it).

    /usr/bin/python3 bench/run_times.py results/preview [more dirs ...] [--csv OUT.csv]

Prints one line per kind of run (shared fills, compactions, case runs, sweep points, accuracy-
cost settings, ...) with its count, wall time and steps, and the total; --csv writes one row per
run: dir, kind, threads, particles, own stages, own steps, own wall time [s], CPU time of the
run with what it continues [s].
"""
import argparse
import csv
import json
import sys
from pathlib import Path

KINDS = ("fill", "compaction", "compacted", "case", "sweeps", "fidelity")


def kind_of(path, root):
    parts = path.relative_to(root).parts
    for k in KINDS:
        if k in parts or any(p.startswith(k) for p in parts[:1]):
            return k
    return parts[0] if parts else "?"


def saved_wall(m):
    """Wall time of the run whose saved state run `m` continues (its manifest is beside the
    state), with what that one continues: a run's wall_time_s counts them all."""
    state = m.get("started_from_state")
    if not state:
        return 0.0
    saved = Path(state).with_name("run.manifest.json")
    if not saved.is_file():
        sys.exit(f"{saved}: missing (the run that saved {state})")
    return float(json.loads(saved.read_text())["wall_time_s"])


def own_rows(root):
    rows = []
    for m_path in sorted(root.rglob("run.manifest.json")):
        m = json.loads(m_path.read_text())
        first = int(m.get("stages_inherited", 0)) if m.get("started_from_state") else 0
        own = m["stages"][first:]
        rows.append({
            "dir": str(m_path.parent.relative_to(root.parent)),
            "kind": kind_of(m_path.parent, root),
            "threads": int(m["threads"]),
            "particles": int(m["particles"]),
            "stages": " ".join(s["name"] for s in own),
            # a run that continues an open compaction (--save-state-open) took only the steps
            # of that stage the state had not
            "steps": sum(int(s["steps"]) for s in own) - int(m.get("stage_steps_inherited", 0)),
            "wall_time_s": float(m["wall_time_s"]) - saved_wall(m),
            "cpu_time_s": float(m.get("cpu_time_s", float("nan"))),
        })
    return rows


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path)
    ap.add_argument("--csv", type=Path)
    args = ap.parse_args(argv)
    rows = []
    for d in args.dirs:
        if not d.is_dir():
            ap.error(f"{d}: not a directory")
        rows += own_rows(d)
    if not rows:
        ap.error("no run.manifest.json under " + ", ".join(map(str, args.dirs)))
    total = 0.0
    print(f"{'kind':<12}{'runs':>6}{'wall [s]':>12}{'steps':>14}")
    for k in sorted({r["kind"] for r in rows}):
        sel = [r for r in rows if r["kind"] == k]
        wall = sum(r["wall_time_s"] for r in sel)
        total += wall
        print(f"{k:<12}{len(sel):>6}{wall:>12.0f}{sum(r['steps'] for r in sel):>14.3g}")
    print(f"{'total':<12}{len(rows):>6}{total:>12.0f}")
    if args.csv:
        tmp = args.csv.with_name(f".{args.csv.name}.tmp")
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        tmp.replace(args.csv)


if __name__ == "__main__":
    main(sys.argv[1:])
