"""Reading the bonded part of a run file: unconfined compression curve, strength, bond breaks and
particle snapshots, for Figs. 6-9.

Definitions are the solver's (compress stage attributes `stress_definition` and
`strain_definition`): axial stress = punch force / (pi D^2/4), D the die diameter; axial strain =
punch displacement / compact height at the start of the compression. Strength = peak of that
stress, which the solver tracks at every step (stage attributes `strength`, `strain_at_peak`);
the stored curve is sampled every `output.every` steps, so its maximum can be a little lower.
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


def compression_curve(run):
    """(strain, stress [Pa]) arrays of the unconfined compression as stored; empty arrays if the
    run has no compress stage."""
    ts = run.timeseries.get(COMPRESS)
    if ts is None or ts.empty or "strain" not in ts or "stress" not in ts:
        return np.empty(0), np.empty(0)
    return ts["strain"].to_numpy(dtype=float), ts["stress"].to_numpy(dtype=float)


def strength(run):
    """(strength [Pa], strain at the peak) from the compress stage attributes; the maximum of the
    stored curve if the attributes are missing; (nan, nan) without a compress stage."""
    attrs = run.stage_attrs(COMPRESS)
    if "strength" in attrs and "strain_at_peak" in attrs:
        return float(attrs["strength"]), float(attrs["strain_at_peak"])
    strain, stress = compression_curve(run)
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
