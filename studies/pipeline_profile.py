"""Which jobs of a pipeline run ran when, on how many cores, and where cores sat idle.

Reads the statistics Snakemake writes with `--stats STATS.json` (each job's outputs, start to the
second, duration and the cores it asked for) and, for the solver's runs, the run file's own
record (its threads and CPU time). Writes

  PREFIX.csv   one row per job: job (its first output, relative to the results directory),
               group (the kind of job: fill, compaction, case run, fidelity, sweep, figure ...),
               start_s, end_s, wall_s (from the pipeline's start), cores (asked for), threads (the
               solver's, 0 for other jobs), cpu_s (the solver's own CPU time, without that of a saved
               state it continues; NaN otherwise)
  PREFIX.png   a Gantt chart: one bar per job, on the core lanes it held, and the cores in use
  PREFIX.txt   the summary: wall time, core-seconds held against cores x wall (the occupancy),
               the CPU the solver's runs used against what they held, the idle spells of a core
               longer than MIN_GAP_S

Usage: /usr/bin/python3 studies/pipeline_profile.py STATS.json PREFIX [CORES]
"""
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "figures"))

MIN_GAP_S = 5.0
GROUPS = (  # (path fragment, group): the first that matches
    ("/fill/", "fill"), ("/compaction/", "compaction"), ("/compacted/", "compaction"), ("/fidelity/", "accuracy-cost study"),
    ("/ablation/", "ablation"), ("/sweeps/", "bond sweep"), ("/stability", "stability map"),
    ("/figures/", "figure"), ("/tables/", "table"), ("/brazilian/", "Brazilian test"),
    ("/case", "case run"), ("/paper/", "paper"),
    ("build/", "build"),
)


def _group(path):
    if path.endswith("scene.yaml"):
        return "scene"
    for frag, name in GROUPS:
        if frag in path:
            return name
    return "other"


def _saved_cpu(run, state):
    """CPU time of the run that saved `state` (its manifest is beside it), with what that one
    continues: a run's cpu_time_s counts them all. The state's path is as the run was given it,
    relative to the pipeline's directory: looked up from there or from the run file's ancestors."""
    state = Path(state)
    bases = [Path.cwd()] + ([] if state.is_absolute() else list(Path(run).resolve().parents))
    for base in bases:
        saved = (base / state).with_name("run.manifest.json")
        if saved.is_file():
            return float(json.loads(saved.read_text()).get("cpu_time_s", math.nan))
    return math.nan


def _run_record(path):
    """(threads, cpu_s) of a solver run file, (0, NaN) for anything else. cpu_s is the run's
    own: a run that continues a saved state (--start-from) less the CPU time of the run that
    saved it (NaN where that run's manifest is not found)."""
    if not path.endswith("run.h5") or not Path(path).exists():
        return 0, math.nan
    import h5py  # noqa: PLC0415 (only the runs need it)
    with h5py.File(path, "r") as f:
        a = f.attrs
        threads, cpu = int(float(a.get("threads", 0))), float(a.get("cpu_time_s", math.nan))
    manifest = Path(path).with_name("run.manifest.json")
    if manifest.is_file():
        state = json.loads(manifest.read_text()).get("started_from_state")
        if state:
            cpu -= _saved_cpu(path, state)
    return threads, cpu


def jobs(stats):
    """One row per job (the outputs of a job share its start and stop)."""
    by_job = {}
    for out, s in stats["files"].items():
        start = time.mktime(time.strptime(s["start-time"]))
        stop = start + float(s["duration"])
        key = (start, stop, int(s.get("resources", {}).get("_cores", 1)))
        by_job.setdefault(key, []).append(out)
    rows = []
    for (start, stop, cores), outs in by_job.items():
        outs = sorted(outs, key=lambda o: (not o.endswith("run.h5"), o))
        threads, cpu = 0, math.nan
        for o in outs:
            threads, cpu = _run_record(o)
            if threads:
                break
        rows.append({"job": outs[0], "group": _group(outs[0]), "start": start, "stop": stop,
                     "cores": cores, "threads": threads, "cpu_s": cpu})
    t = pd.DataFrame(rows).sort_values(["start", "stop"]).reset_index(drop=True)
    absolute = [j for j in t["job"] if j.startswith("/")]
    if len(absolute) > 1:  # relative to the results directory
        root = os.path.commonpath(absolute)
        t["job"] = [os.path.relpath(j, root) if j.startswith("/") else j for j in t["job"]]
    t0 = t["start"].min()
    t["start_s"] = t["start"] - t0
    t["end_s"] = t["stop"] - t0
    t["wall_s"] = t["end_s"] - t["start_s"]
    return t.drop(columns=["start", "stop"])


def lanes(t, cores):
    """A core lane for each job (greedy, by start): the lanes [lane, lane + cores) it held."""
    free_at = [0.0] * cores
    out = []
    for _, r in t.iterrows():
        need = min(int(r["cores"]), cores)
        order = sorted(range(cores), key=lambda k: free_at[k])
        got = sorted(order[:need])
        for k in got:
            free_at[k] = max(free_at[k], r["end_s"])
        out.append(got)
    return out


def occupancy(t, cores, total):
    """Cores in use over time: (times, cores in use) as a step function, and the idle spells
    (start, end, idle cores) longer than MIN_GAP_S."""
    edges = sorted(set([0.0, total] + list(t["start_s"]) + list(t["end_s"])))
    used = []
    for a, b in zip(edges[:-1], edges[1:]):
        mid = 0.5 * (a + b)
        run = t[(t["start_s"] <= mid) & (t["end_s"] > mid)]
        used.append(min(cores, int(run["cores"].sum())))
    gaps = []
    for (a, b), u in zip(zip(edges[:-1], edges[1:]), used):
        if u < cores and b - a > 0:
            if gaps and gaps[-1][1] == a and gaps[-1][2] == cores - u:
                gaps[-1] = (gaps[-1][0], b, cores - u)
            else:
                gaps.append((a, b, cores - u))
    return edges, used, [g for g in gaps if g[1] - g[0] >= MIN_GAP_S]


def summary(t, cores):
    total = float(t["end_s"].max())
    held = float((t["wall_s"] * t["cores"].clip(upper=cores)).sum())
    solver = t[t["threads"] > 0]
    lines = [f"wall time {total:.0f} s ({total / 60:.1f} min), {len(t)} jobs, {cores} cores",
             f"core-seconds held {held:.0f} of {cores * total:.0f}: occupancy "
             f"{100 * held / (cores * total):.0f} %"]
    if len(solver):
        known = solver[solver["cpu_s"].notna()]  # a run whose saved state's record is missing: left out
        cpu = float(known["cpu_s"].sum())
        held_s = float((known["wall_s"] * known["cores"]).sum())
        lines.append(f"solver runs: {len(solver)}, {float(solver['wall_s'].sum()):.0f} s of wall "
                     f"time, CPU {cpu:.0f} s of {held_s:.0f} core-seconds held "
                     f"({100 * cpu / held_s:.0f} %)")
    for group, g in t.groupby("group"):
        lines.append(f"  {group}: {len(g)} jobs, {float(g['wall_s'].sum()):.0f} s")
    _, _, gaps = occupancy(t, cores, total)
    idle = sum((b - a) * n for a, b, n in gaps)
    lines.append(f"idle spells >= {MIN_GAP_S:g} s: {len(gaps)}, {idle:.0f} core-seconds")
    for a, b, n in gaps:
        lines.append(f"  {a:.0f}-{b:.0f} s: {n} core(s) idle")
    return "\n".join(lines)


def figure(t, cores):
    import style  # noqa: F401,PLC0415 (the Agg backend, the house look)
    import matplotlib.pyplot as plt  # noqa: PLC0415
    total = float(t["end_s"].max())
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(style.DOUBLE_COLUMN, 3.2), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1], "hspace": 0.08})
    groups = list(dict.fromkeys(t["group"]))
    colors = {g: plt.cm.tab10(k % 10) for k, g in enumerate(groups)}
    for (_, r), held in zip(t.iterrows(), lanes(t, cores)):
        for k in held:
            ax.barh(k, r["wall_s"] / 60, left=r["start_s"] / 60, height=0.8,
                    color=colors[r["group"]], edgecolor="k", linewidth=0.3)
    ax.set_yticks(range(cores), [f"core {k + 1}" for k in range(cores)])
    ax.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=colors[g]) for g in groups],
              labels=groups, ncol=min(5, len(groups)), loc="lower center",
              bbox_to_anchor=(0.5, 1.0))
    edges, used, _ = occupancy(t, cores, total)
    ax2.step(np.array(edges) / 60, used + [used[-1]], where="post", color="k", lw=0.8)
    ax2.set_ylim(0, cores + 0.3)
    ax2.set_ylabel("cores held")
    ax2.set_xlabel("time since the first job [min]")
    return fig


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    stats = json.loads(Path(argv[0]).read_text())
    prefix = Path(argv[1])
    cores = int(argv[2]) if len(argv) == 3 else 2
    t = jobs(stats)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    tmp = prefix.with_name(prefix.name + ".csv.tmp")
    t.to_csv(tmp, index=False, float_format="%.6g")
    tmp.replace(prefix.with_suffix(".csv"))
    text = summary(t, cores)
    prefix.with_suffix(".txt").write_text(text + "\n")
    import style  # noqa: PLC0415
    style.save(figure(t, cores), prefix.with_suffix(".pdf"))
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:])
