import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DEM = REPO / "build" / "dem"
sys.path.insert(0, str(REPO / "figures"))


@pytest.fixture(autouse=True)
def _close_figures():
    """The figure tests build figures and keep them: close them after each test (matplotlib
    warns past 20 open figures, and each holds its memory until the session ends)."""
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


# Small enough to run in seconds, large enough for a few layers in the die and for the
# compaction to pass the packings of stages A and B.
TINY_SCENE = """\
seed: 7
particles:
  count: 180
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.3e-3
contact:
  normal: hertz
  restitution: 1.0
  tangential: mindlin_deresiewicz
  friction_particle: 0.3
  friction_wall: 0.1
gravity: 9.81
time_step:
  fraction: 0.2
neighbor:
  skin: 12.5e-6
output:
  every: 50
stages:
  - type: fill
    packing: 0.3
    gravity_scale: 1000.0
    local_damping: 0.7
    ke_ratio: 1.0e-3
    max_time: 0.005
  - type: compact
    velocity: 5.0e-4
    target_packing: 0.702
    mass_scaling: 1.0e8
    snapshot_packings: [0.525, 0.648]
  - type: unload
    velocity: 5.0e-4
"""
TINY_TARGET = 0.702

# The tiny scene through all four stages of the study: plastic contacts (so that the compact
# keeps its shape), unloading, removal of the die, a damped relaxation (10,000 steps: 3,000 left
# particles moving at 0.15 m/s when bonded), bonding (radius reading
# min_radius, so that a few bonds break before the peak, near 8 % strain) and unconfined compression.
TINY_BONDED_SCENE = (
    TINY_SCENE.replace("  normal: hertz\n", "  normal: thornton_ning\n  yield_pressure: 300.0e6\n")
    .replace("stages:\n", "bonds:\n  model: parallel\n  radius_reading: min_radius\nstages:\n")
    + """\
  - type: relax
    steps: 10000
    local_damping: 0.7
  - type: bond
  - type: compress
    velocity: 0.2
    final_strain: 0.1
    snapshot_strains: [0.011, 0.0251, 0.0456]
"""
)
TINY_BONDED_STRAINS = [0.011, 0.0251, 0.0456]


def tool_env():
    """Environment for subprocesses: Debian's python3 first, as .ci/run sets it."""
    env = dict(os.environ)
    env["PATH"] = "/usr/bin:" + env.get("PATH", "")
    # The tiny test scenes would otherwise run on one thread whatever --threads says: the tests
    # of thread-count determinism need the threads they ask for.
    env["DEM_PARTICLES_PER_THREAD"] = "0"
    return env


@pytest.fixture(scope="session")
def dem():
    if not DEM.is_file():
        pytest.fail(f"{DEM} is missing: build it first (scripts/test.sh does)")
    return DEM


def _run_scene(dem, tmp_path_factory, text, name):
    d = tmp_path_factory.mktemp(name) / "case1"
    d.mkdir()
    scene = d / "scene.yaml"
    scene.write_text(text)
    out = d / "run.h5"
    # One thread: same result, and on a loaded 2-core machine 2 OpenMP threads ran this scene in
    # 162 s instead of 5 s (spinning threads without a free core).
    proc = subprocess.run(
        [str(dem), "run", str(scene), "-o", str(out), "--threads", "1", "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
        env=tool_env(),
    )
    assert proc.returncode == 0, f"dem run failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    assert out.is_file() and out.stat().st_size > 0
    return out


@pytest.fixture(scope="session")
def tiny_run(dem, tmp_path_factory):
    """A real run file of the tiny scene (fill, compact, unload), made once per session."""
    return _run_scene(dem, tmp_path_factory, TINY_SCENE, "tiny")


@pytest.fixture(scope="session")
def tiny_bonded_run(dem, tmp_path_factory):
    """A real run file of the tiny scene through bonding and unconfined compression."""
    return _run_scene(dem, tmp_path_factory, TINY_BONDED_SCENE, "tiny_bonded")
