"""A sweep point continues a saved compaction (--save-state, --start-from) instead of recompacting:
the continued run ends in the same bits as the run that does every stage itself, and a state
that does not fit the scene is refused (exit 4)."""
import json
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest

from test_bonds_cli import BONDED
from test_solver_cli import contents, run_dem, write_scene

# The stages before bonding, without bonds: what a sweep's compaction run does.
PREFIX = BONDED[: BONDED.index("  - type: bond\n")].replace(
    "bonds:\n  model: parallel\n  radius_reading: min_radius\n  strength: 2.0e5\n", ""
)
BOND_COLUMNS = {"bond_energy", "n_bonds", "n_broken_tension", "n_broken_shear"}


@pytest.fixture(scope="module")
def made(dem, tmp_path_factory):
    d = tmp_path_factory.mktemp("start_from")
    prefix = write_scene(d, PREFIX, "prefix.yaml")
    bonded = write_scene(d, BONDED, "bonded.yaml")
    state = d / "state.h5"
    p = run_dem(dem, "run", prefix, "-o", d / "prefix.h5", "--save-state", state, "--quiet")
    assert p.returncode == 0, p.stderr
    direct = run_dem(dem, "run", bonded, "-o", d / "direct.h5", "--quiet")
    assert direct.returncode == 0, direct.stderr
    cont = run_dem(dem, "run", bonded, "-o", d / "cont.h5", "--start-from", state, "--quiet")
    assert cont.returncode == 0, cont.stderr
    return d, state


def test_continued_run_equals_the_direct_run(made):
    d, state = made
    _, direct, _ = contents(d / "direct.h5")
    _, cont, _ = contents(d / "cont.h5")
    for name in ["bonds/breaks/strain", "timeseries/compress/stress", "snapshots/compress_end/position",
                 "timeseries/compact/packing", "snapshots/relax_end/velocity"]:
        assert name in cont, name
    differ = [n for n in cont if cont[n] != direct.get(n)]
    assert not differ, f"the continued run differs from the direct one in {differ}"
    # the direct run has, in addition, only the (all-zero) bond columns of the stages before bonding
    extra = set(direct) - set(cont)
    assert extra and all(n.split("/")[-1] in BOND_COLUMNS for n in extra), extra
    with h5py.File(d / "direct.h5") as f:
        for n in extra:
            assert not np.any(f[n][()]), n
    with h5py.File(d / "cont.h5") as f:
        assert f.attrs["started_from_state"].decode() == str(state)
        assert "radius_reading" in f["bonds"].attrs


@pytest.mark.parametrize(
    "old,new,reason",
    [
        ("    target_packing: 0.62\n", "    target_packing: 0.60\n", "first 4 stages or physics differ"),
        ("  youngs_modulus: 9.0e9\n", "  youngs_modulus: 8.0e9\n", "first 4 stages or physics differ"),
    ],
)
def test_state_of_another_compaction_is_refused(made, dem, tmp_path, old, new, reason):
    _, state = made
    assert old in BONDED
    scene = write_scene(tmp_path, BONDED.replace(old, new, 1))
    proc = run_dem(dem, "run", scene, "-o", tmp_path / "out.h5", "--start-from", state, "--quiet")
    assert proc.returncode == 4, proc.stdout + proc.stderr
    assert reason in proc.stderr
    assert not (tmp_path / "out.h5").exists()


def test_bond_parameters_may_differ(made, dem, tmp_path):
    _, state = made
    scene = write_scene(tmp_path, BONDED.replace("  strength: 2.0e5\n", "  strength: 3.0e5\n"))
    proc = run_dem(dem, "run", scene, "-o", tmp_path / "out.h5", "--start-from", state, "--quiet")
    assert proc.returncode == 0, proc.stderr
    with h5py.File(tmp_path / "out.h5") as f:
        assert f["bonds"].attrs["strength"] == 3.0e5


def test_a_mid_run_checkpoint_is_not_a_start_state(dem, tmp_path):
    scene = write_scene(tmp_path, BONDED + "checkpoint:\n  every_steps: 1000\n")
    ckpt = tmp_path / "c.h5"
    proc = subprocess.Popen([str(dem), "run", str(scene), "-o", str(tmp_path / "x.h5"),
                             "--checkpoint", str(ckpt), "--quiet"])
    t0 = time.monotonic()
    while not ckpt.exists() and time.monotonic() - t0 < 60:
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert ckpt.exists()
    other = write_scene(tmp_path, BONDED, "other.yaml")
    p = run_dem(dem, "run", other, "-o", tmp_path / "out.h5", "--start-from", ckpt, "--quiet")
    assert p.returncode == 4
    assert "not a state saved at the end of a run" in p.stderr


def test_continued_run_records_what_it_continued(made):
    """A continued run names the state and how many stages it took from it, and its CPU time
    counts the run that saved the state (the cost of the result, not of this process alone)."""
    d, state = made
    with h5py.File(d / "prefix.h5") as f:
        saved_cpu = float(f.attrs["cpu_time_s"])
    with h5py.File(d / "cont.h5") as f:
        assert f.attrs["stages_inherited"] == 4
        assert float(f.attrs["cpu_time_s"]) > saved_cpu > 0
    m = json.loads((d / "cont.manifest.json").read_text())
    assert m["started_from_state"] == str(state) and m["stages_inherited"] == 4
    assert "started_from_state" not in json.loads((d / "direct.manifest.json").read_text())


def test_resumed_continuation_keeps_its_origin(made, dem, tmp_path):
    """A continued run killed after a checkpoint and resumed still says which state it continued
    (the paper's run-time table counts its inherited stages once) and ends in the same bits."""
    d, state = made
    scene = write_scene(tmp_path, BONDED + "checkpoint:\n  every_steps: 2000\n")
    out, ckpt = tmp_path / "out.h5", tmp_path / "c.h5"
    args = [str(dem), "run", str(scene), "-o", str(out), "--start-from", str(state),
            "--checkpoint", str(ckpt), "--resume", "--quiet"]
    proc = subprocess.Popen(args)
    t0 = time.monotonic()
    while not ckpt.exists() and time.monotonic() - t0 < 60:
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert ckpt.exists() and not out.exists()
    again = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    with h5py.File(out) as f:
        assert f.attrs["resumed"] == 1
        assert f.attrs["started_from_state"].decode() == str(state)
        assert f.attrs["stages_inherited"] == 4
    _, cont, _ = contents(d / "cont.h5")
    _, resumed, _ = contents(out)
    assert [n for n in cont if cont[n] != resumed.get(n)] == []


def test_the_compression_may_take_its_own_time_step(made, dem, tmp_path):
    """compress.time_step_fraction: the compression's own step, continuing the same saved
    compaction (a study of the compression's step recompacts nothing); the stage records it."""
    _, state = made
    scene = write_scene(tmp_path, BONDED.replace(
        "  - type: compress\n", "  - type: compress\n    time_step_fraction: 0.05\n"))
    proc = run_dem(dem, "run", scene, "-o", tmp_path / "out.h5", "--start-from", state, "--quiet")
    assert proc.returncode == 0, proc.stderr
    with h5py.File(tmp_path / "out.h5") as f:
        comp, press = f["timeseries/compact"].attrs, f["timeseries/compress"].attrs
        assert float(press["dt_fraction"]) == 0.05
        assert float(press["dt"]) == pytest.approx(0.05 * float(press["dt_crit"]), rel=1e-12)
        assert float(comp["dt_fraction"]) != 0.05
    bad = write_scene(tmp_path, BONDED.replace(
        "  - type: compress\n", "  - type: compress\n    time_step_fraction: 1.5\n"), "bad.yaml")
    proc = run_dem(dem, "run", bad, "-o", tmp_path / "bad.h5", "--quiet")
    assert proc.returncode != 0 and "time_step_fraction" in proc.stderr
    assert not (tmp_path / "bad.h5").exists()


def test_the_compaction_may_take_its_own_time_step(dem, tmp_path):
    """compact.time_step_fraction and unload.time_step_fraction: the compaction's own step,
    continuing a saved fill (a study of the compaction's step refills nothing); the stages
    record it, the relaxation keeps the scene's, and the continued run has the bits of the one
    that fills itself."""
    fill = PREFIX[: PREFIX.index("  - type: compact\n")]
    own = PREFIX.replace("  - type: compact\n", "  - type: compact\n    time_step_fraction: 0.1\n")
    own = own.replace("  - type: unload\n", "  - type: unload\n    time_step_fraction: 0.1\n")
    state = tmp_path / "fill_state.h5"
    p = run_dem(dem, "run", write_scene(tmp_path, fill, "fill.yaml"), "-o", tmp_path / "fill.h5",
                "--save-state", state, "--quiet")
    assert p.returncode == 0, p.stderr
    scene = write_scene(tmp_path, own, "own.yaml")
    cont = run_dem(dem, "run", scene, "-o", tmp_path / "cont.h5", "--start-from", state, "--quiet")
    assert cont.returncode == 0, cont.stderr
    direct = run_dem(dem, "run", scene, "-o", tmp_path / "direct.h5", "--quiet")
    assert direct.returncode == 0, direct.stderr
    with h5py.File(tmp_path / "cont.h5") as f:
        assert f.attrs["stages_inherited"] == 1
        fill_fraction = float(f["timeseries/fill"].attrs["dt_fraction"])
        assert fill_fraction != 0.1
        for stage in ("compact", "unload"):
            a = f[f"timeseries/{stage}"].attrs
            assert float(a["dt_fraction"]) == 0.1, stage
            assert float(a["dt"]) == pytest.approx(0.1 * float(a["dt_crit"]), rel=1e-12)
        assert float(f["timeseries/relax"].attrs["dt_fraction"]) == fill_fraction
    _, c, _ = contents(tmp_path / "cont.h5")
    _, d, _ = contents(tmp_path / "direct.h5")
    assert [n for n in d if d[n] != c.get(n)] == []
    bad = write_scene(tmp_path, PREFIX.replace(
        "  - type: unload\n", "  - type: unload\n    time_step_fraction: 0\n"), "bad.yaml")
    proc = run_dem(dem, "run", bad, "-o", tmp_path / "bad.h5", "--quiet")
    assert proc.returncode != 0 and "time_step_fraction" in proc.stderr
    assert not (tmp_path / "bad.h5").exists()
