#!/usr/bin/env python3
"""Solver profile of a profile's run: where the time goes per stage and per kernel.

Runs the physics of a fidelity profile (studies/config.yaml; default `paper`: N = 10,000, the 1 mm
die, Thornton-Ning + Mindlin + rolling + bridges, bonds) for a fixed number of steps per stage,
and prints per stage the particle-steps per second and the share of each kernel (the stage
attributes time_<kernel>_s the solver writes). Two runs per thread count:
  fill      the profile's own scene, its fill stage cut at --steps steps;
  dense     the benchmark packing (../shared/bench/dense10k.txt, 10,000 particles in the 1 mm die,
            ~5.5 contacts per particle) as the start, then compact, unload, relax, bond and
            compress of the profile, each cut at --steps steps (compaction at the profile's punch
            speed and mass scaling; relaxation without the die; bonds made; compression).
A whole run of the profile takes many more steps per stage (its run files say how many); its
cost per stage is those steps times the time per step measured here.

    /usr/bin/python3 bench/profile_stages.py [--profile paper] [--steps 2000] [--threads 1 2]
        [--dem build/dem] [--packing ../shared/bench/dense10k.txt] [--csv OUT.csv]
"""
import argparse
import copy
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "studies"))
from make_scene import build_scene  # noqa: E402

KERNELS = ["neighbor", "pairs", "walls", "integrate", "bonds", "observe", "snapshot",
           "checkpoint", "other"]


def scenes(config, profile, case, steps, packing):
    base = {"scene": config["scene"], "stages": config["stages"]}
    prof = config["profiles"][profile]
    cases = {str(k): v for k, v in config["cases"].items()}
    full = build_scene(base, prof, cases[str(case)])
    full.pop("checkpoint", None)
    full.setdefault("output", {})["every"] = max(1, steps // 4)

    fill = copy.deepcopy(full)
    st = fill["stages"][0]
    assert st["type"] == "fill"
    fill["stages"] = [st]
    fill.pop("bonds", None)
    # the fill's step is the unscaled critical step; --steps of them (the stage stops at max_time)
    fill["_fill_steps"] = steps

    dense = copy.deepcopy(full)
    dense["particles"]["from_file"] = str(Path(packing).resolve())
    dense["particles"].pop("count", None)
    stages = []
    for st in dense["stages"]:
        st = dict(st)
        st.pop("snapshot_packings", None)
        st.pop("snapshot_strains", None)
        if st["type"] == "fill":
            continue
        if st["type"] in ("compact", "unload", "compress"):
            st["max_steps"] = steps
        if st["type"] == "compact":
            st["target_packing"] = 0.99  # stops at max_steps
        if st["type"] == "relax":
            st["steps"] = steps
        stages.append(st)
    dense["stages"] = stages
    return fill, dense


def dt_fill(dem, scene, workdir):
    """The fill stage's step: from `dem check`? Simpler: run 1 step's worth is not possible, so
    use a tiny max_time run and read dt from the output."""
    probe = copy.deepcopy(scene)
    probe.pop("_fill_steps", None)
    probe["stages"][0]["max_time"] = 1e-9
    out = run(dem, probe, workdir / "probe", 1)
    with h5py.File(out, "r") as f:
        return float(f["timeseries/fill"].attrs["dt"])


def run(dem, scene, where, threads):
    where.mkdir(parents=True, exist_ok=True)
    path = where / "scene.yaml"
    scene = {k: v for k, v in scene.items() if not k.startswith("_")}
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    out = where / "run.h5"
    proc = subprocess.run([str(dem), "run", str(path), "-o", str(out), "--threads", str(threads),
                           "--quiet"], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"dem failed ({proc.returncode}) on {path}:\n{proc.stderr}")
    return out


def stage_rows(out, label, threads):
    rows = []
    with h5py.File(out, "r") as f:
        n = int(f.attrs["particles"])
        for name in str(f.attrs["stages"].decode() if isinstance(f.attrs["stages"], bytes)
                        else f.attrs["stages"]).split(","):
            a = f["timeseries"][name].attrs
            steps = int(a["steps"])
            if steps == 0:
                continue
            wall = float(a["wall_time_s"])
            row = {"run": label, "threads": threads, "stage": name, "particles": n,
                   "steps": steps, "wall_s": wall, "particle_steps_per_s": n * steps / wall,
                   "us_per_step": 1e6 * wall / steps}
            for k in KERNELS:
                row[f"{k}_pct"] = 100.0 * float(a.get(f"time_{k}_s", 0.0)) / wall
            rows.append(row)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="paper")
    ap.add_argument("--case", default="1")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--dem", default=str(REPO / "build/dem"))
    ap.add_argument("--packing", default=str(REPO.parent / "shared/bench/dense10k.txt"))
    ap.add_argument("--config", default=str(REPO / "studies/config.yaml"))
    ap.add_argument("--csv")
    args = ap.parse_args(argv)
    config = yaml.safe_load(Path(args.config).read_text())
    fill, dense = scenes(config, args.profile, args.case, args.steps, args.packing)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        dt = dt_fill(args.dem, fill, tmp)
        fill["stages"][0]["max_time"] = dt * args.steps
        fill["stages"][0]["ke_ratio"] = 1e-30  # never settles within the window
        for threads in args.threads:
            t0 = time.time()
            rows += stage_rows(run(args.dem, fill, tmp / f"fill{threads}", threads), "fill", threads)
            rows += stage_rows(run(args.dem, dense, tmp / f"dense{threads}", threads), "dense",
                               threads)
            print(f"# {threads} thread(s): {time.time() - t0:.1f} s", file=sys.stderr)
    head = (f"{'stage':9s} {'thr':>3s} {'N':>6s} {'steps':>6s} {'p-steps/s':>10s} {'us/step':>8s} "
            + " ".join(f"{k[:6]:>6s}" for k in KERNELS))
    print(f"profile {args.profile}, case {args.case}: % of each stage's wall time per kernel")
    print(head)
    for r in rows:
        print(f"{r['stage']:9s} {r['threads']:3d} {r['particles']:6d} {r['steps']:6d} "
              f"{r['particle_steps_per_s']:10.3g} {r['us_per_step']:8.1f} "
              + " ".join(f"{r[k + '_pct']:6.1f}" for k in KERNELS))
    if args.csv:
        import pandas as pd
        pd.DataFrame(rows).to_csv(args.csv, index=False, float_format="%.6g")


if __name__ == "__main__":
    main()
