"""The target and the bits of the solver on CPUs this machine is not.

QEMU's user-mode emulator (Debian's qemu-user, which scripts/setup.sh installs) runs the solver
binary under the CPUID of another x86-64 CPU model: a Zen 3 (`EPYC-Milan`: AVX2 and FMA, no
AVX-512), a Haswell, a Westmere (SSE4.2, AES and CLMUL; no AVX, no FMA), a Nehalem (SSE4.2
without AES and CLMUL) and the bare x86-64 of `qemu64`. QEMU's TCG has no AVX-512 at all, so
every model runs without it. So a machine with AVX-512 still shows what a user's CPU without it
runs: the widest target Highway's run-time dispatch finds (`dem --version`), a target the CPU
lacks refused before any work, and whole runs whose every dataset and attribute equals this
machine's own run, bit for bit. On the models without FMA, glibc's libm also takes its other
code for sin, cos, exp, log and pow (docs/performance.md); these scenes' bits still agree.
"""
import shutil
import subprocess

import pytest

from conftest import TINY_SCENE, tool_env
from test_simd_targets import PAPER_PHYSICS
from test_solver_cli import assert_same_run, contents

QEMU = shutil.which("qemu-x86_64")
pytestmark = pytest.mark.skipif(QEMU is None, reason="needs qemu-x86_64 (Debian's qemu-user; scripts/setup.sh)")

# The tiny scene's fill stopped at 0.3 ms (65,000 steps, then the compaction and the
# unloading): about 20 s under emulation, against 135 s for the whole fill.
SHORT_HM = TINY_SCENE.replace("max_time: 0.005", "max_time: 0.0003")
assert SHORT_HM != TINY_SCENE

# model: the targets `dem --version` must list, widest (the one that runs) first
MODELS = {
    "EPYC-Milan": ["avx2", "sse4", "scalar"],
    "Haswell": ["avx2", "sse4", "scalar"],
    "Westmere": ["sse4", "scalar"],
    "Nehalem": ["scalar"],  # Highway's SSE4 target also needs AES and CLMUL
    "qemu64": ["scalar"],
}


def emulated_env():
    """tool_env() without DEM_SIMD: the emulated CPU's own choice is what is tested (a suite run
    with DEM_SIMD=avx2 or scalar still restricts the native runs)."""
    env = tool_env()
    env.pop("DEM_SIMD", None)
    return env


def emulated(model, *args, timeout=300):
    return subprocess.run([QEMU, "-cpu", model, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=emulated_env())


@pytest.mark.parametrize("model", sorted(MODELS))
def test_the_widest_target_the_cpu_has_runs(dem, model):
    proc = emulated(model, dem, "--version", timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
    have = MODELS[model]
    line = f"SIMD target {have[0]} (this CPU runs {', '.join(have)})"
    assert line in proc.stdout, f"{model}: {proc.stdout!r}"


def test_a_target_the_emulated_cpu_lacks_is_refused_before_any_work(dem, tmp_path):
    scene = tmp_path / "s.yaml"
    scene.write_text(SHORT_HM)
    out = tmp_path / "r.h5"
    proc = emulated("EPYC-Milan", dem, "run", scene, "-o", out, "--quiet", "--simd", "avx512", timeout=60)
    assert proc.returncode != 0
    assert "avx512" in proc.stderr and "avx2" in proc.stderr, proc.stderr[-2000:]
    assert not out.exists() and not list(tmp_path.glob("r.h5*")), "nothing written"


def run(cmd, out, env):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    top, data, attrs = contents(out)
    attrs["/"].pop("simd_target")  # the one attribute that names the target that ran
    return top, data, attrs


@pytest.mark.parametrize("model", ["EPYC-Milan", "Westmere", "qemu64"])
@pytest.mark.parametrize("name, text", [("hertz_mindlin", SHORT_HM), ("paper_physics", PAPER_PHYSICS)],
                         ids=["hertz_mindlin", "paper_physics"])
def test_another_cpu_gives_this_machines_bits(dem, tmp_path, model, name, text):
    scene = tmp_path / f"{name}.yaml"
    scene.write_text(text)
    here = run([str(dem), "run", str(scene), "-o", str(tmp_path / "here.h5"), "--quiet"], tmp_path / "here.h5",
               tool_env())
    assert here[1], "the run wrote datasets"
    there = run([QEMU, "-cpu", model, str(dem), "run", str(scene), "-o", str(tmp_path / "there.h5"), "--quiet"],
                tmp_path / "there.h5", emulated_env())
    assert_same_run(there, here, f"{name}: emulated {model} ({MODELS[model][0]}) against this machine")
