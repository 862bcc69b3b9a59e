"""The XDMF sidecar of a run opens in ParaView itself (pvpython, Debian's paraview): the
particles, contact network and bond network of a snapshot arrive with the right counts and
fields, and the sidecar is written (like the run file) only when the run completes."""
import json
import shutil
import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, tool_env
from test_bonds_cli import BONDED
from test_solver_cli import run_dem, write_scene

READER = REPO / "tests" / "python" / "paraview" / "read_snapshot.py"
LABEL = "compress_strain_0.0200"
# full-strength bonds: most survive to 2 % strain, so the bond network is not empty
SCENE = BONDED.replace("  strength: 2.0e5\n", "")


@pytest.fixture(scope="module")
def run(dem, tmp_path_factory):
    d = tmp_path_factory.mktemp("paraview")
    scene = write_scene(d, SCENE)
    out = d / "run.h5"
    proc = run_dem(dem, "run", scene, "-o", out, "--quiet", "--threads", "1")
    assert proc.returncode == 0, proc.stderr
    return out


def paraview_view(xmf, time):
    pvpython = shutil.which("pvpython")
    if pvpython is None:
        pytest.fail("pvpython not found: scripts/setup.sh installs paraview and python3-paraview")
    proc = subprocess.run([pvpython, str(READER), str(xmf), repr(time)], capture_output=True,
                          text=True, timeout=300, env=tool_env())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("JSON")]
    assert line, proc.stdout + proc.stderr
    return json.loads(line[-1][4:])


def test_sidecar_written_beside_the_run(run):
    xmf = run.with_suffix(".xmf")
    assert xmf.is_file()
    text = xmf.read_text()
    assert "run.h5:/snapshots/" + LABEL + "/position" in text  # relative: the pair can move
    assert not [p.name for p in run.parent.iterdir() if ".tmp-" in p.name]


def test_paraview_reads_particles_contacts_and_bonds(run):
    with h5py.File(run) as f:
        snap = f["snapshots/" + LABEL]
        time = float(snap.attrs["time"])
        radius, velocity = snap["radius"][()], snap["velocity"][()]
        broken = snap["broken_bonds"][()]
        contacts = f["contacts/" + LABEL]
        n_pp = int((contacts["j"][()] >= 0).sum())
        fn = contacts["pair_fn"][()]
        bonds = f["bonds/" + LABEL]
        bond_ends, bond_fn = bonds["pair_index"][()], bonds["fn"][()]
        snapshot_times = sorted({float(f["snapshots"][k].attrs["time"]) for k in f["snapshots"]})
    assert bond_ends.shape[0] > 10 and n_pp > 10
    seen = paraview_view(run.with_suffix(".xmf"), time)
    # every distinct snapshot time is a time step of the file
    np.testing.assert_allclose(seen["times"], snapshot_times, rtol=1e-15)
    p = seen["blocks"]["particles"]
    assert p["points"] == radius.size == 60
    np.testing.assert_array_equal(p["point_arrays"]["radius"], radius)
    np.testing.assert_array_equal(np.asarray(p["point_arrays"]["velocity"]), velocity)
    np.testing.assert_array_equal(p["point_arrays"]["broken_bonds"], broken)
    c = seen["blocks"]["contacts"]
    assert c["cells"] == n_pp
    np.testing.assert_array_equal(c["cell_arrays"]["fn"], fn)
    b = seen["blocks"]["bonds"]
    assert b["cells"] == bond_ends.shape[0]
    np.testing.assert_array_equal(b["line_ends"], bond_ends)
    np.testing.assert_array_equal(b["cell_arrays"]["bond_fn"], bond_fn)
