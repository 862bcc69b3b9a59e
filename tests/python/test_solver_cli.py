"""The `dem` command line: docs, help, exit codes, determinism, provenance, atomic output.

Scenes here are tiny (60 particles, a few thousand steps) so that the file runs in
well under a minute even on a loaded two-core machine.
"""
import re
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest

from conftest import REPO, tool_env

FAST_SCENE = """\
seed: 3
particles:
  count: 60
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.25e-3
output:
  every: 20
stages:
  - type: fill
    packing: 0.5
    gravity_scale: 1000.0
    max_time: 1.0e-5
  - type: compact
    velocity: 1.0e-3
    target_packing: 0.62
    mass_scaling: 1.0e8
    snapshot_packings: [0.55]
  - type: unload
    velocity: 1.0e-3
    mass_scaling: 1.0e8
"""

# Runs until killed: a hold of millions of steps after the compaction.
LONG_SCENE = FAST_SCENE.replace(
    "  - type: unload\n", "  - type: hold\n    steps: 50000000\n  - type: unload\n"
)

# The punch moves 78 um (more than a particle diameter) per step.
UNSTABLE_SCENE = FAST_SCENE.replace(
    "velocity: 1.0e-3\n    target_packing", "velocity: 1.0\n    target_packing"
)

# Attributes that legitimately differ between two runs of the same scene.
WALL_CLOCK_ATTRS = {"wall_time_s", "cpu_time_s", "threads", "threads_used", "started", "finished",
                    "command_line"}
GROUP_WALL_CLOCK_ATTRS = {"wall_time_s", "particle_steps_per_s"}


def is_wall_clock(name, top=False):
    """Attributes that measure time (or the thread count), not the simulation: left out of
    bit-for-bit comparisons. time_<kernel>_s: where a stage's wall time went."""
    if name in (WALL_CLOCK_ATTRS if top else GROUP_WALL_CLOCK_ATTRS):
        return True
    return name.startswith("time_") and name.endswith("_s")


def run_dem(dem, *args, timeout=120):
    return subprocess.run(
        [str(dem), *map(str, args)], capture_output=True, text=True, timeout=timeout, env=tool_env()
    )


def write_scene(directory, text, name="scene.yaml"):
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    path.write_text(text)
    return path


def dem_run(dem, directory, text, *extra, out_name="out.h5"):
    scene = write_scene(directory, text)
    out = directory / out_name
    proc = run_dem(dem, "run", scene, "-o", out, "--quiet", *extra)
    return proc, scene, out


def leftovers(directory, keep=("scene.yaml",)):
    return sorted(p.name for p in directory.iterdir() if p.name not in keep)


def finished(*runs):
    """The files a completed run NAME.h5 leaves: the run file, its manifest and its XDMF."""
    out = []
    for r in runs:
        stem = r[: -len(".h5")]
        out += [r, stem + ".manifest.json", stem + ".xmf"]
    return sorted(out)


def attr_text(value):
    return value.decode() if isinstance(value, (bytes, np.bytes_)) else str(value)


def raw(value):
    """Dtype, shape and bytes: a bitwise comparison that also holds for NaN."""
    a = np.asarray(value)
    return a.dtype.str, a.shape, a.tobytes()


def contents(path):
    """Every dataset and every attribute of a run file, wall-clock attributes left out."""
    data, attrs = {}, {}
    with h5py.File(path, "r") as f:
        attrs["/"] = {k: raw(v) for k, v in f.attrs.items() if not is_wall_clock(k, top=True)}
        top = set(f.keys())

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data[name] = raw(obj[()])
            else:
                attrs[name] = {
                    k: raw(v) for k, v in obj.attrs.items() if not is_wall_clock(k)
                }

        f.visititems(visit)
    return top, data, attrs


def assert_same_run(a, b, what):
    """a and b: contents() of two run files; the same groups, and every dataset and attribute
    equal to the bit."""
    (top_a, data_a, attrs_a), (top_b, data_b, attrs_b) = a, b
    assert top_a == top_b, f"{what}: top-level groups differ: {sorted(top_a ^ top_b)}"
    assert sorted(data_a) == sorted(data_b), f"{what}: datasets differ in name: {sorted(set(data_a) ^ set(data_b))}"
    differ = [k for k in data_a if data_a[k] != data_b[k]]
    assert not differ, f"{what}: datasets differ: {differ}"
    assert sorted(attrs_a) == sorted(attrs_b), f"{what}: attribute groups differ: {sorted(set(attrs_a) ^ set(attrs_b))}"
    differ = [g for g in attrs_a if attrs_a[g] != attrs_b[g]]
    assert not differ, f"{what}: attributes differ in {differ}"


# ---- documentation and help ----------------------------------------------------------


def test_keys_output_equals_docs(dem):
    proc = subprocess.run([str(dem), "keys"], capture_output=True, timeout=30, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    docs = (REPO / "docs" / "scene-keys.md").read_bytes()
    assert proc.stdout == docs, (
        "docs/scene-keys.md is out of date: regenerate it with `build/dem keys > docs/scene-keys.md`"
    )


def test_keys_cover_every_section(dem):
    out = run_dem(dem, "keys").stdout
    for section in ["(top level)", "particles", "die", "walls", "contact", "time_step", "neighbor",
                    "output", "stage", "stage.fill", "stage.compact", "stage.unload", "stage.hold"]:
        assert f"## `{section}`" in out, section
    for key in ["friction_particle", "poisson_ratio", "target_packing", "snapshot_packings",
                "from_file", "mass_scaling"]:
        assert f"| `{key}` |" in out, key


def test_help(dem):
    top = run_dem(dem, "--help")
    assert top.returncode == 0, top.stderr
    for word in ["run", "check", "keys", "Exit codes"]:
        assert word in top.stdout, word
    sub = run_dem(dem, "run", "--help")
    assert sub.returncode == 0, sub.stderr
    for opt in ["-o,--output", "--threads", "--quiet", "--seed", "scene"]:
        assert opt in sub.stdout, opt
    chk = run_dem(dem, "check", "--help")
    assert chk.returncode == 0 and "scene" in chk.stdout


def test_usage_errors_exit_1(dem, tmp_path):
    """Documented: exit code 1 for usage errors (CLI11's own codes are 105/106...)."""
    scene = write_scene(tmp_path, FAST_SCENE)
    for args in (["run", scene], ["run", scene, "-o", tmp_path / "x.h5", "--threads", "0"],
                 ["frobnicate"], []):
        proc = run_dem(dem, *args)
        assert proc.returncode == 1, f"dem {' '.join(map(str, args))}: exit {proc.returncode}"
    assert not (tmp_path / "x.h5").exists()


def test_unreadable_scene_file_exits_1(dem, tmp_path):
    """Documented: 1 for an I/O error, 2 for an invalid scene. A scene file that cannot
    be read is an I/O error."""
    proc = run_dem(dem, "run", tmp_path / "absent.yaml", "-o", tmp_path / "x.h5")
    assert "absent.yaml" in proc.stderr
    assert proc.returncode == 1, f"exit {proc.returncode}: {proc.stderr}"
    assert not (tmp_path / "x.h5").exists()


def test_unwritable_output_exits_1(dem, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    scene = write_scene(tmp_path, FAST_SCENE)
    proc = run_dem(dem, "run", scene, "-o", blocker / "out.h5", "--quiet")
    assert proc.returncode == 1, proc.stderr
    assert "error" in proc.stderr


# ---- invalid scenes ----------------------------------------------------------------------

INVALID = [
    ("poisson_ratio: 0.29", "poisson_ratio: 0.6", ["particles.poisson_ratio", "'0.6'", "-1 < value < 0.5"]),
    ("  density: 5170.0", "  densty: 5170.0",
     ["unknown key 'particles.densty'", "did you mean 'density'", "missing required key 'particles.density'"]),
    ("output:\n", "time_step:\n  fraction: 1.5\noutput:\n", ["time_step.fraction", "'1.5'", "0 < value <= 1"]),
    ("    target_packing: 0.62\n", "", ["stages[1]", "target_packing or target_pressure"]),
    ("packing: 0.5", "packing: [0.5]", ["stages[0].packing", "is not a number"]),
]


@pytest.mark.parametrize("old,new,expect", INVALID, ids=[e[2][0] for e in INVALID])
def test_invalid_scene_exits_2_and_writes_nothing(dem, tmp_path, old, new, expect):
    assert old in FAST_SCENE
    text = FAST_SCENE.replace(old, new, 1)
    proc, scene, out = dem_run(dem, tmp_path, text)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    for part in expect:
        assert part in proc.stderr, (part, proc.stderr)
    assert not out.exists()
    assert leftovers(tmp_path) == []
    chk = run_dem(dem, "check", scene)
    assert chk.returncode == 2
    assert expect[0] in chk.stderr


def test_check_valid_scene(dem, tmp_path):
    scene = write_scene(tmp_path, FAST_SCENE)
    proc = run_dem(dem, "check", scene)
    assert proc.returncode == 0, proc.stderr
    assert "scene ok" in proc.stdout
    for name in ["fill", "compact", "unload"]:
        assert re.search(rf"^{name}\s+mass_scaling", proc.stdout, re.M), proc.stdout
    assert leftovers(tmp_path) == []


# ---- determinism and provenance -------------------------------------------------------------


@pytest.fixture(scope="module")
def runs(dem, tmp_path_factory):
    """The fast scene from one scene file (its path is recorded), three runs."""
    base = tmp_path_factory.mktemp("cli_runs")
    scene = write_scene(base, FAST_SCENE)
    made = {}
    for key, extra in {
        "t1": ["--threads", "1", "--seed", "11"],
        "t2": ["--threads", "2", "--seed", "11"],
        "seed12": ["--threads", "1", "--seed", "12"],
    }.items():
        out = base / f"{key}.h5"
        t0 = time.monotonic()
        proc = run_dem(dem, "run", scene, "-o", out, "--quiet", *extra)
        assert proc.returncode == 0, f"{key}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
        made[key] = {"dir": base, "scene": scene, "out": out, "proc": proc, "wall": time.monotonic() - t0}
    return made


def test_one_and_two_threads_bit_identical(runs):
    one, two = contents(runs["t1"]["out"]), contents(runs["t2"]["out"])
    top1, data1, _ = one
    assert top1 == {"timeseries", "snapshots", "contacts"}
    # the file is not trivially empty: stages, snapshots and their contacts
    for name in ["timeseries/fill/time", "timeseries/compact/packing", "timeseries/unload/force_top",
                 "snapshots/compact_0.550/position", "snapshots/compact_end/force",
                 "contacts/compact_end/fn", "contacts/compact_0.550/i"]:
        assert name in data1, name
    assert np.frombuffer(data1["contacts/compact_end/fn"][2]).size > 10
    assert_same_run(one, two, "--threads 1 against 2")


def test_different_seed_gives_different_positions(runs):
    with h5py.File(runs["t1"]["out"]) as a, h5py.File(runs["seed12"]["out"]) as b:
        xa = a["snapshots/fill_end/position"][()]
        xb = b["snapshots/fill_end/position"][()]
        assert xa.shape == xb.shape == (60, 3)
        assert not np.array_equal(xa, xb)
        assert not np.array_equal(a["snapshots/fill_end/radius"][()], b["snapshots/fill_end/radius"][()])
        assert a.attrs["seed"] == 11 and b.attrs["seed"] == 12


def test_provenance_attributes(runs):
    for key, threads, seed in [("t1", 1, 11), ("t2", 2, 11)]:
        r = runs[key]
        with h5py.File(r["out"]) as f:
            a = f.attrs
            for name in ["scene", "git_revision", "compiler", "threads", "seed", "wall_time_s"]:
                assert name in a, name
            assert attr_text(a["scene"]) == r["scene"].read_text()
            assert attr_text(a["git_revision"]).strip()
            assert attr_text(a["compiler"]).strip()
            assert float(a["threads"]) == threads
            assert float(a["seed"]) == seed
            assert 0 < float(a["wall_time_s"]) < r["wall"] + 1
            assert "run" in attr_text(a["command_line"])
            assert attr_text(a["stages"]) == "fill,compact,unload"


def test_successful_run_leaves_no_temp_files(runs, dem, tmp_path):
    assert leftovers(runs["t1"]["dir"]) == finished(*(f"{key}.h5" for key in runs))
    # over an existing file: replaced, still no temp file
    out = tmp_path / "out.h5"
    out.write_bytes(b"old contents")
    proc, _, _ = dem_run(dem, tmp_path, FAST_SCENE)
    assert proc.returncode == 0, proc.stderr
    assert h5py.is_hdf5(out)
    assert leftovers(tmp_path) == finished("out.h5")


# ---- atomic output -------------------------------------------------------------------------


def kill_mid_run(dem, directory, before=None):
    scene = write_scene(directory, LONG_SCENE)
    out = directory / "out.h5"
    if before is not None:
        out.write_bytes(before)
    proc = subprocess.Popen(
        [str(dem), "run", str(scene), "-o", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=tool_env(),
    )
    try:
        time.sleep(1.5)
        assert proc.poll() is None, "the long run ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return out, proc.pid


def test_killed_run_leaves_no_output(dem, tmp_path):
    out, pid = kill_mid_run(dem, tmp_path)
    assert not out.exists()
    # a temp file may remain, but only under its temporary name
    for name in leftovers(tmp_path):
        assert name == f".out.h5.tmp-{pid}", name


def test_killed_run_keeps_previous_output(dem, tmp_path):
    out, pid = kill_mid_run(dem, tmp_path, before=b"previous run")
    assert out.read_bytes() == b"previous run"
    for name in leftovers(tmp_path, keep=("scene.yaml", "out.h5")):
        assert name == f".out.h5.tmp-{pid}", name


# ---- numerical instability ------------------------------------------------------------------


def test_instability_exits_3_without_output(dem, tmp_path):
    proc, _, out = dem_run(dem, tmp_path, UNSTABLE_SCENE)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    err = proc.stderr
    assert "no output written" in err
    assert re.search(r"particle id \d+", err), err
    assert re.search(r"at step \d+", err), err
    assert re.search(r"moved [0-9.e+-]+ m in one step", err), err
    assert re.search(r"\|v\| = [0-9.e+-]+ m/s", err), err
    assert not out.exists()
    assert leftovers(tmp_path) == []
