"""The Brazilian test (stage brazilian) through the command-line solver: its record against its own
time series and snapshots, the compact turned on its side, the same bits with 1 and 2 threads,
and bad input refused before any work."""
import math

import h5py
import numpy as np
import pytest

from test_solver_cli import FAST_SCENE, assert_same_run, contents, dem_run, leftovers, run_dem

# The fast scene (60 particles) with plastic contacts, compacted further and bonded with the
# default bonds between pairs up to 2 um apart: one compact of ~50 particles and a few loose
# ones, crushed across a diameter (about a second).
BRAZILIAN = FAST_SCENE.replace("target_packing: 0.62", "target_packing: 0.68").replace(
    "die:\n",
    "contact:\n  normal: thornton_ning\n  yield_pressure: 300.0e6\n"
    "bonds:\n  model: parallel\n  radius_reading: min_radius\n  gap_tolerance: 2.0e-6\ndie:\n",
) + """\
  - type: relax
    steps: 2000
    local_damping: 0.7
  - type: bond
  - type: brazilian
    velocity: 0.2
    final_strain: 0.15
    snapshot_strains: [0.01]
"""


def largest_bonded_set(ids, bi, bj):
    """Mask over ids: the largest set of particles joined by the bonds (bi[k], bj[k]); of sets
    of the same size, the one with the smallest particle id."""
    index = {int(v): k for k, v in enumerate(ids)}
    up = list(range(len(ids)))

    def root(a):
        while up[a] != a:
            up[a] = up[up[a]]
            a = up[a]
        return a

    for a, b in zip(bi, bj):
        ra, rb = root(index[int(a)]), root(index[int(b)])
        if ra != rb:
            up[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(k) for k in range(len(ids))])
    size = np.bincount(roots, minlength=len(ids))
    best = min(set(roots.tolist()), key=lambda q: (-size[q], ids[roots == q].min()))
    return roots == best


@pytest.fixture(scope="module")
def brazilian(dem, tmp_path_factory):
    base = tmp_path_factory.mktemp("brazilian")
    out = {}
    for threads in (1, 2):
        proc, _, path = dem_run(dem, base, BRAZILIAN, "--threads", threads, out_name=f"t{threads}.h5")
        assert proc.returncode == 0, proc.stdout + proc.stderr
        out[threads] = (proc, path)
    return out


def test_record_matches_its_own_time_series(brazilian):
    proc, path = brazilian[1]
    assert "brazilian" in proc.stdout and "tensile strength" in proc.stdout
    with h5py.File(path) as f:
        g = f["timeseries/brazilian"]
        a = g.attrs
        force, stress, strain = g["force_top"][()], g["stress"][()], g["strain"][()]
        top, bottom = g["top_z"][()], g["bottom_z"][()]
        d, t = float(a["diameter"]), float(a["thickness"])
        # the platens start on the outermost particles, the compact within; strain = (D - gap)/D
        assert top[0] - bottom[0] >= d * (1 - 1e-12)
        assert np.allclose(strain, (d - (top - bottom)) / d, rtol=0, atol=1e-12)
        # stress = 2F/(pi D t), row by row, and the strength its peak (tracked every step: at
        # least the sampled maximum)
        assert np.allclose(stress, 2 * force / (math.pi * d * t), rtol=1e-12, atol=0)
        sigma_t = float(a["tensile_strength"])
        assert sigma_t == pytest.approx(2 * float(a["force_max"]) / (math.pi * d * t), rel=1e-12)
        assert sigma_t >= stress.max() > 0
        assert float(a["displacement_at_peak"]) == pytest.approx(float(a["strain_at_peak"]) * d)
        stop = a["stop_reason"].decode() if isinstance(a["stop_reason"], bytes) else a["stop_reason"]
        assert stop in ("post_peak", "final_strain")
        assert stop == "post_peak"  # the compact broke: the force fell below half its peak
        if stop == "post_peak":
            assert force[-1] < 0.5 * float(a["force_max"])
            assert float(a["bonds_broken_in_stage"]) > 0
        assert float(a["bonds_broken_tension"]) + float(a["bonds_broken_shear"]) == float(
            a["bonds_broken_in_stage"])
        # D and t measured on the compact (the largest set of particles joined by bonds) in the
        # bond-stage snapshot, turned by (x, y, z) -> (x, -z, y)
        snap = f["snapshots/bond_end"]
        ids, x, r = snap["id"][()], snap["position"][()], snap["radius"][()]
        members = largest_bonded_set(ids, f["bonds/bond_end/i"][()], f["bonds/bond_end/j"][()])
        assert 0 < members.sum() <= len(ids)
        y_turned, z_turned, rc = -x[members, 2], x[members, 1], r[members]
        assert d == pytest.approx((z_turned + rc).max() - (z_turned - rc).min(), rel=1e-12)
        assert t == pytest.approx((y_turned + rc).max() - (y_turned - rc).min(), rel=1e-12)
        # the compact lies on its side: its axial extent (the die compaction's height) is along y
        later = f["snapshots/brazilian_strain_0.0100"]
        assert np.array_equal(later["id"][()], ids)
        ys = later["position"][()][members, 1]
        # (a particle at the compact's edge may come loose as the platens close: the extent
        # along y stays the thickness's, far from the diameter's)
        y_extent = (ys + rc).max() - (ys - rc).min()
        assert d > 1.5 * t and y_extent == pytest.approx(t, rel=0.2)


def test_one_and_two_threads_bit_identical(brazilian):
    one, two = contents(brazilian[1][1]), contents(brazilian[2][1])
    assert "timeseries/brazilian/stress" in one[1]
    assert_same_run(one, two, "--threads 1 against 2")


BAD = [
    ("    velocity: 0.2\n    final_strain: 0.15\n", "    velocity: 0.2\n    final_strain: 0.15\n"
     "    post_peak: 0.5\n", ["unknown key 'stages[5].post_peak'", "post_peak_fraction"]),
    ("    final_strain: 0.15\n", "    final_strain: 0.15\n    post_peak_fraction: 1.5\n",
     ["stages[5].post_peak_fraction", "'1.5'", "0 <= value < 1"]),
    ("    velocity: 0.2\n    final_strain", "    velocity: -0.2\n    final_strain",
     ["stages[5].velocity", "'-0.2'", "> 0"]),
    ("    snapshot_strains: [0.01]\n", "    snapshot_strains: [0.2]\n",
     ["stages[5].snapshot_strains", "0.2", "final_strain"]),
]


@pytest.mark.parametrize("old,new,expect", BAD, ids=[e[2][0] for e in BAD])
def test_bad_input_exits_2_before_any_work(dem, tmp_path, old, new, expect):
    tail = BRAZILIAN[BRAZILIAN.index("  - type: brazilian"):]
    assert old in tail
    text = BRAZILIAN.replace(tail, tail.replace(old, new, 1))
    proc, scene, out = dem_run(dem, tmp_path, text)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    for part in expect:
        assert part in proc.stderr, (part, proc.stderr)
    assert not out.exists() and leftovers(tmp_path) == []
    assert run_dem(dem, "check", scene).returncode == 2
