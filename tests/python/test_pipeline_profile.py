"""studies/pipeline_profile.py: jobs, core occupancy and idle spells from Snakemake's --stats."""
import json
import subprocess
import sys
import time

import pandas as pd
import pytest

from conftest import REPO


def _stats(jobs):
    """jobs: [(output, start_s, duration_s, cores)] from a fixed epoch."""
    t0 = time.mktime(time.strptime("Thu Dec 17 10:00:00 2026"))
    files = {}
    for out, start, dur, cores in jobs:
        files[out] = {"start-time": time.ctime(t0 + start), "stop-time": time.ctime(t0 + start + dur),
                      "duration": float(dur), "priority": 0,
                      "resources": {"_cores": cores, "_nodes": 1, "tmpdir": "/tmp"}}
    return {"total_runtime": 0, "rules": {}, "files": files}


def test_profile_counts_cores_held_and_idle_spells(tmp_path):
    stats = _stats([
        ("r/paper/fill/seed1/run.h5", 0, 10, 2),           # both cores
        ("r/paper/fill/seed1/state.h5", 0, 10, 2),         # the same job's other output
        ("r/paper/compacted/case1/seed1/run.h5", 10, 10, 1),
        ("r/paper/figures/fig03_compaction.pdf", 10, 5, 1),  # then one core idle for 5 s
        ("r/paper/compaction/case3/seed1/run.h5", 20, 4, 2),  # the shared compaction, not a case run
    ])
    path = tmp_path / "stats.json"
    path.write_text(json.dumps(stats))
    proc = subprocess.run([sys.executable, str(REPO / "studies/pipeline_profile.py"), str(path),
                           str(tmp_path / "out/profile"), "2"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    t = pd.read_csv(tmp_path / "out/profile.csv")
    assert len(t) == 4  # one row per job, not per output
    assert list(t["group"]) == ["fill", "figure", "compaction", "compaction"]  # by start, then end
    assert t["wall_s"].tolist() == pytest.approx([10, 5, 10, 4])
    text = (tmp_path / "out/profile.txt").read_text()
    # held 2x10 + 10 + 5 + 2x4 = 43 core-seconds of 2 x 24
    assert "core-seconds held 43 of 48: occupancy 90 %" in text
    assert "idle spells >= 5 s: 1, 5 core-seconds" in text
    assert "15-20 s: 1 core(s) idle" in text
    assert (tmp_path / "out/profile.png").stat().st_size > 0


def test_profile_counts_a_continued_run_s_own_cpu_time(tmp_path):
    """A run that continues a saved state records the CPU time of both; the profile subtracts
    that of the run which saved the state (its manifest beside it), as bench/run_times.py does
    for the wall time."""
    h5py = pytest.importorskip("h5py")
    fill, case = tmp_path / "r/paper/fill/seed1", tmp_path / "r/paper/case1"
    for d, cpu, state in ((fill, 18.0, None), (case, 48.0, "r/paper/fill/seed1/state.h5")):
        d.mkdir(parents=True)
        with h5py.File(d / "run.h5", "w") as f:
            f.attrs["threads"] = 2
            f.attrs["cpu_time_s"] = cpu
        m = {"threads": 2, "cpu_time_s": cpu}
        if state:
            m["started_from_state"] = state  # relative to the pipeline's directory, tmp_path
        (d / "run.manifest.json").write_text(json.dumps(m))
    stats = _stats([(str(fill / "run.h5"), 0, 10, 2), (str(case / "run.h5"), 10, 15, 2)])
    path = tmp_path / "stats.json"
    path.write_text(json.dumps(stats))
    proc = subprocess.run([sys.executable, str(REPO / "studies/pipeline_profile.py"), str(path),
                           str(tmp_path / "out/profile"), "2"], capture_output=True, text=True,
                          cwd=tmp_path / "r")  # not the pipeline's directory: found from the run file
    assert proc.returncode == 0, proc.stderr
    t = pd.read_csv(tmp_path / "out/profile.csv")
    assert t["cpu_s"].tolist() == pytest.approx([18, 30])
    # 18 + 30 of 2 x 10 + 2 x 15 core-seconds
    assert "solver runs: 2, 25 s of wall time, CPU 48 s of 50 core-seconds held (96 %)" in \
        (tmp_path / "out/profile.txt").read_text()
