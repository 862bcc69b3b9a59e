"""Compactions that share their travel: a state saved at a compaction's target_packing, before
the stage ends (--save-state-open), is continued by a run that compacts further or unloads from
there, and that run ends in the bits of the run that does every stage itself. A state that does
not fit is refused before any work (exit 4)."""
import json

import h5py
import pytest

from test_bonds_cli import BONDED
from test_start_from import BOND_COLUMNS
from test_solver_cli import contents, run_dem, write_scene

# BONDED's scene up to its compaction, without bonds (what a case's compaction run does).
COMPACTION = BONDED[: BONDED.index("  - type: unload\n")].replace(
    "bonds:\n  model: parallel\n  radius_reading: min_radius\n  strength: 2.0e5\n", ""
)
TARGET = "    target_packing: 0.62\n"


def at(text, target):
    assert TARGET in text
    return text.replace(TARGET, f"    target_packing: {target}\n")


def dem_ok(dem, *args):
    p = run_dem(dem, "run", *args, "--quiet", timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    return p


@pytest.fixture(scope="module")
def chain(dem, tmp_path_factory):
    """0.58 from the fill, 0.60 continuing it, then the whole bonded scene at 0.62 (compacting
    further) and at 0.60 (unloading at once) from the 0.60 state; and both scenes direct."""
    d = tmp_path_factory.mktemp("chain")
    s = {}
    for t in ("0.58", "0.60"):
        s[t] = write_scene(d, at(COMPACTION, t), f"compact{t}.yaml")
    s["b62"] = write_scene(d, BONDED, "bonded62.yaml")
    s["b60"] = write_scene(d, at(BONDED, "0.60"), "bonded60.yaml")
    dem_ok(dem, s["0.58"], "-o", d / "c58.h5", "--save-state", d / "s58.h5", "--save-state-open")
    dem_ok(dem, s["0.60"], "-o", d / "c60.h5", "--start-from", d / "s58.h5",
           "--save-state", d / "s60.h5", "--save-state-open")
    for b in ("b62", "b60"):
        dem_ok(dem, s[b], "-o", d / f"{b}_direct.h5")
        dem_ok(dem, s[b], "-o", d / f"{b}_chained.h5", "--start-from", d / "s60.h5")
    return d, s


@pytest.mark.parametrize("scene", ["b62", "b60"])
def test_chained_compaction_equals_the_direct_run(chain, scene):
    d, _ = chain
    _, direct, _ = contents(d / f"{scene}_direct.h5")
    _, chained, _ = contents(d / f"{scene}_chained.h5")
    for name in ["timeseries/compact/packing", "timeseries/compact/step",
                 "snapshots/compact_0.550/position", "snapshots/compact_end/velocity",
                 "contacts/compact_end/ft", "timeseries/unload/pressure_top",
                 "snapshots/relax_end/omega", "timeseries/compress/stress", "bonds/breaks/strain"]:
        assert name in chained, name
    differ = [n for n in chained if chained[n] != direct.get(n)]
    assert not differ, f"the chained run differs from the direct one in {differ}"
    # the direct run has, in addition, only the (all-zero) bond columns of the stages before
    # bonding, as a run from a saved compaction (test_start_from.py)
    extra = set(direct) - set(chained)
    assert extra and all(n.split("/")[-1] in BOND_COLUMNS for n in extra), extra
    with h5py.File(d / f"{scene}_direct.h5") as f:
        assert not any(f[n][()].any() for n in extra)
    with h5py.File(d / f"{scene}_direct.h5") as f, h5py.File(d / f"{scene}_chained.h5") as g:
        for a in ("steps", "dt", "mass_scaling"):
            assert f["timeseries/compact"].attrs[a] == g["timeseries/compact"].attrs[a], a
        assert g["timeseries/compact"].attrs["stop_reason"].decode() == "target_packing"


def test_the_saved_stops_are_off_the_output_interval(chain):
    """The continued 0.58 and 0.60 stops fall between rows of the output interval: the chained
    runs drop the row the saving run took at its stop, as the direct run never took it."""
    d, _ = chain
    for name in ("c58.h5", "c60.h5"):
        with h5py.File(d / name) as f:
            steps = f["timeseries/compact/step"][()]
            first = steps[0]
            every = 20  # FAST_SCENE's output.every
            assert (steps[-1] - first) % every != 0, name


def test_chained_run_records_what_it_continued(chain):
    d, _ = chain
    with h5py.File(d / "c60.h5") as f:
        saved_steps = int(f["timeseries/compact"].attrs["steps"])
    with h5py.File(d / "c58.h5") as f:
        first_steps = int(f["timeseries/compact"].attrs["steps"])
    assert 0 < first_steps < saved_steps
    m = json.loads((d / "c60.manifest.json").read_text())
    assert m["stages_inherited"] == 1 and m["stage_steps_inherited"] == first_steps
    m = json.loads((d / "b62_chained.manifest.json").read_text())
    assert m["started_from_state"] == str(d / "s60.h5")
    assert m["stages_inherited"] == 1 and m["stage_steps_inherited"] == saved_steps
    assert "stage_steps_inherited" not in json.loads((d / "b62_direct.manifest.json").read_text())


@pytest.mark.parametrize(
    "edit,reason",
    [
        (lambda t: at(t, "0.59"), "compacts to target_packing 0.59, which its run passed earlier"),
        (lambda t: t.replace("    velocity: 1.0e-3\n", "    velocity: 2.0e-3\n", 1),
         "differs in its physics, its first 1 stages or its compaction"),
        (lambda t: t.replace("  youngs_modulus: 9.0e9\n", "  youngs_modulus: 8.0e9\n"),
         "differs in its physics"),
        (lambda t: t.replace("  every: 20\n", "  every: 30\n"), "samples every 30 steps"),
    ],
)
def test_an_open_state_that_does_not_fit_is_refused(chain, dem, tmp_path, edit, reason):
    d, _ = chain
    text = edit(BONDED)
    assert text != BONDED
    scene = write_scene(tmp_path, text)
    p = run_dem(dem, "run", scene, "-o", tmp_path / "out.h5", "--start-from", d / "s60.h5", "--quiet")
    assert p.returncode == 4, p.stdout + p.stderr
    assert reason in p.stderr
    assert not (tmp_path / "out.h5").exists()


def test_save_state_open_needs_a_compaction_last(dem, tmp_path):
    scene = write_scene(tmp_path, BONDED)
    for extra in (["--save-state-open"], ["--save-state", tmp_path / "s.h5", "--save-state-open"]):
        p = run_dem(dem, "run", scene, "-o", tmp_path / "out.h5", *extra, "--quiet")
        assert p.returncode == 1, p.stdout + p.stderr
        assert "--save-state-open" in p.stderr
    assert "last stage must be a compact stage" in p.stderr and "compress" in p.stderr
    assert not (tmp_path / "out.h5").exists() and not (tmp_path / "s.h5").exists()
