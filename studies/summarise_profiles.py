"""Summary table of the fidelity profiles, read against the accuracy-cost study.

Each profile of studies/config.yaml is placed on every control's axis of the study (a factor
relative to the profile the study varied) and given the study's measured error there: the error
of the nearest measured settings, interpolated in log(factor); a profile at or beyond the
control's reference (on its accurate side) gets 0. A profile is `within_5pct` when every error of
every control is at most 5 %: that is the study's estimate of its distance from the converged
result, not a measured comparison with a run of another profile.

Where each profile sits on a control's axis (study profile: subscript 0):
  time_step       dt_fraction / dt_fraction_0
  compress_time_step  the compression's own fraction / that of the study profile
  mass_scaling    (v sqrt(s) / (v sqrt(s))_0)^2 of the die compaction (the study scales s at a
                  fixed v; only v sqrt(s) matters: mass scaling is time stretched by sqrt(s))
  punch_speed     (v / h) / (v / h)_0 of the unconfined compression, h the compact height
                  estimated as N <V> / (0.64 pi D^2 / 4) (strain rate)
  particle_count  (D / <d>) / (D / <d>)_0 (the study scales N as D^3)
  skin            (skin / d_min) / (skin / d_min)_0
  fill_gravity    g / g_0 of the fill
  fill_packing    the generated bed's packing / that of the study profile
A control is read on the outputs its `outputs` names (the fill's: the compaction curve at stages
A and B, p_c and the strength), the others on the four headline outputs.

Columns, one row per profile: profile, particles, die_over_d, dt_fraction, v_sqrt_s_m_s,
compress_strain_rate_est, skin_over_dmin, for each control C: C_factor, C_in_range (inside the
measured settings) and for each headline output X: C_X_error (signed, the study's) and C_X_error_se, then max_abs_error_pct, worst
(control:output), within_5pct (every |error| <= 5 %), verdict: "within" when every |error| + 2 se
<= 5 %, "exceeds" when some |error| - 2 se > 5 % (listed in `exceeds`), else "unresolved" (the
seeds cannot tell; listed in `unresolved`); the same against the profile `paper` (the
difference of the study's errors at the two profiles' settings, control by control: what a
profile loses relative to the paper's set-up): max_abs_diff_vs_paper_pct, verdict_vs_paper,
exceeds_vs_paper, and the measured wall time per case run where run files are given
(wall_time_case_s: mean over the given runs of that profile).

Snakemake script (rule profile_table), or:
    /usr/bin/python3 studies/summarise_profiles.py OUT.csv FIDELITY.csv [--config studies/config.yaml]
        [--runs PROFILE=RUN.h5 ...]
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))

from make_scene import build_scene, resolve_profiles  # noqa: E402

OUTPUTS = ("consolidation_pressure_pa", "strength_pa", "strain_at_peak", "broken_fraction_at_peak")
TOLERANCE = 0.05
PACKING_EST = 0.64  # compact packing for the height estimate


def _stage(scene, kind):
    for st in scene["stages"]:
        if st["type"] == kind:
            return st
    return {}


def settings(scene):
    p = scene["particles"]
    dmin, dmax = float(p["diameter_min"]), float(p["diameter_max"])
    d_mean = 0.5 * (dmin + dmax)
    v_mean = math.pi / 6 * (dmax**4 - dmin**4) / (4 * (dmax - dmin))  # <d^3> of a uniform d
    n = int(p["count"])
    D = float(scene["die"]["diameter"])
    h = n * v_mean / (PACKING_EST * math.pi * D * D / 4)
    comp, press = _stage(scene, "compact"), _stage(scene, "compress")
    return {
        "particles": n,
        "die_over_d": D / d_mean,
        "dt_fraction": float(scene.get("time_step", {}).get("fraction", 0.2)),
        "compress_dt_fraction": float(press.get("time_step_fraction",
                                                scene.get("time_step", {}).get("fraction", 0.2))),
        "v_sqrt_s_m_s": float(comp["velocity"]) * math.sqrt(float(comp.get("mass_scaling", 1.0))),
        "compress_strain_rate_est": float(press["velocity"]) / h,
        "skin_over_dmin": float(scene.get("neighbor", {}).get("skin", 0.25 * dmin)) / dmin,
        "fill_gravity_g": float(_stage(scene, "fill").get("gravity_scale", 1.0)),
        "fill_packing": float(_stage(scene, "fill").get("packing", 0.3)),
    }


def factors(s, s0):
    return {
        "time_step": s["dt_fraction"] / s0["dt_fraction"],
        "compress_time_step": s["compress_dt_fraction"] / s0["compress_dt_fraction"],
        "mass_scaling": (s["v_sqrt_s_m_s"] / s0["v_sqrt_s_m_s"]) ** 2,
        "punch_speed": s["compress_strain_rate_est"] / s0["compress_strain_rate_est"],
        "particle_count": s["die_over_d"] / s0["die_over_d"],
        "skin": s["skin_over_dmin"] / s0["skin_over_dmin"],
        "fill_gravity": s["fill_gravity_g"] / s0["fill_gravity_g"],
        "fill_packing": s["fill_packing"] / s0["fill_packing"],
    }


def error_at(g, factor, output):
    """The study's error of `output` for control rows g at `factor` and its standard error (log
    interpolation between the measured settings)."""
    g = g.sort_values("factor")
    f = g["factor"].to_numpy(float)
    e = g[f"{output}_error"].to_numpy(float)
    se = np.nan_to_num(g[f"{output}_error_se"].to_numpy(float), nan=0.0)
    ref = float(g["reference"].iloc[0])
    accurate_low = ref <= f.min()  # the reference is the smallest factor (e.g. time step)
    if (accurate_low and factor <= ref) or (not accurate_low and factor >= ref):
        return 0.0, 0.0
    x = math.log(factor)
    # clamps beyond the measured range
    return float(np.interp(x, np.log(f), e)), float(np.interp(x, np.log(f), se))


def measured_range(g, factor):
    """False when factor lies outside the control's measured settings (the error is then the
    nearest measured one, a lower bound on the inaccurate side)."""
    f = g["factor"].to_numpy(float)
    return bool(f.min() * (1 - 1e-9) <= factor <= f.max() * (1 + 1e-9))


def verdict(diffs):
    """diffs: [(what, error, standard error)] -> (verdict, exceeding, unresolved)."""
    exceeds = [w for w, e, se in diffs if abs(e) - 2 * se > TOLERANCE]
    unresolved = [w for w, e, se in diffs if abs(e) - 2 * se <= TOLERANCE < abs(e) + 2 * se]
    return ("exceeds" if exceeds else ("unresolved" if unresolved else "within")), exceeds, unresolved


def table(config, errors, runs=None, compare_to="paper"):
    runs = runs or {}
    study_profile = str((config.get("fidelity") or {}).get("profile") or config["profile"])
    base = {"scene": config["scene"], "stages": config["stages"]}
    cases = {str(k): v for k, v in config["cases"].items()}
    case = cases[str(config["fidelity"]["case"])]
    profiles = resolve_profiles(config["profiles"])
    s0 = settings(build_scene(base, profiles[study_profile], case))
    controls = (config.get("fidelity") or {}).get("controls") or {}
    judged = {c: tuple((controls.get(c) or {}).get("outputs") or OUTPUTS) for c in factors(s0, s0)}
    rows = []
    for name, prof in profiles.items():
        s = settings(build_scene(base, prof, case))
        row = {"profile": name, **s}
        worst, worst_what = 0.0, ""
        exceeds, unresolved = [], []
        for control, factor in factors(s, s0).items():
            g = errors[errors["control"] == control]
            row[f"{control}_factor"] = factor
            if g.empty:
                continue
            row[f"{control}_in_range"] = measured_range(g, factor)
            for x in judged[control]:
                err, se = error_at(g, factor, x)
                row[f"{control}_{x}_error"] = err
                row[f"{control}_{x}_error_se"] = se
                if abs(err) > worst:
                    worst, worst_what = abs(err), f"{control}:{x}"
                if abs(err) - 2 * se > TOLERANCE:
                    exceeds.append(f"{control}:{x}")
                elif abs(err) + 2 * se > TOLERANCE:
                    unresolved.append(f"{control}:{x}")
        row["max_abs_error_pct"] = 100 * worst
        row["worst"] = worst_what
        row["within_5pct"] = worst <= TOLERANCE
        # against two standard errors of the seed scatter: "within" only if every error is
        # below 5 % by more than that, "exceeds" if one is above it by more than that
        row["verdict"] = "exceeds" if exceeds else ("unresolved" if unresolved else "within")
        row["exceeds"] = " ".join(exceeds)
        row["unresolved"] = " ".join(unresolved)
        if name in runs:
            from runs import Run  # noqa: PLC0415 (figures/ is only needed for measured rows)
            walls = [float(Run(p).attrs["wall_time_s"]) for p in runs[name]]
            row["wall_time_case_s"] = float(np.mean(walls))
        rows.append(row)
    t = pd.DataFrame(rows)
    # Against the `compare_to` profile (the paper's set-up): what a profile loses relative to it,
    # control by control (the errors both share, e.g. of the same time step, cancel).
    if compare_to in set(t["profile"]):
        ref = t.set_index("profile").loc[compare_to]
        for i, row in t.iterrows():
            diffs = []
            for control in factors(s0, s0):
                for x in judged[control]:
                    key = f"{control}_{x}_error"
                    if key not in t:
                        continue
                    same = math.isclose(float(row[f"{control}_factor"]),
                                        float(ref[f"{control}_factor"]), rel_tol=1e-9)
                    d = 0.0 if same else float(row[key]) - float(ref[key])
                    se = 0.0 if same else math.hypot(float(row[key + "_se"]), float(ref[key + "_se"]))
                    diffs.append((f"{control}:{x}", d, se))
            v, ex, un = verdict(diffs)
            t.loc[i, f"max_abs_diff_vs_{compare_to}_pct"] = 100 * max((abs(d) for _, d, _ in diffs),
                                                                      default=0.0)
            t.loc[i, f"verdict_vs_{compare_to}"] = v
            t.loc[i, f"exceeds_vs_{compare_to}"] = " ".join(ex)
    return t


def write(out, config, errors_csv, runs=None):
    t = table(config, pd.read_csv(errors_csv), runs)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(str(out) + ".tmp")
    t.to_csv(tmp, index=False, float_format="%.6g")
    tmp.replace(out)
    return t


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("errors")
    ap.add_argument("--config", default=str(_HERE / "config.yaml"))
    ap.add_argument("--runs", nargs="*", default=[], metavar="PROFILE=RUN.h5")
    a = ap.parse_args(argv)
    sys.path.insert(0, str(_HERE.parent / "figures"))
    runs = {}
    for item in a.runs:
        name, path = item.split("=", 1)
        runs.setdefault(name, []).append(path)
    t = write(a.out, yaml.safe_load(Path(a.config).read_text()), a.errors, runs)
    cols = ["profile", "particles", "die_over_d", "dt_fraction", "v_sqrt_s_m_s",
            "compress_strain_rate_est", "max_abs_error_pct", "worst", "verdict",
            "max_abs_diff_vs_paper_pct", "verdict_vs_paper"]
    if "wall_time_case_s" in t:
        cols.append("wall_time_case_s")
    print(t[cols].to_string(index=False))


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        t = write(sm.output.csv, sm.config, sm.input.errors)
        log.write(t.to_string(index=False) + "\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
