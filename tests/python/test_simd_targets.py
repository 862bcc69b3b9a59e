"""The same scene gives the same bits on every SIMD target and thread count.

Each target this CPU runs (`dem --version` lists them; DEM_SIMD and `dem run --simd` force one)
runs whole scenes, and every dataset and attribute of the run files must equal those of the
scalar path's one-thread run, bit for bit; only the target's own name and the wall-clock
attributes differ. Two scenes: Hertz + Mindlin in the die (the contact-sweep, pair and die
kernels) and the paper's physics with bonds (Thornton-Ning, Mindlin, the capped rolling moment,
pendular bridges: the kicks and the rolling cap in lanes, bonds breaking in the compression).
"""
import re
import subprocess

import h5py
import pytest

from conftest import TINY_SCENE, tool_env
from test_bonds_cli import BONDED
from test_solver_cli import assert_same_run, attr_text, contents

PAPER_PHYSICS = BONDED.replace(
    "contact:\n  normal: thornton_ning\n  yield_pressure: 300.0e6\n",
    "contact:\n  normal: thornton_ning\n  yield_pressure: 300.0e6\n  tangential: mindlin_deresiewicz\n"
    "  friction_particle: 0.3\n  friction_wall: 0.1\n  rolling: constant_torque\n"
    "  rolling_friction: 0.2\ncapillary:\n  model: pendular\n  surface_tension: 0.073\n"
    "  liquid_content: 0.05\n",
)
assert PAPER_PHYSICS != BONDED


def targets(dem):
    out = subprocess.run([str(dem), "--version"], capture_output=True, text=True, timeout=30,
                         env=tool_env()).stdout
    m = re.search(r"SIMD target (\w+) \(this CPU runs ([\w, ]+)\)", out)
    assert m, out
    have = [t.strip() for t in m.group(2).split(",")]
    assert have[-1] == "scalar" and m.group(1) == have[0], out
    return have


def run(dem, scene, out, simd, threads):
    proc = subprocess.run(
        [str(dem), "run", str(scene), "-o", str(out), "--quiet", "--threads", str(threads),
         "--simd", simd],
        capture_output=True, text=True, timeout=600, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    with h5py.File(out, "r") as f:
        assert attr_text(f.attrs["simd_target"]) == simd, "the run file names the target that ran"
    top, data, attrs = contents(out)
    attrs["/"].pop("simd_target")
    return top, data, attrs


@pytest.mark.parametrize("name, text", [("hertz_mindlin", TINY_SCENE), ("paper_physics", PAPER_PHYSICS)],
                         ids=["hertz_mindlin", "paper_physics"])
def test_every_target_and_thread_count_gives_the_same_bits(dem, tmp_path, name, text):
    scene = tmp_path / f"{name}.yaml"
    scene.write_text(text)
    have = targets(dem)
    ref = run(dem, scene, tmp_path / "scalar_t1.h5", "scalar", 1)
    assert ref[1], "the run wrote datasets"
    if name == "paper_physics":
        with h5py.File(tmp_path / "scalar_t1.h5", "r") as f:
            c = f["timeseries/compress"].attrs
            assert c["bonds_broken_shear"] > 0 and c["bonds_broken_tension"] > 0, \
                "bonds must break for the comparison to cover it"
    runs = [(t, 1) for t in have if t != "scalar"] + [(have[0], 2), ("scalar", 2)]
    for simd, threads in runs:
        got = run(dem, scene, tmp_path / f"{simd}_t{threads}.h5", simd, threads)
        assert_same_run(got, ref, f"{name}: {simd}, {threads} thread(s) against scalar, 1 thread")


def test_a_target_the_cpu_lacks_or_a_misspelt_one_is_refused_before_any_work(dem, tmp_path):
    scene = tmp_path / "s.yaml"
    scene.write_text(TINY_SCENE)
    out = tmp_path / "r.h5"
    for bad in ["avx1024", "AVX2"]:
        proc = subprocess.run([str(dem), "run", str(scene), "-o", str(out), "--simd", bad],
                              capture_output=True, text=True, timeout=60, env=tool_env())
        assert proc.returncode == 1, proc.stderr
        assert f"'{bad}'" in proc.stderr and "auto, avx512, avx2, sse4, scalar" in proc.stderr, proc.stderr
        assert not out.exists()
    env = tool_env()
    env["DEM_SIMD"] = "neon"
    proc = subprocess.run([str(dem), "run", str(scene), "-o", str(out)], capture_output=True,
                          text=True, timeout=60, env=env)
    assert proc.returncode == 1 and "DEM_SIMD = 'neon'" in proc.stderr, proc.stderr
    assert not out.exists()
