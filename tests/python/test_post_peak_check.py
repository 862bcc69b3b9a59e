"""studies/post_peak_check.py: the solver's post-peak stop replayed on run files, on made-up
curves whose answer is known."""
import subprocess
import sys

import h5py
import numpy as np

from conftest import REPO

SCRIPT = REPO / "studies" / "post_peak_check.py"


def write_run(path, stress, broken, bonds=1000, final=0.08):
    strain = np.linspace(0, final, len(stress))
    with h5py.File(path, "w") as f:
        g = f.create_group("timeseries/compress")
        g["strain"] = strain
        g["stress"] = np.asarray(stress, float)
        g["n_broken_tension"] = np.asarray(broken, float)
        g["n_broken_shear"] = np.zeros(len(stress))
        g["n_bonds"] = bonds - np.asarray(broken, float)
        g.attrs["final_strain"] = final
        g.attrs["post_peak_fraction"] = 0.0


def check(*args):
    proc = subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_a_first_touch_transient_fools_only_the_stop_without_the_bond_guard(tmp_path):
    # a small peak at the start with one bond broken, then the real peak at the middle
    n = 81
    stress = np.concatenate([[0, 10, 0, 0], np.linspace(0, 1e6, 36), np.linspace(1e6, 2e5, n - 40)])
    broken = np.concatenate([[0, 1, 1, 1], np.ones(36), np.linspace(1, 200, n - 40)])
    write_run(tmp_path / "a.h5", stress, broken)
    out = check(tmp_path / "a.h5", "--fraction", "0.7", "--strain", "1.25", "--broken", "0", "0.01")
    assert "1 runs to final_strain" in out
    assert "fraction 0.7, strain 1.25, broken 0.0: 1 wrong" in out
    assert "fraction 0.7, strain 1.25, broken 0.01: 0 wrong" in out


def test_a_maximum_that_rises_again_fools_only_the_stop_without_the_strain_guard(tmp_path):
    # peak 1.0 at row 40, a dip to 0.65 two rows later, a higher peak 1.1 at row 46
    stress = np.concatenate([np.linspace(0, 1e6, 41), [6.5e5, 8e5, 9e5, 1e6, 1.05e6, 1.1e6],
                             np.linspace(1.1e6, 1e5, 34)])
    broken = np.concatenate([np.zeros(30), np.linspace(1, 100, 51)])
    write_run(tmp_path / "b.h5", stress, broken)
    out = check(tmp_path / "b.h5", "--fraction", "0.7", "--strain", "1.0", "1.25", "--broken", "0.01")
    assert "fraction 0.7, strain 1.0, broken 0.01: 1 wrong" in out
    assert "fraction 0.7, strain 1.25, broken 0.01: 0 wrong" in out
    # the stop of the guarded criterion: 0.7 of 1.1e6 after the second peak
    assert "mean share of the strain run 1.000" not in out.split("strain 1.25")[1]
