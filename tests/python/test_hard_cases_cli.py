"""The `dem` command line at and beyond the stable time step, on a hard scene.

The scene is the deep-plastic die compaction of tests/cpp/test_hard_cases.cpp: 150 iron-ore
particles of 25-75 um, Thornton-Ning (p_y 300 MPa) with Mindlin friction, constant rolling
torque and pendular bridges, mass scaling 1e8, compacted to packing 0.75 (overlaps of 10-20 %
of a radius typically, up to ~0.8 of the smaller radius).

- fractions 0.9 and 1.0 of dt_crit run to the target (exit 0) with a sane output file;
- a fraction of 1.5 is refused when the scene is read (exit 2), naming the key and dt_crit;
- with time_step.unsafe_override a fraction of 50 stops the run (exit 3) with a diagnostic
  naming the particle, the step and the quantity, and leaves no output file behind.

Each run takes a few seconds on one thread.
"""
import re
import subprocess

import h5py
import numpy as np
import pytest

from conftest import tool_env

SCENE = """\
seed: 11
particles:
  count: 150
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.3e-3
contact:
  normal: thornton_ning
  yield_pressure: 300.0e6
  tangential: mindlin_deresiewicz
  rolling: constant_torque
  rolling_friction: 0.2
  friction_particle: 0.3
  friction_wall: 0.1
capillary:
  model: pendular
time_step:
  fraction: {fraction}
{extra}output:
  every: 50
stages:
  - type: fill
    packing: 0.45
    gravity_scale: 1000.0
    max_time: 2.0e-5
  - type: compact
    velocity: 2.0e-4
    mass_scaling: 1.0e8
    target_packing: 0.75
    snapshot_packings: [0.6, 0.7]
"""
DIE_RADIUS = 0.15e-3
MU_PP, MU_PW = 0.3, 0.1


def scene_text(fraction, unsafe=False):
    return SCENE.format(fraction=fraction, extra="  unsafe_override: true\n" if unsafe else "")


def dem_run(dem, directory, text):
    directory.mkdir(parents=True, exist_ok=True)
    scene = directory / "scene.yaml"
    scene.write_text(text)
    out = directory / "out.h5"
    proc = subprocess.run(
        [str(dem), "run", str(scene), "-o", str(out), "--threads", "1", "--quiet"],
        capture_output=True, text=True, timeout=300, env=tool_env(),
    )
    return proc, scene, out


def leftovers(directory):
    return sorted(p.name for p in directory.iterdir() if p.name != "scene.yaml")


def finished(name):
    """A completed run NAME.h5 leaves the run file, its manifest and its XDMF sidecar."""
    stem = name[: -len(".h5")]
    return sorted([name, stem + ".manifest.json", stem + ".xmf"])


def text_attr(value):
    return value.decode() if isinstance(value, (bytes, np.bytes_)) else str(value)


@pytest.mark.parametrize("fraction", ["0.9", "1.0"])
def test_fraction_at_the_limit_runs_to_target(dem, tmp_path, fraction):
    proc, _, out = dem_run(dem, tmp_path, scene_text(fraction))
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    assert leftovers(tmp_path) == finished("out.h5")
    with h5py.File(out, "r") as f:
        g = f["timeseries/compact"]
        assert text_attr(g.attrs["stop_reason"]) == "target_packing"
        assert float(g.attrs["dt_fraction"]) == float(fraction)
        assert g["packing"][-1] >= 0.75
        for name, col in g.items():
            v = col[()]
            if name == "inertial_number":
                assert np.array_equal(np.isfinite(v), g["pressure_top"][()] > 0), name
            elif name == "energy_ratio":
                assert np.array_equal(np.isfinite(v), g["elastic_energy"][()] > 0), name
            else:
                assert np.isfinite(v).all(), name
        assert np.nanmax(g["energy_ratio"][()][g["packing"][()] >= 0.65]) < 1e-2
        labels = text_attr(f["snapshots"].attrs["order"]).split(",")
        assert labels == ["fill_end", "compact_0.600", "compact_0.700", "compact_end"]
        for label in labels:
            s, c = f["snapshots"][label], f["contacts"][label]
            x, r = s["position"][()], s["radius"][()]
            for key in ["position", "velocity", "omega", "force"]:
                assert np.isfinite(s[key][()]).all(), (label, key)
            # the centre of every particle inside the die, between the punches
            rho = np.hypot(x[:, 0], x[:, 1])
            assert (rho < DIE_RADIUS).all(), label
            assert (x[:, 2] > s.attrs["bottom_z"]).all(), label
            assert (x[:, 2] < s.attrs["top_z"]).all(), label
            # protrusion beyond the die wall: at most the deepest recorded die contact
            j, fn, ft, ov = c["j"][()], c["fn"][()], c["ft"][()], c["overlap"][()]
            die = j == -3
            beyond = np.maximum(rho + r - DIE_RADIUS, 0).max()
            assert beyond <= (ov[die].max() if die.any() else 0) * (1 + 1e-9) + 1e-18, label
            # contact forces within their law's bounds
            assert np.isfinite(fn).all() and np.isfinite(ft).all() and np.isfinite(ov).all()
            touching = ov > 0
            assert (fn[touching] >= 0).all(), label
            mu = np.where(j < 0, MU_PW, MU_PP)
            assert (ft <= mu * fn * (1 + 1e-12)).all(), label
            assert (fn[~touching] == 0).all() and (ft[~touching] == 0).all(), label


def test_fraction_above_the_limit_is_refused_naming_dt_crit(dem, tmp_path):
    proc, scene, out = dem_run(dem, tmp_path, scene_text("1.5"))
    assert proc.returncode == 2, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    for part in ["time_step.fraction", "'1.5'", "dt_crit", "unsafe_override"]:
        assert part in proc.stderr, (part, proc.stderr)
    assert re.search(r"dt_crit = [0-9.e+-]+ s", proc.stderr), proc.stderr
    assert not out.exists()
    assert leftovers(tmp_path) == []
    chk = subprocess.run([str(dem), "check", str(scene)], capture_output=True, text=True,
                         timeout=60, env=tool_env())
    assert chk.returncode == 2 and "dt_crit" in chk.stderr, chk.stderr


def test_unsafe_fraction_stops_with_diagnostic_and_no_output(dem, tmp_path):
    proc, _, out = dem_run(dem, tmp_path, scene_text("50", unsafe=True))
    assert proc.returncode == 3, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    err = proc.stderr
    assert "no output written" in err, err
    assert re.search(r"particle id \d+", err), err
    assert re.search(r"at step \d+", err), err
    assert re.search(r"moved [0-9.e+-]+ m in one step", err), err
    assert re.search(r"\|v\| = [0-9.e+-]+ m/s", err), err
    assert "nan" not in err.lower(), err
    assert not out.exists()
    assert leftovers(tmp_path) == [], "a temporary output file was left behind"
