"""More threads never cost time: a scene with too few particles per thread takes fewer threads
(at least 1,000 particles per thread; DEM_PARTICLES_PER_THREAD sets the number, 0 takes all),
and the run file records both the requested and the used count."""
import subprocess

import h5py

from conftest import tool_env
from test_solver_cli import FAST_SCENE


def run(dem, tmp_path, per_thread, name):
    scene = tmp_path / "s.yaml"
    scene.write_text(FAST_SCENE)
    out = tmp_path / f"{name}.h5"
    env = tool_env()
    env["DEM_PARTICLES_PER_THREAD"] = per_thread
    proc = subprocess.run([str(dem), "run", str(scene), "-o", str(out), "--threads", "2", "--quiet"],
                          capture_output=True, text=True, timeout=120, env=env)
    return proc, out


def test_a_small_scene_takes_one_thread_and_says_so(dem, tmp_path):
    proc, out = run(dem, tmp_path, "", "default")  # the default: 1,000 particles per thread
    assert proc.returncode == 0, proc.stderr
    assert "60 particles, 1 threads" in proc.stdout, proc.stdout
    with h5py.File(out, "r") as f:
        assert f.attrs["threads"] == 2 and f.attrs["threads_used"] == 1
    proc, out = run(dem, tmp_path, "0", "all")
    assert proc.returncode == 0, proc.stderr
    with h5py.File(out, "r") as f:
        assert f.attrs["threads"] == 2 and f.attrs["threads_used"] == 2
    proc, out = run(dem, tmp_path, "30", "thirty")  # 60 particles, 30 per thread: both threads
    with h5py.File(out, "r") as f:
        assert f.attrs["threads_used"] == 2


def test_a_bad_particles_per_thread_is_refused_before_any_work(dem, tmp_path):
    proc, out = run(dem, tmp_path, "many", "bad")
    assert proc.returncode == 1 and "DEM_PARTICLES_PER_THREAD = 'many'" in proc.stderr, proc.stderr
    assert not out.exists()
