"""Reading the bonded part of a run file: unconfined compression curve, strength, bond breaks and
particle snapshots, for Figs. 6-9.

Axial stress, as the study defines it (STUDY.md, stage 4): punch force / the compact's initial
cross-section, i.e. the section of the free compact at the start of the unconfined compression,
pi r_c^2 (compact_radius()). r_c is measured from the particles: the die's radius D/2 times the
compact's radial spring-back, the ratio of the 90th percentile of the particle centres' distance
from the die axis at the start of the compression (snapshot `bond_end`) to the same percentile at
the end of the die compaction (snapshot `compact_end`, in the die). A percentile, not the largest
distance: one particle that rolled off the released compact would otherwise set the section (on
the smoke compacts the largest reach was 185-265 um against the die's 175 um, from single
particles). The solver itself records stress over the die area pi D^2/4 (attribute
`stress_definition`, the time-series column `stress`, the attributes `strength`,
`cross_section`); the stress here is the solver's times (D/2 / r_c)^2 (area_ratio()), a constant
of the run: the peak is at the same strain. Axial strain = punch displacement / compact height at the start of the compression
(the solver's `strain_definition`). Strength = peak of that stress, which the solver tracks at
every step (stage attributes `strength`, `strain_at_peak`); the stored curve is sampled every
`output.every` steps, so its maximum can be a little lower.
"""
import re

import h5py
import numpy as np
import pandas as pd

from runs import _text

COMPRESS = "compress"  # stage (group) name of the unconfined compression
MODES = {1: "tension", 2: "shear"}  # /bonds/breaks/mode
BREAK_COLUMNS = ("time", "step", "strain", "i", "j", "mode", "angle_deg", "sigma", "tau", "top_z")
_STRAIN_LABEL = re.compile(r"^(?P<stage>.+)_strain_(?P<strain>[0-9.]+)$")


def bond_attrs(path):
    """Attributes of /bonds (created, strength, radius_reading, ...), or {} for an unbonded run."""
    with h5py.File(path, "r") as f:
        if "bonds" not in f:
            return {}
        return {k: _text(v) for k, v in f["bonds"].attrs.items()}


def bonds_created(path):
    """Number of bonds made in the bond stage (0 for an unbonded run)."""
    return int(float(bond_attrs(path).get("created", 0)))


def breaks(path):
    """Every bond break of the run, one row each, in the order they happened: columns
    BREAK_COLUMNS (mode 1 tension, 2 shear; angle_deg = angle between bond axis and vertical,
    0-90) plus `mode_name`. An empty table with the same columns when no bond broke."""
    with h5py.File(path, "r") as f:
        g = f.get("bonds/breaks")
        data = {k: g[k][()] if g is not None and k in g else np.empty(0) for k in BREAK_COLUMNS}
    table = pd.DataFrame(data)
    table["mode"] = table["mode"].astype(int)
    table["mode_name"] = table["mode"].map(MODES).astype(object)
    return table


def count_breaks(table, strain):
    """(tension, shear) numbers of breaks with strain <= `strain` in a breaks() table."""
    upto = table[table["strain"] <= strain]
    return int((upto["mode"] == 1).sum()), int((upto["mode"] == 2).sum())


STRESS_DEFINITION = ("punch force / the compact's cross-section at the start of the unconfined "
                     "compression, pi r_c^2, r_c = D/2 x the compact's radial spring-back (90th "
                     "percentile of the particle centres' distance from the axis, at the start "
                     "of the compression over the end of the die compaction)")
SPRING_BACK_QUANTILE = 0.9


def _radial_quantile(f, snapshot, path):
    g = f.get(f"snapshots/{snapshot}")
    if g is None or "position" not in g:
        raise ValueError(f"{path}: no snapshot {snapshot!r}: the compact's cross-section is unknown")
    x = g["position"][()]
    return float(np.quantile(np.hypot(x[:, 0], x[:, 1]), SPRING_BACK_QUANTILE))


def compact_radius(run):
    """(r_c [m], spring-back ratio): the compact's radius at the start of the compression, D/2
    times the ratio of the 90th percentile of the centres' axial distance at `bond_end` to that
    at `compact_end`. Raises ValueError naming the file when a snapshot or the die is missing."""
    d = float((run.scene.get("die") or {}).get("diameter", np.nan))
    if not (np.isfinite(d) and d > 0):
        raise ValueError(f"{run.path}: the scene has no die diameter")
    with h5py.File(run.path, "r") as f:
        start = _radial_quantile(f, "bond_end", run.path)
        in_die = _radial_quantile(f, "compact_end", run.path)
    ratio = start / in_die
    return 0.5 * d * ratio, ratio


def area_ratio(run):
    """Die area / the compact's measured cross-section at the start of the compression,
    (D/2 / r_c)^2 (compact_radius()): the factor from the solver's die-area stress to the
    study's compact-area stress. Raises ValueError naming the file when the run has no compress
    stage or lacks the snapshots."""
    if not run.stage_attrs(COMPRESS):
        raise ValueError(f"{run.path}: no {COMPRESS} stage (stages: {run.stages})")
    _r, ratio = compact_radius(run)
    if not (np.isfinite(ratio) and ratio > 0):
        raise ValueError(f"{run.path}: spring-back ratio {ratio!r} is not positive")
    return 1.0 / (ratio * ratio)


def compression_curve(run, die_area=False):
    """(strain, stress [Pa]) arrays of the unconfined compression as stored, the stress over the
    compact's cross-section (die_area=True: over pi D^2/4, the solver's column); empty arrays if
    the run has no compress stage."""
    ts = run.timeseries.get(COMPRESS)
    if ts is None or ts.empty or "strain" not in ts or "stress" not in ts:
        return np.empty(0), np.empty(0)
    factor = 1.0 if die_area else area_ratio(run)
    return ts["strain"].to_numpy(dtype=float), factor * ts["stress"].to_numpy(dtype=float)


def strength(run, die_area=False):
    """(strength [Pa], strain at the peak) from the compress stage attributes, the stress over the
    compact's cross-section (die_area=True: over pi D^2/4, the solver's attribute); the maximum
    of the stored curve if the attributes are missing; (nan, nan) without a compress stage."""
    attrs = run.stage_attrs(COMPRESS)
    if "strength" in attrs and "strain_at_peak" in attrs:
        factor = 1.0 if die_area else area_ratio(run)
        return factor * float(attrs["strength"]), float(attrs["strain_at_peak"])
    strain, stress = compression_curve(run, die_area)
    if stress.size == 0:
        return np.nan, np.nan
    k = int(np.argmax(stress))
    return float(stress[k]), float(strain[k])


def consolidation_pressure(run):
    """Upper-punch pressure [Pa] at the end of the die compaction (last row of the compact
    stage), or nan."""
    ts = run.timeseries.get("compact")
    if ts is None or ts.empty:
        return np.nan
    return float(ts["pressure_top"].iloc[-1])


def strain_snapshots(run, stage=COMPRESS):
    """[(label, strain)] of the snapshots taken at prescribed strains of `stage` (labels
    `{stage}_strain_{:.4f}`), by increasing strain; the strain is the one the snapshot was taken
    at (attribute `strain`, the first step past the prescribed value), else the label's."""
    found = []
    for label, attrs in run.snapshot_attrs.items():
        m = _STRAIN_LABEL.match(label)
        if m is None or m.group("stage") != stage:
            continue
        strain = float(attrs.get("strain", np.nan))
        if not np.isfinite(strain):
            strain = float(m.group("strain"))
        found.append((label, strain))
    return sorted(found, key=lambda item: item[1])


def stage_letters(snapshots, stages):
    """{label: letter} of the strain snapshots (strain_snapshots()' (label, strain) pairs) taken
    at a prescribed strain (the label's) that is one of `stages` ({letter: strain}, e.g. the
    published stages A-D of Figs. 7-8)."""
    out = {}
    for label, _ in snapshots:
        m = _STRAIN_LABEL.match(label)
        if m is None:
            continue
        prescribed = float(m.group("strain"))
        for letter, strain in stages.items():
            if abs(prescribed - strain) <= 0.5e-4:  # the label holds 4 decimals
                out[label] = letter
    return out


def read_snapshot(path, label):
    """Arrays of one snapshot: id, position (N, 3) [m], radius [m], velocity (N, 3) [m/s], omega,
    force, broken_bonds (per particle; zeros if not stored) and attrs; None if absent."""
    with h5py.File(path, "r") as f:
        g = f.get(f"snapshots/{label}")
        if g is None:
            return None
        snap = {k: g[k][()] for k in g.keys()}
        snap["attrs"] = {k: _text(v) for k, v in g.attrs.items()}
    if "broken_bonds" not in snap:
        snap["broken_bonds"] = np.zeros(len(snap["id"]), dtype=int)
    return snap


def horizontal_speed(velocity):
    """sqrt(vx^2 + vy^2) of (N, 3) velocities."""
    v = np.asarray(velocity, dtype=float)
    return np.hypot(v[:, 0], v[:, 1])
