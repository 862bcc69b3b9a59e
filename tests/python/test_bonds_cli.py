"""Bonded runs through the command-line solver: determinism, bondless scenes untouched, the break
log and the stress-strain record, elastic small compression, and the scene checks of bonds."""
import math
import re

import h5py
import numpy as np
import pytest

from conftest import TINY_BONDED_SCENE
from test_solver_cli import (FAST_SCENE, assert_same_run, attr_text, contents, dem_run, leftovers, run_dem,
                             write_scene)

# FAST_SCENE (60 particles) with plastic contacts, bonds of radius 0.68 min(R_i, R_j), and a weak
# bond strength, so that bonds break in both modes within 10 % strain.
BOND_PREFIX = FAST_SCENE.replace(
    "die:\n",
    "contact:\n  normal: thornton_ning\n  yield_pressure: 300.0e6\n"
    "bonds:\n  model: parallel\n  radius_reading: min_radius\n  strength: 2.0e5\ndie:\n",
)
BONDED = BOND_PREFIX + """\
  - type: relax
    steps: 2000
    local_damping: 0.7
  - type: bond
  - type: compress
    velocity: 0.2
    final_strain: 0.1
    snapshot_strains: [0.02, 0.05]
"""
# The same scene without bonds: its first three stages must not change by a bit.
BONDLESS = FAST_SCENE.replace(
    "die:\n", "contact:\n  normal: thornton_ning\n  yield_pressure: 300.0e6\ndie:\n"
)


@pytest.fixture(scope="module")
def bonded(dem, tmp_path_factory):
    base = tmp_path_factory.mktemp("bonded")
    out = {}
    for key, text, threads in [("t1", BONDED, 1), ("t2", BONDED, 2), ("bondless", BONDLESS, 1)]:
        scene = write_scene(base, text, "bonded.yaml" if text is BONDED else f"{key}.yaml")
        path = base / f"{key}.h5"
        proc = run_dem(dem, "run", scene, "-o", path, "--quiet", "--threads", threads, timeout=300)
        assert proc.returncode == 0, f"{key}: {proc.stdout}\n{proc.stderr}"
        out[key] = path
    return out


def test_bonded_run_one_and_two_threads_bit_identical(bonded):
    one, two = contents(bonded["t1"]), contents(bonded["t2"])
    top1, data1, _ = one
    assert "bonds" in top1
    for name in ["bonds/breaks/strain", "bonds/breaks/mode", "bonds/compress_strain_0.0200/fn",
                 "timeseries/compress/stress", "snapshots/compress_strain_0.0500/broken_bonds"]:
        assert name in data1, name
    with h5py.File(bonded["t1"]) as f:
        modes = f["bonds/breaks/mode"][()]
    assert (modes == 1).sum() > 0 and (modes == 2).sum() > 0, "both failure modes exercised"
    assert_same_run(one, two, "--threads 1 against 2")


def test_bonds_leave_the_stages_before_bonding_bit_identical(bonded):
    """The bonded scene runs its fill, compaction and unloading exactly as the bondless one."""
    _, with_bonds, _ = contents(bonded["t1"])
    top, without, _ = contents(bonded["bondless"])
    assert "bonds" not in top
    compared = 0
    for name, value in without.items():
        assert name in with_bonds, name
        assert with_bonds[name] == value, f"{name} changed when the scene has bonds"
        compared += 1
    assert compared > 50
    with h5py.File(bonded["bondless"]) as f:
        assert "n_bonds" not in f["timeseries/compact"]  # no bond columns without bonds
        assert "bonds" not in f.attrs


def test_break_log_is_consistent(bonded):
    with h5py.File(bonded["t1"]) as f:
        br = {k: f["bonds/breaks"][k][()] for k in f["bonds/breaks"]}
        ts = {k: f["timeseries/compress"][k][()] for k in f["timeseries/compress"]}
        attrs = dict(f["timeseries/compress"].attrs)
        created = f["bonds"].attrs["created"]
        strength = f["bonds"].attrs["strength"]
        ids = set(f["snapshots/compress_end/id"][()].tolist())
        broken_per_particle = f["snapshots/compress_end/broken_bonds"][()]
        intact_end = f["bonds/compress_end/i"].size
    n = br["mode"].size
    assert n == ts["n_broken_tension"][-1] + ts["n_broken_shear"][-1]
    assert n + intact_end == created == ts["n_bonds"][-1] + n
    assert broken_per_particle.sum() == 2 * n
    assert set(br["mode"].tolist()) <= {1, 2}
    assert np.all((br["angle_deg"] >= 0) & (br["angle_deg"] <= 90))
    assert np.all(np.diff(br["step"]) >= 0)
    assert np.all((br["strain"] >= 0) & (br["strain"] <= attrs["final_strain"] + 1e-9))
    # the mode is the criterion that the break met (the larger one if both)
    tension = br["mode"] == 1
    assert np.all(br["sigma"][tension] >= strength)
    assert np.all(br["sigma"][tension] >= br["tau"][tension])
    assert np.all(br["tau"][~tension] >= strength)
    assert np.all(br["tau"][~tension] > br["sigma"][~tension])
    pairs = list(zip(br["i"].tolist(), br["j"].tolist()))
    assert len(set(pairs)) == n, "a bond broke twice"
    assert {i for p in pairs for i in p} <= ids
    # broken bonds never return
    assert np.all(np.diff(ts["n_bonds"]) <= 0)
    assert np.all(np.diff(ts["n_broken_tension"]) >= 0) and np.all(np.diff(ts["n_broken_shear"]) >= 0)


def test_stress_strain_definitions(bonded):
    with h5py.File(bonded["t1"]) as f:
        g = f["timeseries/compress"]
        ts = {k: g[k][()] for k in g}
        a = dict(g.attrs)
        d = f.attrs["die_diameter"]
    area = math.pi * d * d / 4
    assert a["cross_section"] == pytest.approx(area, rel=1e-12)
    np.testing.assert_allclose(ts["stress"], ts["force_top"] / area, rtol=1e-12)
    h0 = a["initial_height"]
    np.testing.assert_allclose(ts["strain"], (h0 - (ts["top_z"] - ts["bottom_z"])) / h0,
                               rtol=1e-9, atol=1e-15)
    assert ts["strain"][0] == 0 and ts["strain"][-1] >= a["final_strain"]
    # the peak is tracked at every step: at least the sampled maximum, at a sampled-range strain
    assert a["strength"] >= ts["stress"].max() > 0
    assert 0 < a["strain_at_peak"] <= ts["strain"][-1]
    assert a["strain_rate"] == pytest.approx(0.2 / h0, rel=1e-12)
    assert a["mass_scaling"] == 1.0
    # the bond modes enter the time step
    assert 0 < a["dt"] <= 0.2 * a["dt_crit"] * (1 + 1e-12) and a["dt_crit"] <= a["dt_bond"]


def test_stiff_bonds_set_the_time_step(dem, tmp_path):
    text = BONDED.replace("  strength: 2.0e5\n", "  strength: 2.0e5\n  youngs_modulus: 5.0e11\n")
    proc, _, out = dem_run(dem, tmp_path, text)
    assert proc.returncode == 0, proc.stderr
    with h5py.File(out) as f:
        a = dict(f["timeseries/compress"].attrs)
        relax = dict(f["timeseries/relax"].attrs)
    limit = a["dt_limit"].decode() if isinstance(a["dt_limit"], bytes) else a["dt_limit"]
    assert "bond" in limit, limit
    assert a["dt_crit"] == a["dt_bond"] < relax["dt_crit"]


def test_small_compression_of_a_bonded_compact_is_elastic(dem, tmp_path):
    """Loaded to 1.2 % strain and unloaded at 0.02 m/s, the tiny bonded compact returns along its
    loading line: no bond breaks; the unloading stress at the loading strains differs by 3.5 % of
    the peak on average (measured; 10 % allowed: the curves are sampled from a dynamic run of
    180 particles), and 92 % of the loading work comes back (>= 80 %; friction and rolling
    resistance dissipate a little, and more than 100 % would be energy created). At 0.05 m/s the
    same compact, still seating under the punch, gave 8 % and 78 %: the test needs the slower
    punch."""
    text = TINY_BONDED_SCENE[: TINY_BONDED_SCENE.index("  - type: compress")] + """\
  - type: compress
    velocity: 0.02
    final_strain: 0.012
  - type: unload
    name: release
    velocity: 0.02
"""
    proc, _, out = dem_run(dem, tmp_path, text)
    assert proc.returncode == 0, proc.stderr
    with h5py.File(out) as f:
        load = f["timeseries/compress"]
        unload = f["timeseries/release"]
        el, sl = load["strain"][()], load["stress"][()]
        eu, su = unload["strain"][()], unload["stress"][()]
        breaks = f["bonds/breaks/mode"].size
    assert breaks == 0
    smax = sl.max()
    assert smax > 1e4  # the compact carried load (Pa)
    order = np.argsort(eu)
    back = np.interp(el, eu[order], su[order])
    covered = el >= eu.min()
    assert covered.sum() > 50
    mean_dev = np.mean(np.abs(back[covered] - sl[covered])) / smax
    assert mean_dev < 0.10, mean_dev
    work_in = np.trapz(sl, el)
    work_out = -np.trapz(su, eu)
    assert 0.8 < work_out / work_in < 1.02, (work_in, work_out)


INVALID = [
    ("bonds:\n  model: parallel\n", "bonds:\n  model: glue\n",
     ["bonds.model", "off, parallel"]),
    ("  radius_reading: min_radius\n", "  radius_reading: minimum\n",
     ["bonds.radius_reading", "contact, min_radius"]),
    ("  strength: 2.0e5\n", "  strength: -1\n", ["bonds.strength", "'-1'"]),
    ("  strength: 2.0e5\n", "  strength: 2.0e5\n  gap_tolerance: 1.0e-4\n",
     ["bonds.gap_tolerance", "below the neighbour skin"]),
    ("  strength: 2.0e5\n", "  strength: 2.0e5\n  strenght: 1\n",
     ["unknown key 'bonds.strenght'", "did you mean 'strength'"]),
    ("  - type: bond\n", "", ["no stage of type 'bond'"]),
    ("  - type: bond\n", "  - type: bond\n  - type: bond\n    name: again\n",
     ["bonds are made once"]),
    ("    snapshot_strains: [0.02, 0.05]\n", "    snapshot_strains: [0.02, 0.15]\n",
     ["snapshot_strains", "not below final_strain"]),
    ("    final_strain: 0.1\n", "    final_strain: 0.95\n", ["final_strain", "'0.95'"]),
    ("    velocity: 0.2\n    final_strain", "    final_strain",
     ["missing required key 'stages[5].velocity'"]),
    ("  steps: 2000\n    local_damping: 0.7\n", "  steps: 2000\n    local_damping: 1.5\n",
     ["local_damping", "'1.5'"]),
]


@pytest.mark.parametrize("old,new,expect", INVALID, ids=[e[2][0] for e in INVALID])
def test_invalid_bond_scene_exits_2_and_writes_nothing(dem, tmp_path, old, new, expect):
    assert old in BONDED, old
    proc, scene, out = dem_run(dem, tmp_path, BONDED.replace(old, new, 1))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    for part in expect:
        assert part in proc.stderr, (part, proc.stderr)
    assert not out.exists()
    assert leftovers(tmp_path) == ["scene.yaml"] or leftovers(tmp_path) == []


def test_bond_keys_refused_when_bonds_are_off(dem, tmp_path):
    text = BONDLESS.replace("die:\n", "bonds:\n  model: off\n  strength: 1.0e6\ndie:\n")
    proc, _, out = dem_run(dem, tmp_path, text)
    assert proc.returncode == 2
    assert re.search(r"bonds\.'?strength'? is given but bonds\.model = off", proc.stderr), proc.stderr
    assert not out.exists()


def test_bond_stage_needs_bonds(dem, tmp_path):
    text = BONDLESS + "  - type: relax\n    steps: 10\n  - type: bond\n"
    proc, _, _ = dem_run(dem, tmp_path, text)
    assert proc.returncode == 2
    assert "a bond stage needs bonds.model = parallel" in proc.stderr



def test_post_peak_stop_keeps_the_peak_readings_bit_identical(dem, tiny_bonded_run, tmp_path):
    """post_peak_fraction ends the compression once bonds have broken and the stress has fallen
    below that fraction of its peak: the run is the full run's first steps, so the strength, its
    strain and the breaks up to the peak are the same bits, for fewer steps. The tiny compact
    (180 particles) peaks at strain ~0.056 of 0.1 and falls below 0.8 of its peak by ~0.075."""
    text = TINY_BONDED_SCENE.replace("    final_strain: 0.1\n",
                                     "    final_strain: 0.1\n    post_peak_fraction: 0.8\n")
    assert text != TINY_BONDED_SCENE
    scene = write_scene(tmp_path, text)
    path = tmp_path / "post_peak.h5"
    proc = run_dem(dem, "run", scene, "-o", path, "--quiet", "--threads", 1, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with h5py.File(tiny_bonded_run) as full, h5py.File(path) as short:
        a, b = full["timeseries/compress"], short["timeseries/compress"]
        assert attr_text(a.attrs["stop_reason"]) == "final_strain"
        assert attr_text(b.attrs["stop_reason"]) == "post_peak"
        assert float(b.attrs["post_peak_fraction"]) == 0.8
        assert float(a.attrs["post_peak_fraction"]) == 0.0
        steps_full, steps_short = int(a.attrs["steps"]), int(b.attrs["steps"])
        assert steps_short < 0.8 * steps_full, (steps_short, steps_full)
        # the stop waits for 1.25 x the strain at the peak (the default post_peak_strain) and
        # 1 % of the bonds broken; the full run's peak comes before it, so the readings agree
        assert float(b.attrs["post_peak_strain"]) == 1.25
        assert float(b.attrs["post_peak_broken"]) == 0.01
        assert 1.25 * float(b.attrs["strain_at_peak"]) <= float(b.attrs["strain_reached"]) < 0.1
        assert float(a.attrs["strain_reached"]) >= 0.1
        for key in ("strength", "strain_at_peak"):
            assert a.attrs[key] == b.attrs[key], key
        # the stop: bonds broke and the last stress is below 0.8 of the peak
        assert b["stress"][-1] < 0.8 * float(b.attrs["strength"])
        assert b["n_broken_tension"][-1] + b["n_broken_shear"][-1] >= 0.01 * b["n_bonds"][0]
        # every sampled row of the short run is the full run's row, but the last (the stop)
        n = b["step"].size - 1
        assert a["step"][n - 1] < b["step"][n] <= a["step"][n]
        for name in ("step", "stress", "strain", "n_broken_tension", "n_broken_shear"):
            assert np.array_equal(a[name][:n], b[name][:n]), name
        # the break log up to the stop is the full run's
        cut = full["bonds/breaks/step"][()] <= short["bonds/breaks/step"][()].max()
        assert cut.sum() == short["bonds/breaks/step"].size > 0
        for name in ("step", "i", "j", "mode", "sigma", "tau"):
            assert np.array_equal(full[f"bonds/breaks/{name}"][()][cut],
                                  short[f"bonds/breaks/{name}"][()]), name
