"""The reproduced-vs-reported table (studies/summarise_reported.py) and its LaTeX
(paper/make_reported_table.py) on small hand-made result tables whose verdicts are known."""
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from conftest import REPO, tool_env

sys.path.insert(0, str(REPO / "studies"))
import published as P  # noqa: E402

SCRIPT = REPO / "studies" / "summarise_reported.py"
TEX = REPO / "paper" / "make_reported_table.py"
SCATTER = {"consolidation_pressure_pa": 0.03, "strength_pa": 0.05, "strain_at_peak": 0.02,
           "broken_fraction_at_peak": 0.1}


def write_inputs(d, pressures=None, lam_power=2.0, sigma_curvature=0.0, lam_strains=None):
    """Result tables of three cases and two sweeps: case 1 and 3 at the published pressure,
    case 2 not (unless `pressures`), strength linear in the pressure, ~ lambda^lam_power, linear
    in sigma_b (plus sigma_curvature sigma^2), peak strain 4 %, mostly shear breaks."""
    d.mkdir(parents=True, exist_ok=True)
    cases = ["1", "2", "3"]
    if pressures is None:
        pressures = [P.TABLE2["1"]["pressure_pa"], 40.0e6, P.TABLE2["3"]["pressure_pa"]]
    packing = [P.TABLE2[c]["packing"] for c in cases]
    pd.DataFrame({"case": cases, "consolidation_pressure_pa": pressures,
                  "packing_reached": [p + 1e-5 for p in packing]}).to_csv(d / "compaction.csv",
                                                                         index=False)
    strength = [0.02 * p for p in pressures]
    pd.DataFrame({"case": cases, "consolidation_pressure_pa": pressures, "strength_pa": strength,
                  "strain_at_peak": [0.04, 0.041, 0.039], "broken_tension_at_peak": [3, 3, 3],
                  "broken_shear_at_peak": [40, 40, 40]}).to_csv(d / "strength.csv", index=False)
    lam = np.array([0.4, 0.55, 0.68, 0.85, 1.0])
    eps = lam_strains if lam_strains is not None else [0.04] * 5
    pd.DataFrame({"sweep": "lambda", "key": "bonds.radius_multiplier", "value": lam,
                  "strength_pa": 1e6 * lam ** lam_power, "strain_at_peak": eps}).to_csv(
        d / "sweep_lambda.csv", index=False)
    sig = np.array([5e6, 10e6, 15e6, 20e6, 25e6])
    pd.DataFrame({"sweep": "sigma_b", "key": "bonds.strength", "value": sig,
                  "strength_pa": 0.08 * sig + sigma_curvature * sig ** 2,
                  "strain_at_peak": 0.04}).to_csv(d / "sweep_sigma_b.csv", index=False)
    stages = [("1", "loading", 0.4), ("1", "A", 0.525), ("1", "B", 0.648), ("1", "C", 0.70201),
              ("1", "D", 0.64)]
    pd.DataFrame(stages, columns=["case", "series", "packing"]).assign(pressure_mpa=1.0).to_csv(
        d / "fig03.csv", index=False)
    pd.DataFrame({"strain": [0.0110003, 0.0251004, 0.0456002, 0.0613005],
                  "broken_tension": [0, 1, 5, 20], "broken_shear": [0, 9, 60, 200],
                  "broken_total": [0, 10, 65, 220]}).to_csv(d / "fig08.csv", index=False)
    rows = []
    for control, factor, ref, die in (("time_step", 1.0, 0.25, 7.0),
                                      ("particle_count", 1.0, 2.857, 7.0),
                                      ("particle_count", 2.857, 2.857, 20.0)):
        row = {"control": control, "factor": factor, "reference": ref, "n_seeds": 3,
               "die_over_d": die, "consolidation_pressure_pa_error": 0.25 if factor == 1 else 0,
               "consolidation_pressure_pa_error_se": 0.03}
        row.update({f"{k}_scatter": v for k, v in SCATTER.items()})
        rows.append(row)
    pd.DataFrame(rows).to_csv(d / "fidelity.csv", index=False)
    return d


def run(d, scatter=True, out=None):
    out = out or d / "reported.csv"
    cmd = [sys.executable, str(SCRIPT), str(out), "--compaction", str(d / "compaction.csv"),
           "--strength", str(d / "strength.csv"), "--sweep", str(d / "sweep_lambda.csv"),
           "--sweep", str(d / "sweep_sigma_b.csv"), "--stages", str(d / "fig03.csv"),
           "--failure", str(d / "fig08.csv")]
    if scatter:
        cmd += ["--scatter", str(d / "fidelity.csv"), "--scatter-profile", "smoke"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=tool_env())
    return proc, out


def rows(out):
    return pd.read_csv(out).set_index("id")


def test_verdicts_follow_the_scatter(tmp_path):
    proc, out = run(write_inputs(tmp_path))
    assert proc.returncode == 0, proc.stderr
    t = rows(out)
    assert t.loc["table2_case1_pressure", "verdict"] == "agrees within scatter"
    assert t.loc["table2_case1_pressure", "published"] == pytest.approx(31.60)
    case2 = t.loc["table2_case2_pressure"]
    assert case2["verdict"] == "differs"
    assert case2["ours"] == pytest.approx(40.0)
    assert case2["scatter"] == pytest.approx(0.03 * 40.0)  # the study's relative scatter
    assert case2["difference"] == pytest.approx(40.0 - 23.62)
    assert "seed scatter of profile smoke" in case2["scatter_source"]
    assert t.loc["table2_case1_packing", "verdict"] == "agrees (prescribed input)"
    assert t.loc["stage_B_packing", "verdict"] == "agrees (prescribed input)"
    assert t.loc["stage_D_packing", "verdict"] == "not compared"
    assert t.loc["peak_strain_case1", "verdict"] == "agrees within scatter"
    assert t.loc["failure_stage_C_strain", "ours"] == pytest.approx(4.56002)
    assert t.loc["failure_stage_A_shear_share", "verdict"].startswith("not tested")
    assert t.loc["failure_stage_D_shear_share", "ours"] == pytest.approx(100 * 200 / 220)
    assert t.loc["failure_stage_D_shear_share", "verdict"].startswith("agrees")
    assert t.loc["strength_vs_pressure_linear", "ours"] == pytest.approx(1.0)
    assert t.loc["strength_vs_pressure_linear", "verdict"] == "agrees within scatter"
    assert t.loc["strength_vs_lambda_nonlinear", "ours"] == pytest.approx(2.0)
    assert t.loc["strength_vs_lambda_nonlinear", "verdict"].startswith("agrees")
    assert t.loc["strength_vs_sigma_b_linear", "verdict"] == "agrees within scatter"
    assert t.loc["peak_strain_vs_lambda_spread", "ours"] == pytest.approx(0.0)
    assert t.loc["peak_strain_vs_lambda_spread", "verdict"] == "agrees within scatter"
    die = t.loc["die_size_pressure_change"]
    assert die["ours"] == pytest.approx(25.0) and die["verdict"].startswith("not comparable")


def test_claims_that_fail_say_differs(tmp_path):
    d = write_inputs(tmp_path, pressures=[31.6e6, 31.7e6, 31.8e6], lam_power=1.0,
                     sigma_curvature=3e-9, lam_strains=[0.03, 0.035, 0.04, 0.045, 0.05])
    proc, out = run(d)
    assert proc.returncode == 0, proc.stderr
    t = rows(out)
    # strength flat against pressure (the three within 0.6 %): no significant rise
    assert t.loc["strength_vs_pressure_linear", "verdict"].startswith("differs")
    assert t.loc["strength_vs_lambda_nonlinear", "ours"] == pytest.approx(1.0)
    assert t.loc["strength_vs_lambda_nonlinear", "verdict"].startswith("differs")
    assert t.loc["strength_vs_sigma_b_linear", "verdict"].startswith("differs")
    assert t.loc["peak_strain_vs_lambda_spread", "ours"] == pytest.approx(50.0)
    assert t.loc["peak_strain_vs_lambda_spread", "verdict"] == "differs"


def test_without_a_scatter_table_single_seeds_say_one_seed(tmp_path):
    proc, out = run(write_inputs(tmp_path), scatter=False)
    assert proc.returncode == 0, proc.stderr
    t = rows(out)
    assert t.loc["table2_case2_pressure", "verdict"] == "one seed"
    assert t.loc["table2_case2_pressure", "scatter_source"] == "one seed"
    assert t.loc["strength_vs_sigma_b_linear", "verdict"] == "one seed"
    assert t.loc["table2_case1_packing", "verdict"] == "agrees (prescribed input)"
    assert t.loc["die_size_pressure_change", "verdict"].startswith("not in this result set")


def test_a_study_of_one_seed_gives_no_scatter(tmp_path):
    d = write_inputs(tmp_path)
    pd.read_csv(d / "fidelity.csv").assign(n_seeds=1).to_csv(d / "fidelity.csv", index=False)
    proc, out = run(d)
    assert proc.returncode == 0, proc.stderr
    t = rows(out)
    assert t.loc["table2_case2_pressure", "verdict"] == "one seed"
    assert t.loc["strength_vs_lambda_nonlinear", "verdict"] == "one seed"
    assert t.loc["die_size_pressure_change", "ours"] == pytest.approx(25.0)


def test_several_seeds_give_their_own_scatter(tmp_path):
    d = write_inputs(tmp_path)
    t = pd.read_csv(d / "compaction.csv")
    t = pd.concat([t.assign(seed=1), t.assign(seed=2, consolidation_pressure_pa=lambda x:
                                                 x["consolidation_pressure_pa"] + 2e6)])
    t.to_csv(d / "compaction.csv", index=False)
    proc, out = run(d)
    assert proc.returncode == 0, proc.stderr
    row = rows(out).loc["table2_case1_pressure"]
    assert row["n_seeds"] == 2 and row["scatter_source"] == "2 seeds"
    assert row["ours"] == pytest.approx(32.6, rel=1e-5)
    assert row["scatter"] == pytest.approx(2 ** 0.5, rel=1e-5)


def test_bad_input_is_named(tmp_path):
    d = write_inputs(tmp_path)
    pd.read_csv(d / "strength.csv").drop(columns=["strain_at_peak"]).to_csv(d / "strength.csv",
                                                                            index=False)
    proc, out = run(d)
    assert proc.returncode != 0
    assert "strength.csv" in proc.stderr and "strain_at_peak" in proc.stderr
    assert not out.exists()
    d = write_inputs(tmp_path / "b")
    (d / "fig08.csv").unlink()
    proc, _ = run(d)
    assert proc.returncode != 0 and "fig08.csv" in proc.stderr and "no such file" in proc.stderr


def test_latex_table_and_numbers(tmp_path):
    proc, out = run(write_inputs(tmp_path))
    assert proc.returncode == 0, proc.stderr
    gen = tmp_path / "generated"
    proc = subprocess.run([sys.executable, str(TEX), str(gen), str(out)], capture_output=True,
                          text=True, timeout=120, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    table = (gen / "table_reported.tex").read_text()
    t = pd.read_csv(out)
    body = [line for line in table.splitlines() if line.endswith("\\\\")][1:]  # not the head
    assert len(body) == len(t)
    assert "31.60\\,MPa" in table and "40.0 $\\pm$ 1.2\\,MPa" in table
    macros = dict(re.findall(r"^\\newcommand\{\\(\w+)\}\{(.*?)\}", (gen / "reported_numbers.tex")
                             .read_text(), re.M))
    assert int(macros["ReportedRows"]) == len(t)
    agree = int(t["verdict"].str.startswith("agrees").sum())
    assert int(macros["ReportedAgree"]) == agree
    assert macros["PublishedCaseOneForceOverDieMPa"] == "32.6"
    assert macros["PublishedCaseOneForceOverBoreMPa"] == "31.6"


def test_rolling_reading_at_scale_numbers(tmp_path):
    proc, out = run(write_inputs(tmp_path))
    assert proc.returncode == 0, proc.stderr
    rolling = tmp_path / "rolling.csv"
    pd.DataFrame([
        {"case": 1, "rolling": "constant_torque", "consolidation_pressure_pa": 34.0e6,
         "pressure_at_stage_a_pa": 0.8e6},
        {"case": 1, "rolling": "off", "consolidation_pressure_pa": 25.5e6,
         "pressure_at_stage_a_pa": 0.02e6},
        {"case": 3, "rolling": "off", "consolidation_pressure_pa": 13.0e6,
         "pressure_at_stage_a_pa": 0.02e6},
    ]).to_csv(rolling, index=False)
    gen = tmp_path / "generated"
    proc = subprocess.run([sys.executable, str(TEX), str(gen), str(out), str(rolling)],
                          capture_output=True, text=True, timeout=120, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    macros = dict(re.findall(r"^\\newcommand\{\\(\w+)\}\{(.*?)\}", (gen / "reported_numbers.tex")
                             .read_text(), re.M))
    assert macros["RollingAtScaleOffCaseOnePcMPa"] == "25.5"
    assert macros["RollingAtScaleOffCaseOneChangePct"] == "-25"  # 25.5 / 34.0 - 1
    assert macros["RollingAtScaleOffCaseOneStageAChangePct"] == "-98"
    assert macros["RollingAtScaleOffCaseOneVsTableTwoPct"] == "-19"  # 25.5 / 31.60 - 1
    assert macros["RollingAtScaleOffCaseThreeVsTableTwoPct"] == "-18"  # 13.0 / 15.77 - 1
    assert "RollingAtScaleOffCaseThreeChangePct" not in macros  # no constant torque of case 3
    # a law it does not know is named
    pd.read_csv(rolling).assign(rolling="spring").to_csv(rolling, index=False)
    proc = subprocess.run([sys.executable, str(TEX), str(gen), str(out), str(rolling)],
                          capture_output=True, text=True, timeout=120, env=tool_env())
    assert proc.returncode != 0 and "spring" in proc.stderr
