"""Tables of the accuracy-cost study, read from its run files (nothing typed by hand).

fidelity_runs.csv, one row per run:
  control, factor, seed, reference     the control, its factor on the profile's setting, the seed,
                                       the control's reference (most accurate) factor
  setting                              the scaled scene value (first key of the control)
  consolidation_pressure_pa, strength_pa, strain_at_peak, broken_fraction_at_peak
                                       the headline outputs (as in compaction.csv / strength.csv)
  pressure_at_stage_a_pa, pressure_at_stage_b_pa
                                       the compaction curve at stages A and B (the compact stage's
                                       snapshot_packings), linear between samples
  dt_fraction, compress_dt_fraction, v_sqrt_s_m_s, inertial_number_at_target
                                       time-step fraction (of the compaction; of the compression);
                                       punch speed x sqrt(mass scaling) and
                                       the inertial number at the target packing (die compaction)
  strain_rate_per_s, inertial_number_compress
                                       of the unconfined compression: I = rate d_mean sqrt(rho/sigma_c)
  particles, die_over_d, skin_over_dmin
  fill_gravity_g, bond_number_fill     the fill's gravity in g; capillary force over weight there,
                                       Bo = 6 gamma cos(theta) / (rho d_mean^2 g_eff)
  packing_loose, fill_steps            the bed's packing when the punch first touches it; the
                                       fill's steps
  steps, particle_steps, wall_time_s   every stage's steps, times particles; the run's wall time
  cpu_time_s, threads                  the run's CPU time (all threads; with the runs whose saved
                                       fill or compaction it continues) and thread count
  cost_s                               the CPU time of a one-thread run (its wall time on an idle
                                       core, and unlike the wall time not inflated when other work
                                       shares the machine), else the wall time: the cost of the
                                       result as if it were run alone, shared stages included

fidelity.csv, one row per control and factor (seeds pooled):
  (controls with `limit_variable` in the config, e.g. dt_fraction: also X_limit, X_limit_se,
  X_order, X_trend, X_converging -- the output's limit as that variable goes to 0, fitted over every run of
  the control by studies/convergence.py -- and X_error_vs_limit, X_error_vs_limit_se, and
  within_5pct_of_limit, cheapest_within_5pct_of_limit)
  n_seeds, setting, the measures above as seed means (wall_time_s, cost_s ...) and for each output X:
  X (mean), X_scatter (seed standard deviation / mean; the base runs' when one seed),
  X_error ((mean - reference mean) / reference mean), X_error_se (its standard error from the
  two seed scatters), within_5pct (|X_error| <= 5 % for every output the control's `outputs`
  names, by default the four headline ones), cheapest_within_5pct (the cheapest such setting of
  its control, by cost_s), verdict (with the scatter: "within" when every judged |X_error| +
  2 X_error_se <= 5 %, "exceeds" when some |X_error| - 2 X_error_se > 5 %, else "unresolved"),
  exceeding and unresolved (those outputs, joined by ";"); with a limit also verdict_vs_limit
  (the same against the limit; "no limit" when an output has none).

Snakemake script (rule fidelity_table), or:
    /usr/bin/python3 studies/summarise_fidelity.py RUNS.csv ERRORS.csv ROWS.json [CONFIG.yaml]
with ROWS.json a list of {control, factor, seed, run, reference} (the controls' keys from
CONFIG.yaml, default studies/config.yaml).
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "figures"))
sys.path.insert(0, str(_HERE))

import convergence  # noqa: E402
import make_scene  # noqa: E402
import summarise_compaction  # noqa: E402
import summarise_strength  # noqa: E402
from runs import Run  # noqa: E402

OUTPUTS = ("consolidation_pressure_pa", "strength_pa", "strain_at_peak", "broken_fraction_at_peak")
# The compaction curve at the snapshot packings of stages A and B (Figs. 3-5): outputs a control
# may name in its `outputs` (the fill's controls: the curve from stage A on must not move).
CURVE = ("pressure_at_stage_a_pa", "pressure_at_stage_b_pa")
ALL_OUTPUTS = OUTPUTS + CURVE
MEASURES = ("setting", "dt_fraction", "compress_dt_fraction", "v_sqrt_s_m_s", "inertial_number_at_target",
            "strain_rate_per_s", "inertial_number_compress", "particles", "die_over_d",
            "skin_over_dmin", "fill_gravity_g", "bond_number_fill", "packing_loose", "fill_steps",
            "steps", "particle_steps", "wall_time_s", "cpu_time_s", "cost_s")
TOLERANCE = 0.05


def _scene_value(scene, path):
    path = list(path)
    if path[0] == "stages":
        for st in scene.get("stages", []):
            if st.get("type") == path[1]:
                if path[2] in st:
                    return float(st[path[2]])
                default = make_scene.stage_step_default(scene, path)  # the scene's step
                return float("nan") if default is None else float(default)
        return float("nan")
    node = scene
    for k in path:
        node = node[k]
    return float(node)


def curve_pressures(run):
    """The upper punch pressure of the die compaction where the packing first reaches the
    snapshot packings of stages A and B (the compact stage's snapshot_packings, linear between
    samples); NaN where the run has no such packing."""
    compact = next((st for st in run.scene.get("stages", []) if st.get("type") == "compact"), {})
    targets = list(compact.get("snapshot_packings", []))[:2]
    ts = run.timeseries["compact"]
    phi, p = ts["packing"].to_numpy(float), ts["pressure_top"].to_numpy(float)
    out = []
    for target in targets:
        above = np.nonzero(phi >= target)[0]
        if not len(above) or above[0] == 0:
            out.append(float("nan"))
            continue
        k = above[0]
        w = (target - phi[k - 1]) / (phi[k] - phi[k - 1])
        out.append(float(p[k - 1] + w * (p[k] - p[k - 1])))
    return out + [float("nan")] * (2 - len(out))


def bond_number(scene, g_eff):
    """Capillary force over weight of a mean particle in the fill: the pendular bridge's largest
    force between two mean particles, 2 pi R gamma cos(theta) with R = d/2, over m g_eff
    (Bo = 6 gamma cos(theta) / (rho d^2 g_eff)); NaN without bridges."""
    cap = scene.get("capillary", {})
    if cap.get("model", "off") == "off" or not g_eff:
        return float("nan")
    part = scene["particles"]
    d = 0.5 * (float(part["diameter_min"]) + float(part["diameter_max"]))
    gamma_cos = float(cap["surface_tension"]) * math.cos(float(cap.get("contact_angle", 0.0)))
    return 6 * gamma_cos / (float(part["density"]) * d * d * g_eff)


def run_row(run, control, factor, seed, reference, first_key=None):
    comp = summarise_compaction.summarise(run)
    strength = summarise_strength.summarise(run)
    scene = run.scene
    part = scene["particles"]
    d_mean = 0.5 * (float(part["diameter_min"]) + float(part["diameter_max"]))
    rho = float(part["density"])
    c_attrs = run.stage_attrs("compact")
    k_attrs = run.stage_attrs("compress")
    rate = float(k_attrs["strain_rate"])
    sigma = float(strength["strength_pa"])
    steps = sum(float(run.stage_attrs(s).get("steps", 0)) for s in run.stages)
    n = int(comp["particles"])
    skin = scene.get("neighbor", {}).get("skin", 0.25 * float(part["diameter_min"]))
    f_attrs = run.stage_attrs("fill")
    g_scale = float(f_attrs["gravity_scale"])
    p_a, p_b = curve_pressures(run)
    row = {
        "control": control,
        "factor": float(factor),
        "seed": int(seed),
        "reference": float(reference),
        "setting": _scene_value(scene, first_key) if first_key else float("nan"),
        "consolidation_pressure_pa": comp["consolidation_pressure_pa"],
        "strength_pa": sigma,
        "strain_at_peak": strength["strain_at_peak"],
        "broken_fraction_at_peak": strength["broken_fraction_at_peak"],
        "pressure_at_stage_a_pa": p_a,
        "pressure_at_stage_b_pa": p_b,
        "dt_fraction": float(c_attrs["dt_fraction"]),
        "compress_dt_fraction": float(k_attrs.get("dt_fraction", c_attrs["dt_fraction"])),
        "v_sqrt_s_m_s": float(c_attrs["punch_velocity"]) * math.sqrt(float(c_attrs["mass_scaling"])),
        "inertial_number_at_target": comp["inertial_number_at_target"],
        "strain_rate_per_s": rate,
        "inertial_number_compress": rate * d_mean * math.sqrt(rho / sigma) if sigma > 0 else np.nan,
        "particles": n,
        "die_over_d": float(scene["die"]["diameter"]) / d_mean,
        "skin_over_dmin": float(skin) / float(part["diameter_min"]),
        "fill_gravity_g": g_scale,
        "bond_number_fill": bond_number(scene, float(scene.get("gravity", 9.81)) * g_scale),
        "packing_loose": float(run.timeseries["compact"]["packing"].iloc[0]),
        "fill_steps": float(f_attrs.get("steps", 0)),
        "steps": steps,
        "particle_steps": steps * n,
        "wall_time_s": float(run.attrs["wall_time_s"]),
        "cpu_time_s": float(run.attrs.get("cpu_time_s", np.nan)),
        "threads": int(float(run.attrs["threads"])),
    }
    row["cost_s"] = (row["cpu_time_s"] if row["threads"] == 1 and np.isfinite(row["cpu_time_s"])
                     else row["wall_time_s"])
    return row


def verdict(errs):
    """The verdict on [(output, error, se)] at TOLERANCE with two standard errors: ("within" |
    "exceeds" | "unresolved", the outputs that exceed, those unresolved)."""
    exceeding = [x for x, e, se in errs if abs(e) - 2 * se > TOLERANCE]
    unresolved = [x for x, e, se in errs if abs(e) - 2 * se <= TOLERANCE < abs(e) + 2 * se]
    if exceeding:
        return "exceeds", exceeding, unresolved
    return ("unresolved" if unresolved else "within"), exceeding, unresolved


def errors(runs, limit_variables=None, judged=None):
    """Per control and factor: seed means, scatter, error against the control's reference;
    for a control in limit_variables ({control: run column}), also against the limit of each
    output as that column goes to 0. within_5pct asks it of the outputs judged[control]
    (default OUTPUTS); the errors of every output in ALL_OUTPUTS are in the table."""
    limit_variables = limit_variables or {}
    judged = judged or {}
    base = runs[runs["factor"] == 1.0].drop_duplicates("seed")  # shared by every control
    base_scatter = {
        x: (base[x].std(ddof=1) / abs(base[x].mean()) if len(base) > 1 else np.nan)
        for x in ALL_OUTPUTS
    }
    rows = []
    for (control, factor), g in runs.groupby(["control", "factor"], sort=False):
        reference = float(g["reference"].iloc[0])
        ref = runs[(runs["control"] == control) & (runs["factor"] == reference)]
        row = {"control": control, "factor": factor, "reference": reference, "n_seeds": len(g)}
        for m in MEASURES:
            row[m] = g[m].mean()
        ok = True
        asked = judged.get(control, OUTPUTS)
        judged_errs = []
        for x in ALL_OUTPUTS:
            mean, ref_mean = g[x].mean(), ref[x].mean()
            sd = g[x].std(ddof=1) if len(g) > 1 else base_scatter[x] * abs(mean)
            sd_ref = ref[x].std(ddof=1) if len(ref) > 1 else base_scatter[x] * abs(ref_mean)
            row[x] = mean
            row[f"{x}_scatter"] = sd / abs(mean) if mean else np.nan
            err = (mean - ref_mean) / ref_mean if ref_mean else np.nan
            row[f"{x}_error"] = err
            row[f"{x}_error_se"] = (
                math.sqrt(sd**2 / len(g) + sd_ref**2 / len(ref)) / abs(ref_mean)
                if ref_mean else np.nan
            )
            if x in asked:
                ok = ok and bool(abs(err) <= TOLERANCE)
                judged_errs.append((x, err, 0.0 if factor == reference else row[f"{x}_error_se"]))
        row["within_5pct"] = ok
        v, exceeding, unresolved = verdict(judged_errs)
        row["verdict"] = v
        row["exceeding"] = ";".join(exceeding)
        row["unresolved"] = ";".join(unresolved)
        var = limit_variables.get(control)
        if var:
            every = runs[runs["control"] == control]
            ok_lim = True
            lim_errs, no_limit = [], False
            for x in OUTPUTS:
                f = convergence.fit_limit(every[var], every[x])
                lim, mean = f["limit"], g[x].mean()
                sd = g[x].std(ddof=1) if len(g) > 1 else base_scatter[x] * abs(mean)
                row[f"{x}_limit"] = lim
                row[f"{x}_limit_se"] = f["limit_se"]
                row[f"{x}_order"] = f["order"]
                row[f"{x}_trend"] = f["trend"]
                row[f"{x}_converging"] = f["converging"]
                err = (mean - lim) / lim if lim else np.nan
                row[f"{x}_error_vs_limit"] = err
                row[f"{x}_error_vs_limit_se"] = (math.sqrt(sd**2 / len(g) + f["limit_se"] ** 2)
                                                 / abs(lim) if lim else np.nan)
                ok_lim = ok_lim and bool(f["converging"] and abs(err) <= TOLERANCE)
                if f["converging"] and np.isfinite(err):
                    lim_errs.append((x, err, row[f"{x}_error_vs_limit_se"]))
                else:
                    no_limit = True
            row["within_5pct_of_limit"] = ok_lim
            row["verdict_vs_limit"] = "no limit" if no_limit else verdict(lim_errs)[0]
        rows.append(row)
    t = pd.DataFrame(rows)
    t["cheapest_within_5pct"] = False
    for control, g in t.groupby("control", sort=False):
        ok = g[g["within_5pct"]]
        if len(ok):
            t.loc[ok["cost_s"].idxmin(), "cheapest_within_5pct"] = True
    if "within_5pct_of_limit" in t:
        t["cheapest_within_5pct_of_limit"] = False
        for control, g in t.groupby("control", sort=False):
            ok = g[g["within_5pct_of_limit"].fillna(False).astype(bool)]
            if len(ok):
                t.loc[ok["cost_s"].idxmin(), "cheapest_within_5pct_of_limit"] = True
    return t


def build(rows, first_keys=None, limit_variables=None, judged=None):
    first_keys = first_keys or {}
    records = [
        run_row(Run(r["run"]), r["control"], r["factor"], r["seed"], r["reference"],
                first_keys.get(r["control"]))
        for r in rows
    ]
    runs = pd.DataFrame(records)
    return runs, errors(runs, limit_variables, judged)


def write(runs_csv, errors_csv, rows, first_keys=None, limit_variables=None, judged=None):
    runs, errs = build(rows, first_keys, limit_variables, judged)
    for path, t in ((runs_csv, runs), (errors_csv, errs)):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(str(path) + ".tmp")
        t.to_csv(tmp, index=False, float_format="%.6g")
        tmp.replace(path)
    return runs, errs


def main(argv):
    if len(argv) not in (3, 4):
        sys.exit(__doc__)
    rows = json.loads(Path(argv[2]).read_text())
    import yaml  # noqa: PLC0415 (the command line reads the controls' keys from the config)
    config = yaml.safe_load(Path(argv[3] if len(argv) == 4 else _HERE / "config.yaml").read_text())
    controls = config.get("fidelity", {}).get("controls", {})
    first_keys = {n: c["keys"][0] for n, c in controls.items()}
    runs, errs = write(argv[0], argv[1], rows, first_keys, limit_variables(controls),
                       judged_outputs(controls))
    print(errs.to_string(index=False))


def limit_variables(controls):
    """{control: the run column whose limit at 0 the control's `limit_variable` names}."""
    out = {}
    for name, c in controls.items():
        var = c.get("limit_variable")
        if var:
            if var not in MEASURES:
                raise ValueError(f"fidelity control {name!r}: limit_variable {var!r} is not a "
                                 f"measure of the runs; allowed: {list(MEASURES)}")
            out[name] = var
    return out


def judged_outputs(controls):
    """{control: the outputs its within_5pct judges}: a control's `outputs`, else OUTPUTS."""
    out = {}
    for name, c in controls.items():
        asked = c.get("outputs")
        if asked is not None:
            bad = [x for x in asked if x not in ALL_OUTPUTS]
            if bad:
                raise ValueError(f"fidelity control {name!r}: outputs {bad} are not outputs of "
                                 f"the runs; allowed: {list(ALL_OUTPUTS)}")
            out[name] = tuple(asked)
    return out


def run_from_snakemake(sm):
    controls = sm.config.get("fidelity", {}).get("controls", {})
    first_keys = {name: c["keys"][0] for name, c in controls.items()}
    with open(sm.log[0], "w") as log:
        runs, errs = write(sm.output.runs, sm.output.errors, sm.params.rows, first_keys,
                           limit_variables(controls), judged_outputs(controls))
        log.write(errs.to_string(index=False) + "\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
