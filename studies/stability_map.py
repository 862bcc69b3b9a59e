"""Stability map of the solver: time-step fraction against the bond/particle stiffness contrast and
against the overlap depth of a die compaction; which runs the solver refuses, finishes sanely,
stops with a diagnostic, or finishes with a broken result.

Two panels, each its own small scene (independent of the fidelity profiles):

- contrast: a bonded compact (100 particles, paper physics: Thornton-Ning, Mindlin, constant
  rolling torque, pendular bridges; fill, compact to 0.70 with mass scaling 1e8, unload, remove
  the die and relax with local damping 0.9 for 10,000 steps at fraction 1 (particles at rest
  when bonded: bonds 20x stiffer than the particles fail at a strain of 1e-4), bond with
  R_b = 0.68 min(R_i, R_j) and sigma_b = 15 MPa, unconfined compression to 2.5 % strain at
  0.2 m/s), the bond Young's modulus set to `contrast` x the particles' (9 GPa). The contrast
  decides whether a contact mode or a bond mode sets dt_crit in the compression.
- overlap: the deep-plastic compaction of tests/python/test_hard_cases_cli.py (150 particles) to
  a target packing; the overlap depth reached is read from the last snapshot's contacts.

Every time-step fraction <= 1 runs once (accepted: no override). Every fraction > 1 runs twice:
without time_step.unsafe_override (expected: refused, exit 2, the message naming
time_step.fraction) and with it (the outcome shows where the step really becomes unstable). The
relaxation's step count is scaled by 1/fraction so that every run relaxes for the same simulated
time, and the sample interval likewise.

Outcome of a run:
    refused          exit 2 without override, the message names time_step.fraction
    stopped          exit 3, a diagnostic, no output file and no temporary file left
    stable           exit 0 and every sanity check below passes
    unstable_silent  exit 0 but a sanity check fails (the reason is the `diagnostic` column)
    error            anything else (another exit code, a refusal with override, a refusal of
                     an accepted fraction, a fraction > 1 accepted without override, files left
                     by a failed run, a run past --timeout)

Sanity checks of a finished run (all must hold):
    finite      every time-series value is finite (inertial_number only where pressure_top > 0
                and energy_ratio only where elastic_energy > 0: the solver writes NaN where they
                are undefined); every snapshot position, velocity, omega, force, every contact
                fn, ft, overlap and every bond force and moment is finite
    contained   at every snapshot every particle centre lies between the punch planes
                (bottom_z < z < top_z) and, while the die is in place, inside it
                (sqrt(x^2 + y^2) < D/2); once the die is removed, within the box
                D/2 + d_max + v_esc (t - t_removed), v_esc = 2 p_max / sqrt(rho Y) the speed an
                elastic release of the run's largest punch pressure can give a particle at a free
                surface (an ejected particle is physics, one thrown faster is not)
    overlap     every contact's overlap is below the smaller radius of the pair (the particle's
                radius at a wall): no particle centre inside another particle. overlap/R* is the
                depth reported, not the bound: the prescribed compaction to 0.70 already gives
                overlap/R* > 1 at a fraction of 0.25
    energy      the kinetic energy does not grow without bound: in every stage with at least
                8 samples the largest kinetic energy of its last quarter is at most KE_GROWTH x
                the larger of the largest of its first half and the largest stored (elastic +
                bond) energy of the stage (the failure of a compact turns stored energy into
                kinetic energy; an instability makes energy)
    bonds       (bonded scenes) no bond breaks before the compact is loaded, i.e. before the
                punch stress first reaches LOAD_FLOOR of the compressive strength: the compact is
                relaxed (damped) before bonding and bonds are made at zero force, so a bond that
                breaks before the load arrives was broken by the integration

The script exits non-zero, after writing the CSV, when any accepted run (fraction <= 1, no
override) is stopped or unstable_silent, or any run is an error.

CSV: one row per run: panel, fraction, contrast, target_packing, overlap_depth_max and
overlap_depth_p99 (overlap/R* over the touching particle pairs of the last snapshot),
overlap_rmin_max (overlap / smaller radius), override, exit_code, outcome, stopped_stage,
dt_limit (the mode that limits the critical step of the panel's stage: compress for the
contrast panel, compact for the overlap panel), dt_crit, dt, dt_crit_source (output: the run's
own file; check: `dem check` before the run; ref: the fraction-1 run of the same contrast, for
a compression the run never reached), bonds_created, ke_growth (the energy check's ratio),
spontaneous_breaks (bonds broken before the load),
radius_over_die_max, result, result_quantity, result_rel (result / that of the same cell's
smallest stable fraction), wall_s, output_written, diagnostic (first line).

Snakemake script (rule stability_map: input.solver, output.csv, params.quick, threads), or:
    /usr/bin/python3 studies/stability_map.py --dem build/dem --out stability_map.csv \
        [--jobs N] [--quick] [--workdir DIR] [--timeout S]
"""
import argparse
import copy
import csv
import math
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import h5py
import numpy as np
import yaml

ACCEPTED_FRACTIONS = (0.25, 0.5, 0.75, 0.9, 1.0)
ABOVE_FRACTIONS = (1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 5.0)
CONTRASTS = (2.0e-4, 2.0e-3, 2.0e-2, 0.2, 1.0, 5.0, 20.0)  # bonds.youngs_modulus / particles'
TARGET_PACKINGS = (0.60, 0.65, 0.70, 0.75, 0.80)
# The quick subset: the stiffest contrast and the deepest compaction at the limit, refused above
# it, and far above it with the override.
QUICK = {"fractions": (1.0, 1.5, 5.0), "contrasts": (20.0,), "target_packings": (0.80,)}

KE_GROWTH = 100.0
SPONTANEOUS_BREAKS = 0  # bonds allowed to break before the compact is loaded
LOAD_FLOOR = 0.01
DEPTH_PERCENTILE = 99

PARTICLE_MODULUS = 9.0e9
RELAX_STEPS = 10000  # at fraction 1; scaled by 1/fraction
OUTPUT_EVERY = 50  # at fraction 1; scaled by 1/fraction

PHYSICS = {
    "particles": {"diameter_min": 25.0e-6, "diameter_max": 75.0e-6, "density": 5170.0,
                  "youngs_modulus": PARTICLE_MODULUS, "poisson_ratio": 0.29},
    "contact": {"normal": "thornton_ning", "yield_pressure": 300.0e6,
                "tangential": "mindlin_deresiewicz", "rolling": "constant_torque",
                "rolling_friction": 0.2, "friction_particle": 0.3, "friction_wall": 0.1},
    "capillary": {"model": "pendular"},
}

BONDED = {
    "seed": 5,
    "particles": {"count": 100},
    "die": {"diameter": 0.25e-3},
    "bonds": {"model": "parallel", "radius_reading": "min_radius", "radius_multiplier": 0.68,
              "strength": 15.0e6},
    "stages": [
        {"type": "fill", "packing": 0.45, "gravity_scale": 1000.0, "max_time": 2.0e-5},
        {"type": "compact", "velocity": 1.0e-3, "mass_scaling": 1.0e8, "target_packing": 0.70},
        {"type": "unload", "velocity": 1.0e-3},
        {"type": "relax", "steps": RELAX_STEPS, "local_damping": 0.9},
        {"type": "bond"},
        {"type": "compress", "velocity": 0.2, "final_strain": 0.025},
    ],
}

# tests/python/test_hard_cases_cli.py, without its intermediate snapshots.
DEEP = {
    "seed": 11,
    "particles": {"count": 150},
    "die": {"diameter": 0.3e-3},
    "stages": [
        {"type": "fill", "packing": 0.45, "gravity_scale": 1000.0, "max_time": 2.0e-5},
        {"type": "compact", "velocity": 2.0e-4, "mass_scaling": 1.0e8, "target_packing": 0.75},
    ],
}

PANEL_STAGE = {"contrast": "compress", "overlap": "compact"}
COLUMNS = ["panel", "fraction", "contrast", "target_packing", "overlap_depth_max",
           "overlap_depth_p99", "overlap_rmin_max", "override", "exit_code", "outcome",
           "stopped_stage", "dt_limit", "dt_crit", "dt", "dt_crit_source", "bonds_created",
           "ke_growth", "spontaneous_breaks", "radius_over_die_max", "result", "result_quantity",
           "result_rel", "wall_s", "output_written", "diagnostic"]
BAD_ACCEPTED = ("stopped", "unstable_silent")


def merge(base, over):
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def scene(panel, fraction, override, value):
    """The scene of one run: panel 'contrast' (value: Y_b / Y) or 'overlap' (value: target
    packing)."""
    base = merge(BONDED if panel == "contrast" else DEEP, PHYSICS)
    s = {k: v for k, v in base.items() if k != "stages"}
    s["time_step"] = {"fraction": float(fraction)}
    if override:
        s["time_step"]["unsafe_override"] = True
    s["output"] = {"every": max(1, int(round(OUTPUT_EVERY / fraction)))}
    if panel == "contrast":
        s["bonds"]["youngs_modulus"] = float(value) * PARTICLE_MODULUS
    stages = copy.deepcopy(base["stages"])
    for st in stages:
        if st["type"] == "relax":
            st["steps"] = max(1, int(round(RELAX_STEPS / fraction)))
        if panel == "overlap" and st["type"] == "compact":
            st["target_packing"] = float(value)
    s["stages"] = stages
    return s


def cases(quick=False):
    fractions = QUICK["fractions"] if quick else ACCEPTED_FRACTIONS + ABOVE_FRACTIONS
    cells = [("contrast", c) for c in (QUICK["contrasts"] if quick else CONTRASTS)]
    cells += [("overlap", p) for p in (QUICK["target_packings"] if quick else TARGET_PACKINGS)]
    out = []
    for panel, value in cells:
        for f in fractions:
            for override in ((False,) if f <= 1 else (False, True)):
                out.append({"panel": panel, "value": value, "fraction": f, "override": override})
    return out


def case_name(c):
    v = f"c{c['value']:g}" if c["panel"] == "contrast" else f"p{c['value']:.2f}"
    return f"{c['panel']}/{v}_f{c['fraction']:g}{'_override' if c['override'] else ''}"


# ---- reading the solver's answers -------------------------------------------------------------

_CHECK = re.compile(r"^(\w+)\s+mass_scaling\s+\S+\s+dt\s+(\S+) s = \S+ x dt_crit (\S+) s \((.*)$")
_STOP = re.compile(r"at step (\d+) \(t = (\S+) s, dt = (\S+) s\)")


def parse_check(text):
    """{stage: (dt, dt_crit, mode)} from `dem check` output."""
    out = {}
    for line in text.splitlines():
        m = _CHECK.match(line.strip())
        if m:
            rest = m.group(4)
            mode = rest.split("; Rayleigh")[0] if "; Rayleigh" in rest else rest[:-1]
            out.setdefault(m.group(1), (float(m.group(2)), float(m.group(3)), mode))
    return out


def stopped_stage(diagnostic, check, sc):
    """The stage a stopped run was in, from the step size its diagnostic names (`dem check`
    prints 4 digits): a stage of the same dt (the fill if its time has not passed yet), or the
    compression when no stage before the bonds has that dt (the bonds lowered it)."""
    m = _STOP.search(diagnostic)
    if not m:
        return ""
    t, dt = float(m.group(2)), float(m.group(3))
    names = [st["type"] for st in sc["stages"] if st["type"] != "bond"]
    same = [n for n in names if n in check and math.isclose(check[n][0], dt, rel_tol=1e-3)]
    if not same:
        return "compress" if "compress" in names else "?"
    fill = next(st for st in sc["stages"] if st["type"] == "fill")
    if "fill" in same and t <= fill["max_time"] * (1 + 1e-9):
        return "fill"
    same = [n for n in same if n != "fill"] or same
    return "|".join(same)


def text_attr(v):
    return v.decode() if isinstance(v, (bytes, np.bytes_)) else str(v)


def snapshot_radii(snap):
    return dict(zip(snap["id"][()].tolist(), snap["radius"][()].tolist()))


def pair_radii(contacts, radii):
    """R* and the smaller radius of every contact (at a wall, j < 0: the particle's radius)."""
    i, j = contacts["i"][()], contacts["j"][()]
    wall = j < 0
    ri = np.array([radii[k] for k in i.tolist()], dtype=float)
    rj = np.array([radii[k] if k >= 0 else radii[i[n]] for n, k in enumerate(j.tolist())],
                  dtype=float)
    rstar = np.where(wall, ri, ri * rj / (ri + rj))
    rmin = np.where(wall, ri, np.minimum(ri, rj))
    return rstar, rmin, wall


def _finite_timeseries(g):
    """Names of the time-series columns of one stage with non-finite values where defined."""
    bad = []
    for name, ds in g.items():
        v = np.asarray(ds[()], dtype=float)
        if name == "inertial_number":
            v = v[np.asarray(g["pressure_top"][()]) > 0]
        elif name == "energy_ratio":
            v = v[np.asarray(g["elastic_energy"][()]) > 0]
        if not np.isfinite(v).all():
            bad.append(name)
    return bad


def ke_growth(g):
    """Largest kinetic energy of the last quarter of a stage over the larger of the largest of its
    first half and the largest stored (elastic + bond) energy of the stage; None below 8
    samples."""
    ke = np.asarray(g["kinetic_energy"][()], dtype=float)
    n = ke.size
    if n < 8 or not np.isfinite(ke).all():
        return None
    stored = np.asarray(g["elastic_energy"][()], dtype=float)
    if "bond_energy" in g:
        stored = stored + np.asarray(g["bond_energy"][()], dtype=float)
    ref = max(float(ke[: n // 2].max()), float(np.nanmax(stored)) if stored.size else 0.0)
    return float(ke[n - n // 4:].max()) / ref if ref > 0 else None


def escape_speed(sc, p_max):
    """The particle speed an elastic release of the largest punch pressure can give, doubled at
    a free surface: 2 p_max / (rho c), c = sqrt(Y / rho)."""
    rho = float(sc["particles"]["density"])
    return 2.0 * p_max / math.sqrt(rho * float(sc["particles"]["youngs_modulus"]))


def analyse(path, sc, panel):
    """Sanity checks and measured numbers of a finished run; returns (reasons, numbers)."""
    reasons, num = [], {}
    with h5py.File(path, "r") as f:
        order = text_attr(f.attrs["stages"]).split(",")
        ts = f["timeseries"]
        # finite, energy
        growth = 0.0
        for stage in order:
            for name in _finite_timeseries(ts[stage]):
                reasons.append(f"finite: timeseries/{stage}/{name} has non-finite values")
            g = ke_growth(ts[stage])
            if g is not None:
                growth = max(growth, g)
                if g > KE_GROWTH:
                    reasons.append(f"energy: kinetic energy of stage {stage} reached {g:.3g}x "
                                   f"its early level and the stored energy")
        num["ke_growth"] = growth
        # the die is in place until the first stage that removed it; from then on the box grows
        # at the escape speed
        removed = next((s for s in order if float(ts[s].attrs.get("die_removed", 0)) == 1.0),
                       None)
        t_removed = float(ts[removed]["time"][0]) if removed else math.inf
        p = np.concatenate([np.asarray(ts[s]["pressure_top"][()], dtype=float) for s in order])
        p = p[np.isfinite(p)]
        v_esc = escape_speed(sc, float(p.max()) if p.size else 0.0)
        die_r = 0.5 * float(f.attrs["die_diameter"])
        d_max = float(sc["particles"]["diameter_max"])
        labels = text_attr(f["snapshots"].attrs["order"]).split(",")
        far = 0.0
        for label in labels:
            s = f["snapshots"][label]
            for key in ("position", "velocity", "omega", "force"):
                if key in s and not np.isfinite(s[key][()]).all():
                    reasons.append(f"finite: snapshot {label} {key}")
            x = s["position"][()]
            if not np.isfinite(x).all():
                continue
            rho = np.hypot(x[:, 0], x[:, 1])
            far = max(far, float(rho.max()) / die_r)
            t = float(s.attrs["time"])
            if t < t_removed or (removed is None):
                bound, what = die_r, "the die"
            else:
                bound = die_r + d_max + v_esc * (t - t_removed)
                what = f"the box ({v_esc:.3g} m/s escape speed since the die was removed)"
            if (rho >= bound).any():
                k = int(np.argmax(rho))
                reasons.append(f"contained: snapshot {label}: particle id {int(s['id'][k])} at "
                               f"{rho[k] / die_r:.3g} die radii from the axis, outside {what}")
            bz, tz = float(s.attrs["bottom_z"]), float(s.attrs["top_z"])
            if (x[:, 2] <= bz).any() or (x[:, 2] >= tz).any():
                reasons.append(f"contained: snapshot {label}: a particle centre outside the "
                               f"punches [{bz:.4g}, {tz:.4g}] m")
            if label in f["contacts"]:
                c = f["contacts"][label]
                for key in ("fn", "ft", "overlap"):
                    if not np.isfinite(c[key][()]).all():
                        reasons.append(f"finite: contacts {label} {key}")
                ov = c["overlap"][()]
                if ov.size:
                    _, rmin, _ = pair_radii(c, snapshot_radii(s))
                    worst = float(np.nanmax(ov / rmin))
                    if worst >= 1.0:
                        reasons.append(f"overlap: contacts {label}: overlap {worst:.3g} of the "
                                       f"smaller radius")
        num["radius_over_die_max"] = far
        if "bonds" in f:
            for label in f["bonds"]:
                if label == "breaks" or not isinstance(f["bonds"][label], h5py.Group):
                    continue
                b = f["bonds"][label]
                for key in ("fn", "fs", "mt", "mb"):
                    if key in b and not np.isfinite(b[key][()]).all():
                        reasons.append(f"finite: bonds {label} {key}")
        # depth at the last snapshot
        last = labels[-1]
        c, s = f["contacts"][last], f["snapshots"][last]
        ov = c["overlap"][()]
        rstar, rmin, wall = pair_radii(c, snapshot_radii(s))
        touch = (ov > 0) & ~wall
        if touch.any():
            d = ov[touch] / rstar[touch]
            num["overlap_depth_max"] = float(d.max())
            num["overlap_depth_p99"] = float(np.percentile(d, DEPTH_PERCENTILE))
            num["overlap_rmin_max"] = float((ov[touch] / rmin[touch]).max())
        # the panel's stage: its critical step and a result
        g = ts[PANEL_STAGE[panel]]
        num["dt"] = float(g.attrs["dt"])
        num["dt_crit"] = float(g.attrs["dt_crit"])
        num["dt_limit"] = text_attr(g.attrs["dt_limit"])
        num["dt_crit_source"] = "output"
        if panel == "overlap":
            num["result"] = float(g["pressure_top"][-1]) / 1e6
            num["result_quantity"] = "pressure at the target packing [MPa]"
        else:
            num["result"] = float(g.attrs["strength"]) / 1e6
            num["result_quantity"] = "compressive strength [MPa]"
        # bonds that break before the punch has loaded the compact
        if "bonds" in f and "created" in f["bonds"].attrs and "compress" in ts:
            created = int(f["bonds"].attrs["created"])
            num["bonds_created"] = created
            gc = ts["compress"]
            t, stress = gc["time"][()], gc["stress"][()]
            loaded = stress >= LOAD_FLOOR * float(gc.attrs["strength"])
            t_loaded = float(t[np.argmax(loaded)]) if loaded.any() else math.inf
            early = int((f["bonds/breaks/time"][()] < t_loaded).sum())
            num["spontaneous_breaks"] = early
            if early > SPONTANEOUS_BREAKS:
                reasons.append(f"bonds: {early} of {created} bonds broke before the punch stress "
                               f"reached {LOAD_FLOOR:g} of the strength")
    return reasons, num


def first_line(text, prefer=None):
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if prefer:
        for ln in lines:
            if prefer in ln:
                return ln.lstrip("- ")
    return lines[0] if lines else ""


def run_one(dem, root, c, timeout):
    d = Path(root) / case_name(c)
    d.mkdir(parents=True, exist_ok=True)
    sc = scene(c["panel"], c["fraction"], c["override"], c["value"])
    path = d / "scene.yaml"
    path.write_text(yaml.safe_dump(sc, sort_keys=False))
    # the step sizes the solver plans for every stage (with the override, so that a scene it
    # refuses is checked too)
    check_scene = d / "check.yaml"
    check_scene.write_text(yaml.safe_dump(scene(c["panel"], c["fraction"], True, c["value"]),
                                          sort_keys=False))
    chk = subprocess.run([str(dem), "check", str(check_scene)], capture_output=True, text=True,
                         timeout=60)
    check_scene.unlink()
    check = parse_check(chk.stdout)
    out = d / "out.h5"
    row = {"panel": c["panel"], "fraction": c["fraction"], "override": c["override"],
           "contrast": c["value"] if c["panel"] == "contrast" else "",
           "target_packing": c["value"] if c["panel"] == "overlap" else ""}
    t0 = time.monotonic()
    try:
        proc = subprocess.run([str(dem), "run", str(path), "-o", str(out), "--threads", "1",
                               "--quiet"], capture_output=True, text=True, timeout=timeout)
        rc, stdout, stderr = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired:
        rc, stdout, stderr = None, "", f"timeout: still running after {timeout} s"
    row["wall_s"] = time.monotonic() - t0
    row["exit_code"] = "" if rc is None else rc
    row["output_written"] = out.is_file()
    left = sorted(p.name for p in d.iterdir() if p.name != "scene.yaml")
    stage = PANEL_STAGE[c["panel"]]
    if stage in check:
        row["dt"], row["dt_crit"], row["dt_limit"] = check[stage]
        row["dt_crit_source"] = "check"
    accepted = c["fraction"] <= 1
    if rc is None:
        row["outcome"], row["diagnostic"] = "error", stderr
    elif rc == 2:
        row["diagnostic"] = first_line(stderr, "time_step.fraction")
        ok = (not accepted and not c["override"] and "time_step.fraction" in stderr
              and "dt_crit" in stderr and not left)
        row["outcome"] = "refused" if ok else "error"
    elif rc == 3:
        row["diagnostic"] = first_line(stderr, "instability")
        row["stopped_stage"] = stopped_stage(stderr, check, sc)
        row["outcome"] = "stopped" if not left else "error"
        if left:
            row["diagnostic"] = f"exit 3 left files {left}: " + row["diagnostic"]
        if not accepted and not c["override"]:
            row["outcome"] = "error"
            row["diagnostic"] = ("a fraction above 1 ran without unsafe_override: "
                                 + row["diagnostic"])
    elif rc == 0:
        if not accepted and not c["override"]:
            row["outcome"] = "error"
            row["diagnostic"] = "a fraction above 1 ran without unsafe_override"
        elif not row["output_written"]:
            row["outcome"], row["diagnostic"] = "error", "exit 0 but no output file"
        else:
            try:
                reasons, num = analyse(out, sc, c["panel"])
            except (KeyError, OSError, ValueError) as e:
                reasons, num = [f"unreadable output: {type(e).__name__}: {e}"], {}
            row.update(num)
            row["outcome"] = "unstable_silent" if reasons else "stable"
            row["diagnostic"] = reasons[0] if reasons else ""
            row["reasons"] = reasons
    else:
        row["outcome"] = "error"
        row["diagnostic"] = f"exit {rc}: " + first_line(stderr + stdout)
    row["scene_text"] = path.read_text()
    return row


def fill_references(rows):
    """result_rel against the same cell's smallest stable fraction; for the contrast panel, the
    compression's dt_crit of runs that never reached it from the fraction-1 run of the contrast."""
    cells = {}
    for r in rows:
        cells.setdefault((r["panel"], r["contrast"], r["target_packing"]), []).append(r)
    for (panel, _, _), rs in cells.items():
        stable = sorted((r for r in rs if r["outcome"] == "stable" and r.get("result") != ""),
                        key=lambda r: r["fraction"])
        ref = stable[0]["result"] if stable else None
        for r in rs:
            if ref and r.get("result", "") != "":
                r["result_rel"] = r["result"] / ref
        if panel == "contrast":
            at1 = next((r for r in rs if r["fraction"] == 1.0 and r.get("dt_crit_source")
                        == "output"), None)
            for r in rs:
                if at1 and r.get("dt_crit_source") != "output":
                    r["dt_crit"], r["dt_limit"] = at1["dt_crit"], at1["dt_limit"]
                    r["dt"] = r["fraction"] * at1["dt_crit"]
                    r["dt_crit_source"] = "ref"


def boundaries(rows):
    """Per cell: the largest override fraction that finished stable below the first that did
    not, and the lowest override fraction that stopped; the step's limit at fraction 1."""
    out = []
    cells = {}
    for r in rows:
        cells.setdefault((r["panel"], r["contrast"], r["target_packing"]), []).append(r)
    for (panel, contrast, packing), rs in sorted(cells.items(), key=lambda kv: (
            kv[0][0], float(kv[0][1] or 0), float(kv[0][2] or 0))):
        ran = sorted((r for r in rs if r["override"] or r["fraction"] <= 1),
                     key=lambda r: r["fraction"])
        first_bad = next((r for r in ran if r["outcome"] != "stable"), None)
        first_stop = next((r for r in ran if r["outcome"] == "stopped"), None)
        last_ok = max((r["fraction"] for r in ran if r["outcome"] == "stable"
                       and (first_bad is None or r["fraction"] < first_bad["fraction"])),
                      default=None)
        depth = next((r.get("overlap_depth_max") for r in ran if r["outcome"] == "stable"), "")
        out.append({"panel": panel, "contrast": contrast, "target_packing": packing,
                    "depth": depth, "last_stable": last_ok,
                    "first_not_stable": first_bad["fraction"] if first_bad else None,
                    "first_not_stable_outcome": first_bad["outcome"] if first_bad else "",
                    "first_stopped": first_stop["fraction"] if first_stop else None,
                    "first_stopped_stage": first_stop.get("stopped_stage", "") if first_stop
                    else "",
                    "limit": next((r["dt_limit"] for r in sorted(ran, key=lambda r: (
                        r["fraction"] != 1.0, r["fraction"])) if r.get("dt_limit")), "")})
    return out


def fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return "" if v is None else str(v)


def write_csv(rows, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    order = {p: k for k, p in enumerate(("contrast", "overlap"))}
    rows = sorted(rows, key=lambda r: (order[r["panel"]], float(r["contrast"] or 0),
                                       float(r["target_packing"] or 0), r["fraction"],
                                       r["override"]))
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([fmt(r.get(k, "")) for k in COLUMNS])
    return path


def report(rows, bounds, elapsed, out):
    lines = [f"{len(rows)} runs in {elapsed:.1f} s wall "
             f"(solver time {sum(r['wall_s'] for r in rows):.1f} s)"]
    counts = {}
    for r in rows:
        key = (r["fraction"] <= 1 and not r["override"], r["outcome"])
        counts[key] = counts.get(key, 0) + 1
    for (acc, outcome), n in sorted(counts.items()):
        lines.append(f"  {'accepted' if acc else 'above 1 '} {outcome:16s} {n}")
    lines.append("boundary (override runs): last stable fraction, first not stable, first stop:")
    for b in bounds:
        cell = (f"contrast {float(b['contrast']):g}" if b["panel"] == "contrast"
                else f"packing {float(b['target_packing']):.2f} (depth max "
                     f"{b['depth'] if b['depth'] == '' else format(b['depth'], '.3g')})")
        lines.append(f"  {cell:34s} {fmt(b['last_stable']):>5s} "
                     f"{fmt(b['first_not_stable']):>5s} ({b['first_not_stable_outcome'] or '-'}) "
                     f"{fmt(b['first_stopped']):>5s} [{b['first_stopped_stage'] or '-'}]  "
                     f"{b['limit']}")
    lines.append(f"wrote {out}")
    return "\n".join(lines)


def failures(rows):
    bad = []
    for r in rows:
        accepted = r["fraction"] <= 1 and not r["override"]
        if r["outcome"] == "error" or (accepted and r["outcome"] in BAD_ACCEPTED):
            bad.append(r)
    return bad


def failure_text(bad):
    parts = [f"{len(bad)} run(s) broke the invariant (no accepted run stopped or unstable_silent,"
             f" no run an error):"]
    for r in bad:
        parts.append(f"- {r['panel']} contrast={r['contrast']} target_packing="
                     f"{r['target_packing']} fraction={r['fraction']} override={r['override']}: "
                     f"{r['outcome']} (exit {r['exit_code']}): {r['diagnostic']}")
        for reason in r.get("reasons", [])[1:]:
            parts.append(f"    {reason}")
        parts.append("  scene:\n" + "\n".join("    " + ln for ln in r["scene_text"].splitlines()))
    return "\n".join(parts)


def stability_map(dem, out_csv, jobs=1, quick=False, workdir=None, timeout=600, log=print):
    """Runs the map; writes the CSV; returns (rows, boundaries). Raises SystemExit (non-zero)
    after writing the CSV if the invariant is broken."""
    dem = Path(dem).resolve()
    if not dem.is_file():
        raise SystemExit(f"stability_map: solver {dem} not found")
    todo = cases(quick)
    tmp = None
    if workdir is None:
        tmp = tempfile.mkdtemp(prefix="stability_map_")
        root = Path(tmp)
    else:
        root = Path(workdir)
        root.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    try:
        with ThreadPoolExecutor(max_workers=max(1, int(jobs))) as pool:
            rows = list(pool.map(lambda c: run_one(dem, root, c, timeout), todo))
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    elapsed = time.monotonic() - t0
    fill_references(rows)
    path = write_csv(rows, out_csv)
    bounds = boundaries(rows)
    log(report(rows, bounds, elapsed, path))
    bad = failures(rows)
    if bad:
        text = failure_text(bad)
        log(text)
        raise SystemExit(f"stability_map: FAILED: {text}")
    return rows, bounds


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dem", default="build/dem", help="the solver (default build/dem)")
    p.add_argument("--out", required=True, help="CSV to write")
    p.add_argument("--jobs", type=int, default=1, help="solver runs side by side (default 1)")
    p.add_argument("--quick", action="store_true", help="the small subset (tests)")
    p.add_argument("--workdir", help="keep every run's directory here (default: a temporary one)")
    p.add_argument("--timeout", type=float, default=600, help="seconds per run (default 600)")
    a = p.parse_args(argv)
    stability_map(a.dem, a.out, a.jobs, a.quick, a.workdir, a.timeout)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        def write(text):
            log.write(text + "\n")
            log.flush()
        stability_map(sm.input.solver, sm.output.csv, jobs=sm.threads,
                      quick=bool(getattr(sm.params, "quick", False)), log=write)


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
