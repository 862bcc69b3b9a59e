import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO, tool_env


def snakemake(*args, timeout=1800):
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=tool_env(),
    )


FIGURES = ["fig03_compaction", "fig04_density", "fig05_forces", "fig06_strength",
           "fig07_failure", "fig08_broken_bonds", "fig09_bond_angles", "fig10_sweep_curves",
           "fig11_sweep_strength", "fig12_accuracy_cost", "fig13_stability_map",
           "fig14_ablation", "fig15_tensile_strength"]
# The figures of `first_look`: the paper's own (Figs. 3-11) and the Brazilian test beside Fig. 6.
FIRST_LOOK = FIGURES[:9] + ["fig15_tensile_strength"]
# The end-to-end run keeps the accuracy-cost study, the ablation and the stability map small: one
# control with one other setting and one seed (its factor-1 run is case 1's run), the ablation's
# rolling cap at the same two steps (the paper variant is that control's runs), the map's corner
# cases.
SMALL_STUDIES = {
    "fidelity": {"seeds": [1], "controls_in_study": ["time_step"],
                 "controls": {"time_step": {"factors": [1.0, 2.0], "reference": 1.0}}},
    "ablation": {"factors": [1.0, 2.0], "seeds": [1],
                 "variants_in_study": ["paper", "rolling_step_cap"]},
    "stability_map": {"quick": True},
}
TABLE_COLUMNS = [
    "case", "target_packing", "packing_reached", "consolidation_pressure_pa",
    "upper_punch_force_n", "inertial_number_max", "energy_ratio_max",
    "inertial_number_at_target", "energy_ratio_at_target", "packing_after_unloading",
    "wall_time_fill_s", "wall_time_compact_s", "wall_time_unload_s", "wall_time_total_s",
]


def test_smoke_profile_end_to_end(dem, tmp_path):
    small = tmp_path / "small_studies.yaml"
    small.write_text(yaml.safe_dump(SMALL_STUDIES))
    cfg = ("--configfile", "studies/config.yaml", str(small))
    proc = snakemake("-j2", *cfg, "--config", "profile=smoke", f"results={tmp_path}")
    assert proc.returncode == 0, proc.stderr[-4000:]
    config = yaml.safe_load((REPO / "studies" / "config.yaml").read_text())
    cases = [str(c) for c in config["cases_in_all"]]
    for case in cases:
        assert (tmp_path / "smoke" / f"case{case}" / "run.h5").is_file()
    for name in FIGURES:
        fig = tmp_path / "smoke" / "figures" / f"{name}.pdf"
        assert fig.read_bytes()[:5] == b"%PDF-", name
        assert fig.with_suffix(".png").stat().st_size > 0, name
        assert len(pd.read_csv(fig.with_suffix(".csv"))) > 0, name

    table = pd.read_csv(tmp_path / "smoke" / "tables" / "compaction.csv")
    assert [str(c) for c in table["case"]] == cases
    assert np.all(np.isfinite(table[TABLE_COLUMNS].to_numpy(dtype=float)))
    targets = {str(k): v["target_packing"] for k, v in config["cases"].items()}
    for _, row in table.iterrows():
        assert row["target_packing"] == pytest.approx(targets[str(int(row["case"]))])
        assert row["packing_reached"] == pytest.approx(row["target_packing"], abs=0.005)
    # A denser compact needs a higher consolidation pressure.
    by_target = table.sort_values("target_packing")
    assert by_target["consolidation_pressure_pa"].is_monotonic_increasing

    strength = pd.read_csv(tmp_path / "smoke" / "tables" / "strength.csv")
    assert [str(c) for c in strength["case"]] == cases
    assert np.all(strength["strength_pa"] > 0) and np.all(strength["bonds_created"] > 0)
    brazilian = pd.read_csv(tmp_path / "smoke" / "tables" / "brazilian.csv")
    assert [str(c) for c in brazilian["case"]] == cases
    assert np.all(brazilian["tensile_strength_pa"] > 0)
    # the same compacts: strength.csv holds 6 significant digits
    assert np.allclose(brazilian["compressive_strength_pa"], strength["strength_pa"], rtol=1e-5)
    assert np.allclose(brazilian["consolidation_pressure_pa"], strength["consolidation_pressure_pa"],
                       rtol=1e-5)
    for sweep in config["sweeps_in_all"]:
        t = pd.read_csv(tmp_path / "smoke" / "tables" / f"sweep_{sweep}.csv")
        assert sorted(t["value"]) == sorted(float(v) for v in config["sweeps"][sweep]["values"])
        assert np.all(t["strength_pa"] > 0)
        assert all(str(s).endswith("state.h5") for s in t["started_from_state"])
    fid = pd.read_csv(tmp_path / "smoke" / "tables" / "fidelity_runs.csv")
    assert list(fid["factor"]) == [1.0, 2.0]
    # the study's factor-1 run is case 1's own run
    assert not (tmp_path / "smoke" / "fidelity" / "base").exists()
    assert fid.loc[0, "strength_pa"] == pytest.approx(
        strength.loc[strength["case"].astype(str) == "1", "strength_pa"].iloc[0], rel=1e-6)
    stab = pd.read_csv(tmp_path / "smoke" / "tables" / "stability_map.csv")
    accepted = stab[(stab["fraction"] <= 1) & ~stab["override"].astype(bool)]
    assert len(accepted) > 0 and (accepted["outcome"] == "stable").all()
    paper = tmp_path / "smoke" / "paper" / "paper.pdf"
    assert paper.read_bytes()[:5] == b"%PDF-" and paper.stat().st_size > 100_000
    for case_dir in (tmp_path / "smoke" / f"case{c}" for c in cases):
        assert (case_dir / "run.manifest.json").is_file() and (case_dir / "run.xmf").is_file()

    # One fill for every case (same seed and physics): each case continues its own compaction,
    # which continues the shared fill; the case file still holds every stage, the fill's bits
    # among them, and counts the CPU time of the runs it continues.
    fills = sorted(p.parent.name for p in (tmp_path / "smoke" / "fill").glob("*/state.h5"))
    assert fills == ["seed1"], fills
    fill_run = tmp_path / "smoke" / "fill" / "seed1" / "run.h5"
    with h5py.File(fill_run) as f:
        fill_packing = f["timeseries/fill/packing"][()]
        fill_cpu = float(f.attrs["cpu_time_s"])
    for c in cases:
        m = json.loads((tmp_path / "smoke" / f"case{c}" / "run.manifest.json").read_text())
        compacted = tmp_path / "smoke" / "compacted" / f"case{c}" / "seed1"
        assert m["started_from_state"] == str(compacted / "state.h5")
        assert m["stages_inherited"] == 4
        assert [s["type"] for s in m["stages"]] == ["fill", "compact", "unload", "relax", "bond",
                                                    "compress"]
        mc = json.loads((compacted / "run.manifest.json").read_text())
        # its unloading continues its compaction, saved at its target (--save-state-open); the
        # compaction continues that of the case with the next lower target, or the fill
        compaction = tmp_path / "smoke" / "compaction" / f"case{c}" / "seed1"
        assert mc["started_from_state"] == str(compaction / "state.h5")
        assert mc["stages_inherited"] == 1
        assert mc["stage_steps_inherited"] == mc["stages"][1]["steps"]
        mk = json.loads((compaction / "run.manifest.json").read_text())
        lower = {"1": "2", "2": "3"}.get(c)
        assert mk["started_from_state"] == str(
            compaction.parent.with_name(f"case{lower}") / "seed1" / "state.h5" if lower
            else fill_run.with_name("state.h5"))
        assert m["cpu_time_s"] > mc["cpu_time_s"] > mk["cpu_time_s"] > fill_cpu > 0
        # each stage's time is its own: the stages add up to no more than the run (with the
        # runs it continues), the inherited ones are the saved run's
        for man, before in ((mc, json.loads(fill_run.with_name("run.manifest.json").read_text())),
                            (m, mc)):
            assert sum(st["wall_time_s"] for st in man["stages"]) <= man["wall_time_s"]
            assert man["stages"][: len(before["stages"])] == before["stages"]
        with h5py.File(tmp_path / "smoke" / f"case{c}" / "run.h5") as f:
            assert np.array_equal(f["timeseries/fill/packing"][()], fill_packing)
    # bench/run_times.py: each run once with its own time; a case's own time plus those of the
    # states it continues is the case's wall time
    own_csv = tmp_path / "run_times.csv"
    rt = subprocess.run([sys.executable, str(REPO / "bench" / "run_times.py"), str(tmp_path / "smoke"),
                         "--csv", str(own_csv)], capture_output=True, text=True, timeout=60)
    assert rt.returncode == 0 and "total" in rt.stdout, rt.stderr
    own = pd.read_csv(own_csv).set_index("dir")["wall_time_s"]
    assert (own > 0).all() and own.index.is_unique
    for c in cases:
        m = json.loads((tmp_path / "smoke" / f"case{c}" / "run.manifest.json").read_text())
        chain, man = 0.0, m
        path = tmp_path / "smoke" / f"case{c}" / "run.manifest.json"
        while True:  # the case's own time, then that of every state it continues, to the fill
            chain += own[str(path.parent.relative_to(tmp_path))]
            if "started_from_state" not in man:
                break
            path = Path(man["started_from_state"]).with_name("run.manifest.json")
            man = json.loads(path.read_text())
        assert man is not m and "fill" in path.parts
        assert chain == pytest.approx(m["wall_time_s"], rel=1e-9)
    # the compactions of the three cases took the steps of case 1's alone, each once
    steps = pd.read_csv(own_csv).set_index("dir")["steps"]
    with h5py.File(tmp_path / "smoke" / "case1" / "run.h5") as f:
        case1_compaction = int(f["timeseries/compact"].attrs["steps"])
    assert sum(steps[f"smoke/compaction/case{c}/seed1"] for c in cases) == case1_compaction
    runtimes = (tmp_path / "smoke" / "paper" / "generated" / "table_runtimes.tex").read_text()
    assert runtimes.count("fill (seed1)") == 1, runtimes
    assert runtimes.count("compaction (case1, seed1)") == 1, runtimes
    assert runtimes.count("unloading (case1, seed1)") == 1, runtimes

    # Up to date; a change to one figure script reruns that figure and what reads it (the paper;
    # for Fig. 8 also the reproduced-vs-reported table, which reads its stages), nothing else.
    again = snakemake("-n", *cfg, "--config", "profile=smoke", f"results={tmp_path}", timeout=300)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr, again.stderr
    script = REPO / "figures" / "fig08_broken_bonds.py"
    original = script.read_bytes()
    try:
        script.write_bytes(original + b"\n# an edit\n")
        edited = snakemake("-n", *cfg, "--config", "profile=smoke", f"results={tmp_path}",
                           timeout=300)
    finally:
        script.write_bytes(original)
    assert edited.returncode == 0, edited.stderr
    rules = {line.split()[1].rstrip(":") for line in edited.stdout.splitlines()
             if line.startswith(("rule ", "localrule "))}
    assert rules - {"all"} == {"fig08", "reported_table", "paper_reported_table", "paper"}, rules


def test_added_case_row_yields_new_targets(tmp_path):
    """The README's worked example: a particle-wall friction case added as one table row
    gives its own scene, run and table/figure jobs, and nothing else has to change."""
    extra = tmp_path / "extra.yaml"
    extra.write_text(yaml.safe_dump({
        "cases": {4: {"target_packing": 0.702, "scene": {"contact": {"friction_wall": 0.3}}},
                  5: {"target_packing": 0.702, "scene": {"seed": 5}},
                  6: {"target_packing": 0.68}},
        "cases_in_all": [1, 2, 3, 4, 5, 6],
    }))
    base = snakemake("-n", "--config", f"results={tmp_path}/r", timeout=300)
    assert base.returncode == 0, base.stdout + base.stderr
    assert "case4" not in base.stdout
    more = snakemake("-n", "-p", "--configfile", str(extra), "--config", f"results={tmp_path}/r",
                     timeout=300)
    assert more.returncode == 0, more.stdout + more.stderr
    for target in ("case4/scene.yaml", "case4/run.h5"):
        assert target in more.stdout, more.stdout
    assert more.stdout.count("rule run_case") == base.stdout.count("rule run_case") + 3
    # a case with its own physics or seed fills its own die; one that only compacts to another
    # packing continues the shared fill of seed 1
    commands = {line.split(" -o ")[1].split()[0]: line for line in more.stdout.splitlines()
                if " run " in line and " -o " in line}
    r = f"{tmp_path}/r/paper"
    assert "--start-from" not in commands[f"{r}/compaction/case4/seed1/run.h5"]
    assert "--start-from" not in commands[f"{r}/compaction/case5/seed5/run.h5"]
    assert (f"--start-from {r}/compaction/case4/seed1/state.h5"
            in commands[f"{r}/compacted/case4/seed1/run.h5"])
    # one that only compacts to another packing compacts on from the case with the next lower
    # target (0.678, case 2), which compacts on from case 3's (0.649), which continues the fill
    assert (f"--start-from {r}/compaction/case2/seed1/state.h5"
            in commands[f"{r}/compaction/case6/seed1/run.h5"])
    assert (f"--start-from {r}/fill/seed1/state.h5"
            in commands[f"{r}/compaction/case3/seed1/run.h5"])
    assert (f"--start-from {r}/compacted/case5/seed5/state.h5"
            in commands[f"{r}/case5/run.h5"])


def test_added_sweep_table_yields_new_targets(tmp_path):
    """A sweep is a table: a particle-wall friction sweep (which changes the fill, so each point
    runs every stage), a die-compaction speed sweep (which continues the shared fill) and a bond
    Young's modulus sweep (which continues case 1's saved compaction) each give their scene and
    run jobs and their table, and no saved state more than the cases need."""
    extra = tmp_path / "extra.yaml"
    extra.write_text(yaml.safe_dump({
        "sweeps": {
            "wall_friction": {"case": 1, "key": ["contact", "friction_wall"], "values": [0.2, 0.3]},
            "compact_speed": {"case": 1, "key": ["stages", "compact", "velocity"],
                              "values": [2.0e-6, 1.0e-5]},
            "bond_modulus": {"case": 1, "key": ["bonds", "youngs_modulus"], "values": [1.0e8, 4.0e8]},
        },
        "sweeps_in_all": ["wall_friction", "compact_speed", "bond_modulus"],
    }))
    base = snakemake("-n", "--config", f"results={tmp_path}/r", timeout=300)
    assert base.returncode == 0, base.stdout + base.stderr
    more = snakemake("-n", "-p", "--configfile", str(extra), "--config", f"results={tmp_path}/r",
                     timeout=300)
    assert more.returncode == 0, more.stdout + more.stderr
    for target in ("sweeps/wall_friction/0.3/run.h5", "sweeps/bond_modulus/4e+08/run.h5",
                   "sweeps/compact_speed/1e-05/run.h5", "tables/sweep_wall_friction.csv",
                   "tables/sweep_bond_modulus.csv", "tables/sweep_compact_speed.csv"):
        assert target in more.stdout, target
    # six new points (the paper's own sweeps stay: the paper shows them)
    assert more.stdout.count("rule sweep_run") == base.stdout.count("rule sweep_run") + 6
    # the saved states are the cases' own (one fill per seed, one compaction per case and seed)
    for rule in ("rule compacted_state", "rule fill_state"):
        assert more.stdout.count(rule) == base.stdout.count(rule) > 0, rule
    commands = {line.split(" -o ")[1].split()[0]: line for line in more.stdout.splitlines()
                if " run " in line and " -o " in line}
    r = f"{tmp_path}/r/paper"
    for point in ("0.2", "0.3"):
        assert "--start-from" not in commands[f"{r}/sweeps/wall_friction/{point}/run.h5"]
    for point in ("2e-06", "1e-05"):
        assert f"--start-from {r}/fill/seed1/state.h5" in commands[f"{r}/sweeps/compact_speed/{point}/run.h5"]
    for point in ("1e+08", "4e+08"):
        assert (f"--start-from {r}/compacted/case1/seed1/state.h5"
                in commands[f"{r}/sweeps/bond_modulus/{point}/run.h5"])


def test_interrupted_run_resumes_when_rerun(dem, tmp_path):
    """A case run killed (with Snakemake) after a checkpoint continues from it when Snakemake is
    run again, instead of starting over."""
    extra = tmp_path / "checkpoint.yaml"
    extra.write_text(yaml.safe_dump({"scene": {"checkpoint": {"every_steps": 5000}}}))
    results = tmp_path / "r"
    target = results / "smoke" / "case3" / "run.h5"
    ckpt = target.with_name("run.h5.ckpt.h5")
    args = [sys.executable, "-m", "snakemake", "-j1", "--nolock", "--configfile", str(extra),
            "--config", f"results={results}", "--", str(target)]
    first = subprocess.Popen(args, cwd=REPO, env=tool_env(), start_new_session=True,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    try:
        while not ckpt.exists() and first.poll() is None and time.monotonic() - t0 < 600:
            time.sleep(0.05)
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # Snakemake and the solver it runs
        first.wait()
    assert ckpt.exists() and not target.exists()
    again = subprocess.run(args, cwd=REPO, env=tool_env(), capture_output=True, text=True,
                           timeout=900)
    assert again.returncode == 0, again.stderr[-3000:]
    import h5py  # noqa: PLC0415

    with h5py.File(target) as f:
        assert f.attrs["resumed"] == 1
        assert f.attrs["resumed_at_step"] >= 5000
    assert not ckpt.exists()  # the finished run removed it


def test_a_fill_scene_is_the_same_for_every_case():
    """The shared fill's scene (make_scene prefix "fill") is the fill of every case: the stages
    up to the fill, no bonds, whatever case row builds it; and each key path names the first
    stage it changes (what a run with that change may continue)."""
    sys.path.insert(0, str(REPO / "studies"))
    import make_scene

    config = yaml.safe_load((REPO / "studies" / "config.yaml").read_text())
    base = {"scene": config["scene"], "stages": config["stages"]}
    profile = config["profiles"]["smoke"]
    scenes = [make_scene.build_scene(base, profile, row, prefix="fill")
              for row in config["cases"].values()]
    assert all(s == scenes[0] for s in scenes)
    assert [st["type"] for st in scenes[0]["stages"]] == ["fill"] and "bonds" not in scenes[0]
    full = make_scene.build_scene(base, profile, config["cases"][1])
    assert full["stages"][0] == scenes[0]["stages"][0] and "bonds" in full
    # a case's run ends with the unconfined compression, its Brazilian run with the Brazilian test
    types = [st["type"] for st in full["stages"]]
    assert types[-2:] == ["bond", "compress"] and "brazilian" not in types
    braz = make_scene.build_scene(base, profile, config["cases"][1], test="brazilian")
    assert [st["type"] for st in braz["stages"]] == types[:-1] + ["brazilian"]
    assert braz["stages"][:-1] == full["stages"][:-1]
    relax = make_scene.STAGE_ORDER.index("relax")
    assert make_scene.first_stage_touched(["stages", "brazilian", "velocity"]) > relax
    with pytest.raises(ValueError, match="not one of"):
        make_scene.build_scene(base, profile, config["cases"][1], test="triaxial")
    order = make_scene.STAGE_ORDER
    assert make_scene.first_stage_touched(["stages", "compress", "velocity"]) == order.index("compress")
    assert make_scene.first_stage_touched(["bonds", "strength"]) == order.index("bond")
    assert make_scene.first_stage_touched(["stages", "fill", "packing"]) == 0
    for path in (["contact", "friction_wall"], ["seed"], ["time_step", "fraction"]):
        assert make_scene.first_stage_touched(path) == 0, path
    with pytest.raises(ValueError, match="not a stage"):
        make_scene.build_scene(base, profile, config["cases"][1], prefix="bake")


def test_a_stage_time_step_is_scaled_from_the_scenes_own():
    """A control that scales a stage's time_step_fraction where the stage leaves it out (the
    solver then takes time_step.fraction) scales the scene's fraction into that stage alone;
    time_step.fraction itself still sets every other stage; any other missing key is refused."""
    sys.path.insert(0, str(REPO / "studies"))
    import make_scene

    config = yaml.safe_load((REPO / "studies" / "config.yaml").read_text())
    base = {"scene": config["scene"], "stages": config["stages"]}
    control = config["fidelity"]["controls"]["compact_time_step"]
    scales = [{"path": k, "factor": 2.0} for k in control["keys"]]
    scene = make_scene.build_scene(base, config["profiles"]["paper"], config["cases"][1],
                                   scales=scales)
    own = {st["type"]: st.get("time_step_fraction") for st in scene["stages"]}
    fraction = config["scene"]["time_step"]["fraction"]
    assert own["compact"] == own["unload"] == pytest.approx(2 * fraction)
    assert scene["time_step"]["fraction"] == fraction
    assert own["fill"] is None and own["relax"] is None
    assert own["compress"] == config["stages"]["compress"]["time_step_fraction"]
    # the profile's own scene leaves the compaction's fraction to time_step.fraction
    plain = make_scene.build_scene(base, config["profiles"]["paper"], config["cases"][1])
    assert all("time_step_fraction" not in st for st in plain["stages"]
               if st["type"] in ("compact", "unload"))
    with pytest.raises(ValueError, match="cannot be scaled"):
        make_scene.build_scene(base, config["profiles"]["paper"], config["cases"][1],
                               scales=[{"path": ["stages", "compact", "damping"], "factor": 2.0}])


def test_a_sweep_table_reads_stage_keys():
    """A sweep's table reads each point's value from its run's scene, a stage key
    (stages.<type>.<key>) from the stage of that type."""
    sys.path.insert(0, str(REPO / "studies"))
    import make_scene
    import summarise_sweep

    config = yaml.safe_load((REPO / "studies" / "config.yaml").read_text())
    base = {"scene": config["scene"], "stages": config["stages"]}
    scene = make_scene.build_scene(base, config["profiles"]["smoke"], config["cases"][1],
                                   sets=[(["stages", "compress", "velocity"], 0.03)])
    assert summarise_sweep.value_at(scene, "stages.compress.velocity") == 0.03
    assert summarise_sweep.value_at(scene, "bonds.strength") == config["scene"]["bonds"]["strength"]
    with pytest.raises(KeyError, match="no 'hold' stage"):
        summarise_sweep.value_at(scene, "stages.hold.steps")


def test_first_look_draws_the_papers_figures_without_the_studies(tmp_path):
    """`first_look` plans every figure of the paper's own (Figs. 3-11), the Brazilian test (Fig.
    15) and the case, Brazilian and sweep tables, and no run of the accuracy-cost study, the
    ablation or the stability map; `all` plans those too."""
    first = snakemake("-n", "first_look", "--config", "profile=smoke", f"results={tmp_path}/r",
                      timeout=300)
    assert first.returncode == 0, first.stdout + first.stderr
    for fig in FIRST_LOOK:
        assert f"rule {fig[:5]}:" in first.stdout, fig
    for rule in ("fidelity_run", "ablation_run", "stability_map", "fig12", "fig13", "fig14"):
        assert f"rule {rule}:" not in first.stdout, rule
    for rule in ("compaction_table", "strength_table", "sweep_table", "brazilian_run",
                 "brazilian_table"):
        assert f"rule {rule}:" in first.stdout, rule
    every = snakemake("-n", "all", "--config", "profile=smoke", f"results={tmp_path}/r", timeout=300)
    assert every.returncode == 0, every.stdout + every.stderr
    for rule in ("fidelity_run", "ablation_run", "stability_map", "fig12", "fig13", "fig14"):
        assert f"rule {rule}:" in every.stdout, rule


def test_a_profile_based_on_another_changes_only_its_own_keys():
    """`based_on`: the profile is the named one with its own keys changed; a null removes the key
    from the built scene (the rolling-law overlay at the paper's scale turns rolling off and
    drops its now meaningless keys); an unknown or looping base is refused by name."""
    sys.path.insert(0, str(REPO / "studies"))
    import make_scene

    config = yaml.safe_load((REPO / "studies" / "config.yaml").read_text())
    overlay = yaml.safe_load((REPO / "studies" / "overlays" / "rolling_at_scale.yaml").read_text())
    profiles = make_scene.resolve_profiles({**config["profiles"], **overlay["profiles"]})
    base = {"scene": config["scene"], "stages": config["stages"]}
    paper = make_scene.build_scene(base, profiles["paper"], config["cases"][1])
    off = make_scene.build_scene(base, profiles["paper_rolling_off"], config["cases"][1])
    epsd = make_scene.build_scene(base, profiles["paper_rolling_epsd"], config["cases"][1])
    assert paper["contact"]["rolling"] == "constant_torque"
    assert off["contact"]["rolling"] == "off"
    assert "rolling_friction" not in off["contact"] and "rolling_regularisation" not in off["contact"]
    assert epsd["contact"]["rolling"] == "epsd" and "rolling_regularisation" not in epsd["contact"]
    assert epsd["contact"]["rolling_friction"] == paper["contact"]["rolling_friction"]
    for scene in (off, epsd):  # everything else is the paper profile's
        assert {k: v for k, v in scene.items() if k != "contact"} == \
            {k: v for k, v in paper.items() if k != "contact"}
        assert {k: v for k, v in scene["contact"].items() if not k.startswith("rolling")} == \
            {k: v for k, v in paper["contact"].items() if not k.startswith("rolling")}
    assert "based_on" not in profiles["paper_rolling_off"]
    assert profiles["paper"] == config["profiles"]["paper"]
    with pytest.raises(ValueError, match="profiles.x.based_on: 'nope' is not a profile"):
        make_scene.resolve_profiles({"x": {"based_on": "nope"}})
    with pytest.raises(ValueError, match="leads back"):
        make_scene.resolve_profiles({"x": {"based_on": "y"}, "y": {"based_on": "x"}})
    # the pipeline takes the overlay: each variant fills its own die
    dry = snakemake("-n", "-p", "--configfile", "studies/config.yaml",
                    "studies/overlays/rolling_at_scale.yaml", "--",
                    "results/paper_rolling_off/compacted/case1/seed1/run.h5", timeout=300)
    assert dry.returncode == 0, dry.stdout + dry.stderr
    assert "results/paper_rolling_off/fill/seed1/state.h5" in dry.stdout
