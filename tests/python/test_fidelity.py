"""The accuracy-cost study (studies/fidelity.smk, summarise_fidelity.py, Fig. 12) on a tiny bed.

A config overlay defines a 120-particle profile and a study of two controls (time step and skin,
two factors each, two seeds). Checks: the factor-1 runs are shared by every control, the scene
of a setting carries the scaled value, the tables pool the seeds and measure errors against the
reference, and the figure has one panel per control with a line per headline output. The
default study of studies/config.yaml expands to its runs (dry run).
"""
import math
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO, tool_env

OVERLAY = {
    "profiles": {
        "tiny": {
            "threads": 1,
            "scene": {"particles": {"count": 120}, "die": {"diameter": 0.26e-3},
                      "output": {"every": 200}},
            "stages": {
                "fill": {"gravity_scale": 1000.0, "max_time": 0.004, "ke_ratio": 1.0e-3},
                "compact": {"velocity": 1.0e-3, "mass_scaling": 1.0e+7},
                "unload": {"velocity": 1.0e-3},
                "relax": {"steps": 3000},
                "compress": {"velocity": 0.2, "final_strain": 0.05,
                             "snapshot_strains": [0.011, 0.0251]},
            },
        }
    },
    "fidelity": {
        "profile": "tiny",
        "case": 1,
        "seeds": [1, 2],
        "controls_in_study": ["time_step", "skin"],
        "controls": {
            "time_step": {"keys": [["time_step", "fraction"]], "powers": [1],
                          "integer": [False], "factors": [0.5, 1.0], "reference": 0.5},
            "skin": {"keys": [["neighbor", "skin"]], "factors": [1.0, 2.0], "reference": 2.0},
        },
    },
}
OUTPUTS = ["consolidation_pressure_pa", "strength_pa", "strain_at_peak", "broken_fraction_at_peak"]


def snakemake(*args, timeout=900):
    return subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout, env=tool_env())


@pytest.fixture(scope="module")
def study(dem, tmp_path_factory):
    out = tmp_path_factory.mktemp("fidelity")
    overlay = out / "overlay.yaml"
    overlay.write_text(yaml.safe_dump(OVERLAY))
    target = f"{out}/tiny/figures/fig12_accuracy_cost.pdf"
    dry = snakemake("-n", target, "--configfile", "studies/config.yaml", str(overlay),
                    "--config", "profile=tiny", f"results={out}")
    assert dry.returncode == 0, dry.stdout + dry.stderr
    proc = snakemake("-j2", target, "--configfile", "studies/config.yaml", str(overlay),
                     "--config", "profile=tiny", f"results={out}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out / "tiny", dry.stdout


def test_factor_one_runs_are_shared(study):
    base, dry = study
    # base (2 seeds) + time_step x0.5 (2) + skin x2 (2): six runs, not eight; the base run with
    # the profile's own seed (1) is case 1's run
    assert len([l for l in dry.splitlines() if l.startswith("rule fidelity_run:")]) == 5
    assert len([l for l in dry.splitlines() if l.startswith("rule run_case:")]) == 1
    runs = sorted(p.relative_to(base / "fidelity").parent.as_posix()
                  for p in (base / "fidelity").rglob("run.h5"))
    assert runs == ["base/1/seed2", "skin/2/seed1", "skin/2/seed2",
                    "time_step/0.5/seed1", "time_step/0.5/seed2"]
    assert (base / "case1/run.h5").is_file()


def test_scenes_carry_the_scaled_setting_and_the_seed(study):
    base, _ = study
    scene = yaml.safe_load((base / "fidelity/time_step/0.5/seed2/scene.yaml").read_text())
    assert scene["time_step"]["fraction"] == pytest.approx(0.1)
    assert scene["seed"] == 2
    scene = yaml.safe_load((base / "fidelity/skin/2/seed1/scene.yaml").read_text())
    assert scene["neighbor"]["skin"] == pytest.approx(25.0e-6)
    with h5py.File(base / "fidelity/time_step/0.5/seed2/run.h5", "r") as f:
        ts = f["timeseries/compact"].attrs
        assert float(ts["dt_fraction"]) == pytest.approx(0.1)
        # where the stage's time went: every kernel, summing to no more than the stage
        kernels = [k for k in ts if k.startswith("time_") and k.endswith("_s")]
        assert {"time_pairs_s", "time_neighbor_s", "time_integrate_s", "time_observe_s",
                "time_other_s"} <= set(kernels)
        assert sum(float(ts[k]) for k in kernels) == pytest.approx(float(ts["wall_time_s"]),
                                                                    rel=0.02, abs=1e-3)


def test_tables_pool_seeds_and_measure_errors(study):
    base, _ = study
    runs = pd.read_csv(base / "tables/fidelity_runs.csv")
    assert len(runs) == 8  # every (control, factor, seed), the shared runs once per control
    assert set(runs["seed"]) == {1, 2}
    errors = pd.read_csv(base / "tables/fidelity.csv")
    assert list(errors["control"]) == ["time_step", "time_step", "skin", "skin"]
    assert (errors["n_seeds"] == 2).all()
    for x in OUTPUTS:
        assert np.isfinite(errors[x]).all()
    ref = errors[errors["factor"] == errors["reference"]]
    for x in OUTPUTS:
        assert (ref[f"{x}_error"] == 0).all()
    # factor 1 is the same runs under both controls
    one = errors[errors["factor"] == 1.0]
    for x in OUTPUTS:
        assert one[x].nunique() == 1
    # the error is the seed-mean difference from the reference, relative to it
    ts = runs[runs["control"] == "time_step"]
    m = ts.groupby("factor")["strength_pa"].mean()
    row = errors[(errors["control"] == "time_step") & (errors["factor"] == 1.0)].iloc[0]
    assert row["strength_pa_error"] == pytest.approx((m[1.0] - m[0.5]) / m[0.5], rel=1e-4)
    # the halved step costs more steps
    steps = ts.groupby("factor")["steps"].mean()
    assert steps[0.5] > 1.5 * steps[1.0]
    assert errors["setting"].notna().all()


def test_figure_has_a_panel_per_control(study):
    base, _ = study
    fig = base / "figures/fig12_accuracy_cost.pdf"
    assert fig.stat().st_size > 5000
    assert fig.with_suffix(".png").is_file()
    plotted = pd.read_csv(fig.with_suffix(".csv"))
    assert set(plotted["control"]) == {"time_step", "skin"}
    assert set(plotted["output"]) == set(OUTPUTS)
    assert len(plotted) == 4 * 4
    assert plotted["reference"].sum() == 2 * 4


def test_default_study_expands(tmp_path):
    dry = snakemake("-n", f"{tmp_path}/smoke/tables/fidelity.csv", "--config", "profile=smoke",
                    f"results={tmp_path}")
    assert dry.returncode == 0, dry.stdout + dry.stderr
    with open(REPO / "studies/config.yaml") as f:
        fidelity = yaml.safe_load(f)["fidelity"]
    controls = {c: fidelity["controls"][c] for c in fidelity["controls_in_study"]}
    n_runs = len([l for l in dry.stdout.splitlines() if l.startswith("rule fidelity_run:")])
    seeds = 3
    expected = seeds - 1  # the shared factor-1 runs; the one with the profile's seed is case 1's
    for c in controls.values():
        for f in c["factors"]:
            if float(f) != 1.0:
                expected += 1 if float(f) in [float(x) for x in c.get("one_seed", [])] else seeds
    assert n_runs == expected


def test_study_at_scale_expands_on_its_profile(tmp_path):
    """fidelity.at_scale: its controls (the study's keys, its own factors) on its profile, each
    setting continuing that seed's compaction; the profile's seed-1 run is the case run."""
    with open(REPO / "studies/config.yaml") as f:
        at = yaml.safe_load(f)["fidelity"]["at_scale"]
    dry = snakemake("-n", f"{tmp_path}/{at['profile']}/tables/fidelity.csv",
                    "--config", "profile=smoke", f"results={tmp_path}")
    assert dry.returncode == 0, dry.stdout + dry.stderr
    runs = [l.split("output: ")[1].split(",")[0] for l in dry.stdout.splitlines()
            if "output: " in l and "/fidelity/" in l and l.strip().split(",")[0].endswith("run.h5")]
    seeds = len(at["seeds"])
    # the seed-1 base run is the case run, unless the study's compressions stop after the peak
    # (the case run goes on to final_strain)
    shared = 0 if at.get("post_peak_fraction") else 1
    expected = seeds - shared + sum(
        1 if float(f) in [float(x) for x in c.get("one_seed", [])] else seeds
        for c in at["controls"].values() for f in c["factors"] if float(f) != 1.0)
    assert len(runs) == expected, runs
    assert all(f"/{at['profile']}/fidelity/" in r for r in runs)
    # no control saves a compaction of its own: one fill and one compaction per seed (the
    # compaction's own step continues the fill, the fill's gravity runs every stage itself)
    states = [l for l in dry.stdout.splitlines() if l.startswith("rule compacted_state:")]
    assert len(states) == seeds
    fills = [l for l in dry.stdout.splitlines() if l.startswith("rule fill_state:")]
    assert len(fills) == seeds


def test_study_at_scale_stops_its_compressions_after_the_peak(tmp_path):
    """fidelity.at_scale.post_peak_fraction reaches every compression of the study at scale (its
    base runs included, which then do not share the case run) and none of the smoke study's."""
    with open(REPO / "studies/config.yaml") as f:
        fid = yaml.safe_load(f)["fidelity"]
    at = fid["at_scale"]
    assert 0 < float(at["post_peak_fraction"]) < 1
    assert not fid.get("post_peak_fraction")
    scenes = [f"{tmp_path}/{at['profile']}/fidelity/base/1/seed1/scene.yaml",
              f"{tmp_path}/{at['profile']}/fidelity/punch_speed/2/seed2/scene.yaml",
              f"{tmp_path}/smoke/fidelity/punch_speed/2/seed1/scene.yaml"]
    proc = snakemake("-j1", *scenes, "--config", "profile=smoke", f"results={tmp_path}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    for path, want in zip(scenes, [at["post_peak_fraction"]] * 2 + [None]):
        stages = {s["type"]: s for s in yaml.safe_load(open(path))["stages"]}
        assert stages["compress"].get("post_peak_fraction") == want, path


def test_study_at_scale_refuses_an_unknown_control(tmp_path):
    overlay = tmp_path / "overlay.yaml"
    overlay.write_text(yaml.safe_dump({"fidelity": {"at_scale": {
        "profile": "paper", "seeds": [1], "controls": {"punch_sped": {}}}}}))
    dry = snakemake("-n", "all", "--configfile", "studies/config.yaml", str(overlay),
                    "--config", "profile=smoke", f"results={tmp_path}")
    assert dry.returncode != 0
    assert "fidelity.at_scale.controls names 'punch_sped'" in dry.stdout + dry.stderr


def _errors(control, factors, reference, errs, se=0.0):
    rows = []
    for f, e in zip(factors, errs):
        r = {"control": control, "factor": f, "reference": reference}
        for x in OUTPUTS:
            r[f"{x}_error"] = e
            r[f"{x}_error_se"] = se
        rows.append(r)
    return pd.DataFrame(rows)


def test_profile_errors_interpolate_and_judge_against_the_scatter():
    sys.path.insert(0, str(REPO / "studies"))
    import summarise_profiles as sp
    g = _errors("time_step", [0.25, 0.5, 1.0, 2.0], 0.25, [0.0, 0.02, 0.06, 0.2])
    assert sp.error_at(g, 0.1, "strength_pa") == (0.0, 0.0)  # beyond the reference: converged
    assert sp.error_at(g, 0.25, "strength_pa") == (0.0, 0.0)
    err, _ = sp.error_at(g, math.sqrt(0.5), "strength_pa")  # halfway in log between 0.5 and 1
    assert err == pytest.approx(0.04)
    assert sp.error_at(g, 8.0, "strength_pa")[0] == pytest.approx(0.2)  # clamped
    assert not sp.measured_range(g, 8.0) and sp.measured_range(g, 1.0)
    big = _errors("particle_count", [1.0, 2.0], 2.0, [-0.3, 0.0])
    assert sp.error_at(big, 3.0, "strength_pa") == (0.0, 0.0)  # larger than the reference
    assert sp.error_at(big, 1.0, "strength_pa")[0] == pytest.approx(-0.3)

    config = yaml.safe_load((REPO / "studies/config.yaml").read_text())
    sure = pd.concat([_errors("time_step", [0.25, 1.0], 0.25, [0.0, 0.2], se=0.01)])
    t = sp.table(config, sure).set_index("profile")
    # every profile uses the same fraction: 20 % off, far beyond the scatter
    assert (t["verdict"] == "exceeds").all() and not t["within_5pct"].any()
    noisy = _errors("time_step", [0.25, 1.0], 0.25, [0.0, 0.04], se=0.05)
    t = sp.table(config, noisy).set_index("profile")
    assert (t["verdict"] == "unresolved").all() and t["within_5pct"].all()
    fine = _errors("time_step", [0.25, 1.0], 0.25, [0.0, 0.01], se=0.005)
    assert (sp.table(config, fine)["verdict"] == "within").all()


def test_profile_table_from_the_study(study):
    base, _ = study
    out = base / "tables" / "profiles_check.csv"
    proc = subprocess.run([sys.executable, str(REPO / "studies/summarise_profiles.py"), str(out),
                           str(base / "tables/fidelity.csv")], capture_output=True, text=True,
                          env=tool_env())
    assert proc.returncode == 0, proc.stderr
    t = pd.read_csv(out)
    config = yaml.safe_load((REPO / "studies/config.yaml").read_text())
    assert list(t["profile"]) == list(config["profiles"])
    assert set(t["verdict"]) <= {"within", "exceeds", "unresolved"}
    assert (t.set_index("profile").loc["paper", "particle_count_factor"]
            > t.set_index("profile").loc["smoke", "particle_count_factor"])


def test_profiles_compared_with_paper_cancel_shared_errors():
    sys.path.insert(0, str(REPO / "studies"))
    import summarise_profiles as sp
    config = yaml.safe_load((REPO / "studies/config.yaml").read_text())
    # a time-step error every profile shares (same fraction) cancels against the paper profile
    shared = _errors("time_step", [0.25, 1.0], 0.25, [0.0, 0.2], se=0.01)
    t = sp.table(config, shared).set_index("profile")
    assert (t["verdict"] == "exceeds").all()
    assert (t["verdict_vs_paper"] == "within").all()
    # a die-size error: smoke (7 d) is far from the paper's 20 d, which is the reference
    size = _errors("particle_count", [1.0, 2.0, 2.857], 2.857, [0.3, 0.1, 0.0], se=0.01)
    t = sp.table(config, size).set_index("profile")
    assert t.loc["smoke", "verdict_vs_paper"] == "exceeds"
    assert t.loc["paper", "verdict_vs_paper"] == "within"
    assert t.loc["smoke", "max_abs_diff_vs_paper_pct"] == pytest.approx(30.0)


def _fidelity_module():
    sys.path.insert(0, str(REPO / "studies"))
    import summarise_fidelity as sf
    return sf


def test_a_control_judges_the_outputs_it_names():
    sf = _fidelity_module()
    rows = []
    for control, factor, off_a, off_strength in (("base", 1.0, 0.0, 0.0),
                                                 ("fill_gravity", 0.001, 0.0, 0.0),
                                                 ("fill_gravity", 0.1, 0.02, 0.2),
                                                 ("skin", 2.0, 0.0, 0.0)):
        for seed in (1, 2):
            r = {"control": control, "factor": factor, "seed": seed,
                 "reference": 0.001 if control == "fill_gravity" else 2.0}
            for x in sf.ALL_OUTPUTS:
                r[x] = 1.0 + 0.001 * seed
            r["pressure_at_stage_a_pa"] *= 1 + off_a
            r["strength_pa"] *= 1 + off_strength
            for m in sf.MEASURES:
                r.setdefault(m, 1.0)
            rows.append(r)
    runs = pd.DataFrame(rows)
    # the factor-1 runs serve every control
    runs = pd.concat([runs, runs[runs["control"] == "base"].assign(control="fill_gravity",
                                                                   reference=0.001),
                      runs[runs["control"] == "base"].assign(control="skin")])
    runs = runs[runs["control"] != "base"]
    judged = sf.judged_outputs({"fill_gravity": {"outputs": ["pressure_at_stage_a_pa"]}})
    t = sf.errors(runs, judged=judged).set_index(["control", "factor"])
    row = t.loc[("fill_gravity", 0.1)]
    assert row["pressure_at_stage_a_pa_error"] == pytest.approx(0.02, rel=1e-6)
    assert row["strength_pa_error"] == pytest.approx(0.2, rel=1e-6)
    assert bool(row["within_5pct"])  # only stage A's pressure is judged, and it is within
    t = sf.errors(runs).set_index(["control", "factor"])
    assert not bool(t.loc[("fill_gravity", 0.1)]["within_5pct"])  # the strength, by default
    with pytest.raises(ValueError, match="pressure_at_stage_z"):
        sf.judged_outputs({"fill_gravity": {"outputs": ["pressure_at_stage_z"]}})


def test_curve_pressures_interpolate_at_the_snapshot_packings():
    sf = _fidelity_module()

    class FakeRun:
        scene = {"stages": [{"type": "fill"},
                            {"type": "compact", "snapshot_packings": [0.5, 0.6]}]}
        timeseries = {"compact": pd.DataFrame({"packing": [0.40, 0.45, 0.55, 0.65],
                                               "pressure_top": [0.0, 1.0, 3.0, 7.0]})}

    p_a, p_b = sf.curve_pressures(FakeRun())
    assert p_a == pytest.approx(2.0) and p_b == pytest.approx(5.0)
    FakeRun.scene = {"stages": [{"type": "compact", "snapshot_packings": [0.5, 0.7]}]}
    p_a, p_b = sf.curve_pressures(FakeRun())
    assert p_a == pytest.approx(2.0) and math.isnan(p_b)  # never reached
    # the Bond number of a mean particle: 6 gamma / (rho d^2 g)
    scene = {"capillary": {"model": "pendular", "surface_tension": 0.073, "contact_angle": 0.0},
             "particles": {"diameter_min": 25e-6, "diameter_max": 75e-6, "density": 5170.0}}
    assert sf.bond_number(scene, 9.81) == pytest.approx(6 * 0.073 / (5170 * 50e-6**2 * 9.81))
    assert sf.bond_number(scene, 9.81) == pytest.approx(3454, rel=1e-3)


def test_paper_table_marks_an_output_a_control_leaves_alone():
    """table_accuracy: p_c of a control of the compression (every error exactly 0) reads "=",
    not "ref." or +0.0, while a control of the compaction shows its p_c error; the reference
    rows read "ref."."""
    sys.path.insert(0, str(REPO / "paper"))
    import make_fidelity_tables as mft
    rows = []
    for control, errs in (("compress_time_step", (0.0, 0.0)), ("compact_time_step", (0.0, 0.0085))):
        for f, e in zip((0.5, 1.0), errs):
            r = {"control": control, "factor": f, "reference": 0.5, "n_seeds": 2, "setting": 0.1 * f,
                 "cost_s": 100.0 * f, "within_5pct": True, "cheapest_within_5pct": f == 1.0}
            for x, _ in mft.OUTPUTS:
                r[f"{x}_error"] = (e if x == "consolidation_pressure_pa" else 0.01 * (f != 0.5))
                r[f"{x}_error_se"] = 0.002
            rows.append(r)
    lines = [l for l in mft.table_accuracy(pd.DataFrame(rows)).splitlines() if "&" in l][1:]
    cells = [[c.strip() for c in l.rstrip("\\ ").split("&")] for l in lines]
    compress_own, compact_own = cells[1], cells[3]
    assert cells[0][4] == "ref." and cells[2][4] == "ref."
    assert compress_own[4] == "=" and compress_own[5].startswith("+1.0")
    assert compact_own[4].startswith("+0.8") or compact_own[4].startswith("+0.9"), compact_own


def test_a_stage_without_its_own_time_step_reads_the_scenes():
    """The study's setting of a stage's time_step_fraction where the stage leaves it out (the
    profile's own run of the compaction's step control) is the scene's time_step.fraction."""
    sys.path.insert(0, str(REPO / "studies"))
    import summarise_fidelity
    scene = {"time_step": {"fraction": 0.2},
             "stages": [{"type": "compact"}, {"type": "compress", "time_step_fraction": 0.1}]}
    value = summarise_fidelity._scene_value
    assert value(scene, ["stages", "compact", "time_step_fraction"]) == 0.2
    assert value(scene, ["stages", "compress", "time_step_fraction"]) == 0.1
    assert math.isnan(value(scene, ["stages", "compact", "velocity"]))
    assert math.isnan(value(scene, ["stages", "hold", "steps"]))


def test_paper_numbers_of_a_control_whose_reference_has_not_run():
    """A table assembled from part of the runs (a control's reference setting not run yet): the
    paper's macros for that control read "--", the other control's are still written, and the
    errors of the summary are NaN rather than an exception."""
    sys.path.insert(0, str(REPO / "paper"))
    sys.path.insert(0, str(REPO / "studies"))
    import make_fidelity_tables as mft
    import summarise_fidelity as sf
    rows = []
    for control, factors in (("compress_time_step", (0.5, 1.0)), ("compact_time_step", (1.0, 2.0))):
        for f in factors:
            for seed in (1, 2):
                r = {"control": control, "factor": f, "seed": seed, "reference": 0.5}
                r.update({m: 1.0 + 0.01 * seed for m in sf.MEASURES})
                r.update({x: 10.0 + f + 0.1 * seed for x in sf.ALL_OUTPUTS})
                rows.append(r)
    errors = sf.errors(pd.DataFrame(rows))
    partial = errors[errors["control"] == "compact_time_step"]
    assert partial["strength_pa_error"].isna().all()
    assert (errors[errors["control"] == "compress_time_step"]["strength_pa_error"].notna()).all()
    m = mft.Macros()
    mft.at_scale_numbers(m, errors, "paper")
    assert m.items["AtScaleCompactTimeStepReferenceSetting"][0] == "--"
    assert m.items["AtScaleCompactTimeStepOwnMaxErrorPct"][0] == "--"
    assert m.items["AtScaleCompressTimeStepReferenceSetting"][0] != "--"
    assert float(m.items["AtScaleCompressTimeStepOwnMaxErrorPct"][0]) > 0
    assert m.items["AtScaleCompressTimeStepOwnMaxErrorOutput"][0] in [lab for _, lab in mft.OUTPUTS]
    assert m.items["AtScaleCompactTimeStepOwnMaxErrorSePct"][0] == "--"
    # the post-peak stop of the study's compressions is named only where they stop
    assert "AtScalePostPeak" not in m.items
    stopped = mft.Macros()
    mft.at_scale_numbers(stopped, errors, "paper", 0.7)
    assert stopped.items["AtScalePostPeak"][0] == "0.7"
    numbers = mft.numbers(errors, None, "1", "paper").items
    assert numbers["CompactTimeStepReferenceSetting"][0] == "--"
    assert numbers["CompactTimeStepCheapestSetting"][0] == "--"
    assert numbers["CompressTimeStepReferenceSetting"][0] != "--"


def test_verdict_takes_the_seed_scatter_into_account():
    sf = _fidelity_module()
    # each setting two seeds; the reference 1.0 +- 0.001, the others off by 3 % (tight), 20 %
    # (tight) and 8 % with a seed scatter that cannot resolve it
    rows = []
    for factor, off, spread in ((0.5, 0.0, 0.001), (1.0, 0.03, 0.001), (2.0, 0.20, 0.001),
                                (4.0, 0.08, 0.15)):
        for seed, sign in ((1, -1), (2, 1)):
            r = {"control": "time_step", "factor": factor, "seed": seed, "reference": 0.5}
            for x in sf.ALL_OUTPUTS:
                r[x] = 1.0 + 0.001 * sign
            r["broken_fraction_at_peak"] = (1.0 + off) * (1.0 + spread * sign)
            for m in sf.MEASURES:
                r.setdefault(m, 1.0)
            rows.append(r)
    t = sf.errors(pd.DataFrame(rows)).set_index("factor")
    assert t.loc[0.5, "verdict"] == "within"  # the reference itself
    assert t.loc[1.0, "verdict"] == "within"
    assert t.loc[2.0, "verdict"] == "exceeds" and t.loc[2.0, "exceeding"] == "broken_fraction_at_peak"
    assert t.loc[4.0, "verdict"] == "unresolved" and t.loc[4.0, "unresolved"] == "broken_fraction_at_peak"
    assert not t.loc[4.0, "within_5pct"]  # the strict reading: its mean error is 8 %
    assert sf.verdict([("a", 0.04, 0.01)])[0] == "unresolved"  # 4 % + 2 SE crosses 5 %
    assert sf.verdict([("a", 0.04, 0.004), ("b", -0.06, 0.004)])[:2] == ("exceeds", ["b"])
