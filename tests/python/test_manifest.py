"""The per-run manifest (run.manifest.json beside run.h5): hashes that `sha256sum` reproduces,
the solver build, threads, seed, times, and per-stage steps and wall times equal to the run
file's own attributes."""
import hashlib
import json

import h5py
import pytest

from test_solver_cli import FAST_SCENE, attr_text, run_dem, write_scene


@pytest.fixture(scope="module")
def made(dem, tmp_path_factory):
    d = tmp_path_factory.mktemp("manifest")
    scene = write_scene(d, FAST_SCENE)
    out = d / "run.h5"
    proc = run_dem(dem, "run", scene, "-o", out, "--quiet", "--threads", "1", "--seed", "5")
    assert proc.returncode == 0, proc.stderr
    return scene, out, json.loads((d / "run.manifest.json").read_text())


def test_hashes(made):
    scene, out, m = made
    assert m["run_file"] == "run.h5"
    assert m["run_file_sha256"] == hashlib.sha256(out.read_bytes()).hexdigest()
    assert m["scene_sha256"] == hashlib.sha256(scene.read_bytes()).hexdigest()
    with h5py.File(out) as f:
        assert attr_text(f.attrs["scene_sha256"]) == m["scene_sha256"]


def test_provenance_matches_the_run_file(made):
    _, out, m = made
    with h5py.File(out) as f:
        a = f.attrs
        for key in ["git_revision", "compiler", "compile_flags", "solver_version", "started",
                    "finished", "contact_law", "scene_file"]:
            assert m[key] == attr_text(a[key]), key
        assert m["threads"] == 1 and m["seed"] == 5 and m["resumed"] == 0
        assert m["particles"] == int(a["particles"])
        assert m["wall_time_s"] == pytest.approx(float(a["wall_time_s"]), rel=1e-12)
        names = attr_text(a["stages"]).split(",")
        assert [s["name"] for s in m["stages"]] == names
        for s in m["stages"]:
            g = f["timeseries"][s["name"]].attrs
            assert s["type"] == attr_text(g["type"])
            assert s["steps"] == int(g["steps"]) > 0
            assert s["wall_time_s"] == pytest.approx(float(g["wall_time_s"]), rel=1e-12)
            assert s["stop_reason"] == attr_text(g["stop_reason"])
        assert sum(s["wall_time_s"] for s in m["stages"]) <= m["wall_time_s"]
