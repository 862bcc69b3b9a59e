"""Checkpoints and `dem run --resume`: a run killed at any moment and resumed (once or several
times, from any stage, with another thread count) ends in the bits of the uninterrupted run; a
kill during a checkpoint write never leaves a damaged checkpoint; a checkpoint from another scene
or solver build, or a damaged one, is refused (exit 4) and kept; a finished run removes its
checkpoint.

Equal bits means every dataset and every attribute, except the wall-clock attributes and the
resume provenance of the root (resumed, resumed_from, resumed_stage, resumed_at_step,
checkpoints_written), which are checked for what they must say: `resumed` counts the resumes
behind the state that the run finished from, `checkpoints_written` the checkpoints that the
finishing process wrote itself.

The scenes are the 60-particle ones of test_solver_cli.py and test_bonds_cli.py; runs are
single-threaded except the resume whose point is a second thread.
"""
import ctypes
import os
import random
import select
import signal
import struct
import subprocess
import time
import zlib
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import tool_env
from test_bonds_cli import BONDED
from test_solver_cli import FAST_SCENE, attr_text, contents, run_dem, write_scene

CKPT_200 = "checkpoint:\n  every_steps: 200\n"
# The bonded scene (fill, compact, unload, relax, bond, compress with bond breaks), a
# checkpoint every 200 steps (about 140 in the run).
BONDED_CKPT = BONDED + CKPT_200
FAST_CKPT = FAST_SCENE + CKPT_200

# The fast scene shortened to ~730 steps, a checkpoint after every step: most of the run's wall
# time is spent writing checkpoints.
EVERY_STEP = (
    FAST_SCENE.replace("max_time: 1.0e-5", "max_time: 2.0e-6")
    .replace("velocity: 1.0e-3\n    target_packing", "velocity: 1.0e-2\n    target_packing")
    .replace("snapshot_packings: [0.55]", "snapshot_packings: [0.4]")
    .replace("  - type: unload\n    velocity: 1.0e-3", "  - type: unload\n    velocity: 1.0e-2")
    + "checkpoint:\n  every_steps: 1\n"
)

# The bonded scene compressed to 1.25 % strain only (a bond break at 1.16 % remains): short
# enough for a two-thread resume from the end of the relaxation on a loaded machine.
BONDED_SHORT = (
    BONDED.replace("final_strain: 0.1\n", "final_strain: 0.0125\n")
    .replace("snapshot_strains: [0.02, 0.05]", "snapshot_strains: [0.005]")
    + CKPT_200
)

PROVENANCE = {"resumed", "resumed_from", "resumed_stage", "resumed_at_step", "checkpoints_written"}
CKPT_ATTRS = {"format", "solver_build", "scene", "stage", "step", "time", "written",
              "state_bytes", "state_crc32"}
TEXT_ATTRS = {"format", "solver_build", "scene", "stage", "written", "state_crc32"}


def ckpt_of(out):
    return Path(str(out) + ".ckpt.h5")


def read_checkpoint(path):
    """The attributes of a checkpoint, after checking that the file is a whole checkpoint:
    every attribute there, the state `state_bytes` bytes long with CRC-32 `state_crc32`."""
    with h5py.File(path, "r") as f:
        assert set(f.attrs) >= CKPT_ATTRS, sorted(f.attrs)
        a = {k: attr_text(v) if k in TEXT_ATTRS else float(v) for k, v in f.attrs.items()}
        state = f["state"][()]
    assert state.dtype == np.uint8 and state.ndim == 1
    assert state.size == a["state_bytes"], (state.size, a["state_bytes"])
    assert f"{zlib.crc32(state.tobytes()):08x}" == a["state_crc32"], f"{path}: CRC mismatch"
    assert a["format"] == "dem checkpoint 1"
    return a


def peek_checkpoint(path):
    """The checkpoint's attributes, or None where there is none (yet) or it cannot be read."""
    try:
        with h5py.File(path, "r") as f:
            return {k: attr_text(v) if k in TEXT_ATTRS else float(v) for k, v in f.attrs.items()}
    except (OSError, KeyError):
        return None


def result(path):
    """contents() without the root's resume provenance."""
    top, data, attrs = contents(path)
    attrs["/"] = {k: v for k, v in attrs["/"].items() if k not in PROVENANCE}
    return top, data, attrs


def assert_same_result(path, ref, what):
    top, data, attrs = result(path)
    rtop, rdata, rattrs = result(ref)
    assert top == rtop, what
    assert sorted(data) == sorted(rdata), what
    differ = [name for name in rdata if data[name] != rdata[name]]
    assert not differ, f"{what}: datasets differ from the uninterrupted run: {differ}"
    assert sorted(attrs) == sorted(rattrs), what
    differ = [g for g in rattrs if attrs[g] != rattrs[g]]
    assert not differ, f"{what}: attributes differ from the uninterrupted run in {differ}: " + str(
        {g: sorted(k for k in set(attrs[g]) | set(rattrs[g])
                   if attrs[g].get(k) != rattrs[g].get(k)) for g in differ})


def debris(directory):
    """Checkpoints and temp files in a directory."""
    return sorted(p.name for p in directory.iterdir() if ".ckpt" in p.name or ".tmp-" in p.name)


def root_attrs(path):
    with h5py.File(path, "r") as f:
        return {k: attr_text(v) if isinstance(v, (bytes, np.bytes_, str)) else float(v)
                for k, v in f.attrs.items()}


def checkpoint_schedule(stage_steps, every):
    """The steps at which an uninterrupted run writes its checkpoints: after every step
    that is not the last of its stage, once `every` steps have passed since the last one."""
    steps, step, last = [], 0, 0
    for n in stage_steps:
        for k in range(1, n + 1):
            step += 1
            if k < n and step - last >= every:
                steps.append(step)
                last = step
    return steps


class CreateWatch:
    """The names of files created in a directory, through inotify: polling for a temp
    checkpoint file seldom sees it, since it lives for a small part of each write (most of
    which goes to the rename onto the checkpoint)."""

    IN_CREATE = 0x100

    def __init__(self, directory):
        self.libc = ctypes.CDLL(None, use_errno=True)
        self.fd = self.libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        assert self.fd >= 0, os.strerror(ctypes.get_errno())
        wd = self.libc.inotify_add_watch(self.fd, os.fsencode(directory), self.IN_CREATE)
        assert wd >= 0, os.strerror(ctypes.get_errno())

    def created(self, timeout):
        """Names created since the last call, waiting at most timeout s for the first one."""
        if not select.select([self.fd], [], [], timeout)[0]:
            return set()
        buf, names, off = os.read(self.fd, 1 << 16), set(), 0
        while off < len(buf):
            _, _, _, n = struct.unpack_from("iIII", buf, off)
            names.add(os.fsdecode(buf[off + 16 : off + 16 + n].rstrip(b"\0")))
            off += 16 + n
        return names

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        os.close(self.fd)


class Reference:
    """An uninterrupted run of a scene file, and what it tells of the checkpoint schedule."""

    def __init__(self, dem, directory, text, every):
        """every: the scene's checkpoint.every_steps, or None for checkpoints on wall time."""
        self.dem = dem
        self.dir = directory
        self.text = text
        self.scene = write_scene(directory, text)
        self.out = directory / "uninterrupted.h5"
        t0 = time.monotonic()
        proc = run_dem(dem, "run", self.scene, "-o", self.out, "--quiet", "--threads", 1,
                       timeout=300)
        self.wall = time.monotonic() - t0
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert not ckpt_of(self.out).exists(), "the finished run left its checkpoint"
        with h5py.File(self.out, "r") as f:
            self.stages = attr_text(f.attrs["stages"]).split(",")
            self.stage_steps = [int(f["timeseries"][s].attrs["steps"]) for s in self.stages]
        self.total_steps = sum(self.stage_steps)
        a = root_attrs(self.out)
        assert a["resumed"] == 0
        assert not {"resumed_from", "resumed_stage", "resumed_at_step"} & set(a)
        self.schedule = None if every is None else checkpoint_schedule(self.stage_steps, every)
        if self.schedule is None:
            assert a["checkpoints_written"] >= 1
        else:
            assert a["checkpoints_written"] == len(self.schedule) > 10, (
                a["checkpoints_written"], len(self.schedule))

    def stage_at(self, step):
        """The stage that a checkpoint written after `step` steps is in."""
        end = 0
        for name, n in zip(self.stages, self.stage_steps):
            end += n
            if step < end:
                return name
        raise AssertionError(f"step {step} is past the run's {self.total_steps} steps")


class Chain:
    """Runs of one scene towards one output with --resume, killed and restarted; keeps what
    the final output's provenance must say."""

    def __init__(self, ref, name):
        self.ref = ref
        self.out = ref.dir / f"{name}.h5"
        self.ckpt = ckpt_of(self.out)
        self.ckpt_resumes = None  # the resume count in the state of the present checkpoint
        self.killed = []  # pids
        self.resumed_from = []  # (stage, step) of the checkpoint of each start that resumed
        self.last_ckpt = None

    def start(self, threads=1):
        self.threads = threads
        self.before = read_checkpoint(self.ckpt) if self.ckpt.exists() else None
        if self.before is not None:
            self.check_checkpoint(self.before)
            self.resumes = self.ckpt_resumes + 1
            self.resumed_from.append((self.before["stage"], int(self.before["step"])))
        else:
            self.resumes = 0
        return subprocess.Popen(
            [str(self.ref.dem), "run", str(self.ref.scene), "-o", str(self.out), "--resume",
             "--quiet", "--threads", str(threads)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=tool_env(),
        )

    def check_checkpoint(self, a):
        assert a["scene"] == self.ref.text
        if self.ref.schedule is not None:
            assert int(a["step"]) in self.ref.schedule, f"checkpoint at step {a['step']}"
        assert a["stage"] == self.ref.stage_at(int(a["step"])), (a["stage"], a["step"])

    def end(self, proc):
        """After the process ended (killed or not): True when it completed the run."""
        try:
            _, err = proc.communicate(timeout=300)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        if proc.returncode == 0:
            return True
        assert proc.returncode == -signal.SIGKILL, f"exit {proc.returncode}: {err.decode()}"
        self.killed.append(proc.pid)
        if self.out.exists() and not self.ckpt.exists():
            return True  # killed after it had written its output and removed its checkpoint
        now = read_checkpoint(self.ckpt) if self.ckpt.exists() else None
        if self.before is not None:
            assert now is not None, "a checkpoint vanished"
        if now is not None:
            self.check_checkpoint(now)
            if self.before is None or now["step"] > self.before["step"]:
                self.ckpt_resumes = self.resumes  # the killed process wrote it
            else:
                assert now == self.before, "a checkpoint changed without moving on"
        self.last_ckpt = now
        return False

    def kill_after(self, delay):
        proc = self.start()
        time.sleep(delay)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
        return self.end(proc)

    def kill_when(self, condition):
        """Start and kill the run as soon as its checkpoint meets condition(attrs)."""
        proc = self.start()
        self.seen = []  # (stage, step) of each checkpoint that the polling saw
        while proc.poll() is None:
            a = peek_checkpoint(self.ckpt)
            if a is not None and (not self.seen or self.seen[-1] != (a["stage"], a["step"])):
                self.seen.append((a["stage"], int(a["step"])))
            if a is not None and a != self.before and condition(a):
                proc.send_signal(signal.SIGKILL)
                break
            time.sleep(0.0005)
        return self.end(proc)

    def kill_at_write(self, delay):
        """Start, and kill as the process creates its temp checkpoint file (inotify) once
        delay seconds have passed; returns (completed, whether the temp file was left)."""
        with CreateWatch(self.ckpt.parent) as watch:
            proc = self.start()
            tmp = f".{self.ckpt.name}.tmp-{proc.pid}"
            t0 = time.monotonic()
            while proc.poll() is None:
                created = watch.created(0.01)
                if time.monotonic() - t0 >= delay and tmp in created:
                    proc.send_signal(signal.SIGKILL)
                    break
        return self.end(proc), (self.ckpt.parent / tmp).exists()

    def finish(self, threads=1):
        assert self.end(self.start(threads)), "the final run was killed"
        return self.out

    def check_final(self):
        """The finished output: the uninterrupted run's bits, the right provenance, no
        checkpoint left, temp files only of killed processes."""
        ref = self.ref
        what = f"{self.out.name} (resumed from {self.resumed_from})"
        assert_same_result(self.out, ref.out, what)
        a = root_attrs(self.out)
        assert a["threads"] == self.threads
        assert a["resumed"] == self.resumes, what
        if self.before is None:
            assert not {"resumed_from", "resumed_stage", "resumed_at_step"} & set(a), what
            if self.ref.schedule is not None:
                assert a["checkpoints_written"] == len(ref.schedule), what
        else:
            assert a["resumed_from"] == str(self.ckpt), what
            assert a["resumed_stage"] == self.before["stage"], what
            assert a["resumed_at_step"] == self.before["step"], what
            if self.ref.schedule is not None:
                later = [s for s in ref.schedule if s > self.before["step"]]
                assert a["checkpoints_written"] == len(later), what
        assert not self.ckpt.exists(), "the finished run left its checkpoint"
        allowed = {f".{self.out.name}.tmp-{pid}" for pid in self.killed} | {
            f".{self.ckpt.name}.tmp-{pid}" for pid in self.killed}
        mine = {p.name for p in ref.dir.iterdir() if p.name.startswith(f".{self.out.name}")}
        assert mine <= allowed, f"temp files not of killed processes: {sorted(mine - allowed)}"


@pytest.fixture(scope="module")
def bonded_ref(dem, tmp_path_factory):
    return Reference(dem, tmp_path_factory.mktemp("ckpt_bonded"), BONDED_CKPT, 200)


def resumed_in(ref, name, stage, min_step=0, threads=1):
    """A chain killed once its checkpoint is in `stage` at step >= min_step, then resumed to
    completion (with `threads`) and checked; tried again (at most twice) where the kill came
    too late for that stage."""
    seen = []
    for attempt in range(3):
        chain = Chain(ref, f"{name}_{attempt}")
        completed = chain.kill_when(lambda a: a["stage"] == stage and a["step"] >= min_step)
        seen.append(chain.seen[-4:])
        if not completed:
            chain.finish(threads)
        chain.check_final()
        if [s for s, _ in chain.resumed_from] == [stage]:
            return chain
    raise AssertionError(f"three kills missed the {stage} stage at step >= {min_step} of "
                         f"{ref.total_steps}: resumed from {chain.resumed_from}; the last "
                         f"checkpoints seen in each try: {seen}")


# ---- kills at random moments ----------------------------------------------------------------

SEEDS = range(6)


def test_killed_anywhere_resumes_to_the_same_bits(bonded_ref):
    """SIGKILL after random delays (one to three times in a row per seed), then resume to
    completion; a kill is added for fill, compact and compress where the random ones did not
    leave a checkpoint there to resume from."""
    ref = bonded_ref
    hit = {}
    log = []
    for seed in SEEDS:
        rng = random.Random(seed)
        chain = Chain(ref, f"kill{seed}")
        delays = []
        for _ in range(rng.randint(1, 3)):
            done = chain.last_ckpt["step"] / ref.total_steps if chain.last_ckpt else 0.0
            delays.append(rng.uniform(0.02, 0.95) * ref.wall * (1 - done))
            if chain.kill_after(delays[-1]):
                break
        else:
            chain.finish()
        chain.check_final()
        for stage, _ in chain.resumed_from:
            hit[stage] = hit.get(stage, 0) + 1
        log.append(f"seed {seed}: delays {[round(d, 3) for d in delays]} s, "
                   f"resumed from {chain.resumed_from}")
    rng = random.Random(100)
    for stage in ["fill", "compact", "compress"]:
        if stage in hit:
            continue
        # at a random checkpoint of the stage, not one of its last three
        steps = [s for s in ref.schedule if ref.stage_at(s) == stage]
        target = rng.choice(steps[: max(1, len(steps) - 3)])
        chain = resumed_in(ref, f"kill_{stage}", stage, target)
        hit[stage] = 1
        log.append(f"{stage} (killed at its checkpoint at step >= {target}): "
                   f"resumed from {chain.resumed_from}")
    head = f"uninterrupted run {ref.wall:.2f} s wall; resumes per stage {hit}"
    print("\n".join(["", head] + log))
    assert {"fill", "compact", "compress"} <= set(hit)


def test_two_thread_resume_of_a_one_thread_checkpoint(dem, tmp_path):
    """Killed at the end of the relaxation with one thread, resumed with two: bonding, the
    compression and a bond break run on two threads, to the bits of the one-thread run."""
    ref = Reference(dem, tmp_path, BONDED_SHORT, 200)
    relax_end = sum(ref.stage_steps[: ref.stages.index("relax") + 1])
    late = [s for s in ref.schedule if s < relax_end][-5]
    chain = resumed_in(ref, "resumed_t2", "relax", late, threads=2)
    with h5py.File(chain.out, "r") as f:
        breaks = f["bonds/breaks/step"][()]
    assert (breaks > chain.resumed_from[0][1]).any(), "no bond broke after the resume"


def test_wall_time_checkpoints_resume_to_the_same_bits(dem, tmp_path):
    """checkpoint.every_seconds: checkpoints at steps that depend on the wall clock, the same
    bits after a kill late in the compression (past the peak stress)."""
    every = 0.01
    ref = Reference(dem, tmp_path, BONDED + f"checkpoint:\n  every_seconds: {every}\n", None)
    # The kill window: the last 8,000 steps, or more on a CPU fast enough to run them in under
    # ten checkpoint intervals (the run's mean rate; no further back than the compression's
    # first quarter), so that checkpoints fall into it whatever the machine.
    compress_steps = ref.stage_steps[ref.stages.index("compress")]
    window = max(8000, int(10 * every * ref.total_steps / ref.wall))
    window = min(window, (3 * compress_steps) // 4)
    resumed_in(ref, "timed", "compress", ref.total_steps - window)


# ---- kills during checkpoint writes -----------------------------------------------------------


def test_kill_during_checkpoint_writes_leaves_a_valid_checkpoint(dem, tmp_path):
    """A checkpoint after every step, kills at random moments: half of them after a random
    delay, half as the process creates its temp checkpoint file after a random delay (inside
    a write; a plain kill lands mostly in the rename onto the checkpoint, which completes
    before the process dies and leaves no temp file). The checkpoint on disk is whole after
    every kill (read_checkpoint checks its CRC), the temp files that the kills leave do not
    disturb the next resume, and the result has the uninterrupted run's bits."""
    ref = Reference(dem, tmp_path, EVERY_STEP, 1)
    assert ref.wall > 0.2, "the run is too short to be killed in it several times"
    # a stale temp file under another process's name, as a kill leaves it
    stale = tmp_path / ".killed.h5.ckpt.h5.tmp-1"
    stale.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(100))
    chain = Chain(ref, "killed")
    chain.killed.append(1)
    rng = random.Random(1)
    steps, in_write = [], []
    finished = False
    for k in range(8):
        delay = rng.uniform(0.03, 0.1) * ref.wall + 0.05
        if k % 2:
            finished, left = chain.kill_at_write(delay)
            in_write.append(left)
        else:
            finished = chain.kill_after(delay)
        if finished:
            break
        if chain.last_ckpt is not None:
            steps.append(int(chain.last_ckpt["step"]))
    temps = sorted(p.name for p in tmp_path.iterdir() if ".ckpt.h5.tmp-" in p.name)
    if not finished:
        chain.finish()
    chain.check_final()
    print(f"\ncheckpoint steps after each kill {steps}; kills at a write that left its temp "
          f"file {in_write}; temp files {temps}")
    assert len(steps) >= 4 and steps == sorted(steps) and len(set(steps)) >= 3, steps
    assert any(in_write), "no kill landed inside a checkpoint write"
    assert len(temps) >= 1 + sum(in_write), temps


# ---- refusals ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bonded_checkpoint(dem, tmp_path_factory):
    """A checkpoint of the bonded scene (the run killed after its first few checkpoints)."""
    d = tmp_path_factory.mktemp("ckpt_refusal_source")
    scene = write_scene(d, BONDED_CKPT)
    out = d / "run.h5"
    proc = subprocess.Popen(
        [str(dem), "run", str(scene), "-o", str(out), "--quiet", "--threads", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=tool_env(),
    )
    try:
        while proc.poll() is None:
            a = peek_checkpoint(ckpt_of(out))
            if a is not None and a["step"] >= 600:
                proc.send_signal(signal.SIGKILL)
                break
            time.sleep(0.0005)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    read_checkpoint(ckpt_of(out))
    return ckpt_of(out).read_bytes()


def set_attr(path, name, value):
    """Rewrite a string attribute as the solver writes them (fixed-length)."""
    with h5py.File(path, "r+") as f:
        del f.attrs[name]
        f.attrs.create(name, np.bytes_(value.encode()))


def flip_state(path):
    with h5py.File(path, "r+") as f:
        ds = f["state"]
        state = ds[()]
        state[len(state) // 2 :: 997] ^= 0xFF
        ds[...] = state


def damage(case, scene, ckpt):
    if case == "edited_scene":
        text = scene.read_text()
        assert "final_strain: 0.1\n" in text
        scene.write_text(text.replace("final_strain: 0.1\n", "final_strain: 0.08\n"))
    elif case == "flipped_state":
        flip_state(ckpt)
    elif case == "truncated":
        data = ckpt.read_bytes()
        ckpt.write_bytes(data[: len(data) // 2])
    elif case == "not_hdf5":
        ckpt.write_text("this is not a checkpoint\n" * 40)
    elif case == "other_build":
        set_attr(ckpt, "solver_build", "0.0.9 0123456789ab GNU 12.2.0 [-O0]")
    elif case == "other_format":
        set_attr(ckpt, "format", "dem checkpoint 0")


REFUSALS = {
    "edited_scene": "made from another scene",
    "flipped_state": "checksum mismatch",
    "truncated": "corrupt or truncated",
    "not_hdf5": "corrupt or truncated",
    "other_build": "written by another solver build",
    "other_format": "not a checkpoint of this solver",
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_refused_checkpoint_exits_4_and_is_kept(dem, tmp_path, bonded_checkpoint, case):
    scene = write_scene(tmp_path, BONDED_CKPT)
    out = tmp_path / "out.h5"
    ckpt = ckpt_of(out)
    ckpt.write_bytes(bonded_checkpoint)
    damage(case, scene, ckpt)
    if case in ("flipped_state", "other_build", "other_format"):
        with h5py.File(ckpt, "r") as f:  # the damage is the only one
            assert attr_text(f.attrs["scene"]) == BONDED_CKPT
            assert f["state"].size == f.attrs["state_bytes"]
    damaged = ckpt.read_bytes()
    assert damaged != bonded_checkpoint or case == "edited_scene"
    proc = run_dem(dem, "run", scene, "-o", out, "--resume", "--quiet", "--threads", 1)
    assert proc.returncode == 4, f"exit {proc.returncode}: {proc.stdout}{proc.stderr}"
    assert "checkpoint refused" in proc.stderr and str(ckpt) in proc.stderr, proc.stderr
    assert REFUSALS[case] in proc.stderr, proc.stderr
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([scene.name, ckpt.name])
    assert ckpt.read_bytes() == damaged, "the refused checkpoint was changed"


def test_intact_copy_of_the_refusal_checkpoint_resumes(dem, tmp_path, bonded_checkpoint):
    """The control of the refusals: the same checkpoint, undamaged, is resumed."""
    scene = write_scene(tmp_path, BONDED_CKPT)
    out = tmp_path / "out.h5"
    ckpt_of(out).write_bytes(bonded_checkpoint)
    stage = read_checkpoint(ckpt_of(out))["stage"]
    proc = run_dem(dem, "run", scene, "-o", out, "--resume", "--quiet", "--threads", 1)
    assert proc.returncode == 0, proc.stderr
    a = root_attrs(out)
    assert a["resumed"] == 1 and a["resumed_stage"] == stage, a
    assert debris(tmp_path) == []


# ---- resume without a checkpoint, clean finish ----------------------------------------------


def test_resume_without_checkpoint_starts_fresh(dem, tmp_path):
    scene = write_scene(tmp_path, FAST_CKPT)
    plain, fresh, custom = tmp_path / "plain.h5", tmp_path / "fresh.h5", tmp_path / "custom.h5"
    elsewhere = tmp_path / "ckpts"
    elsewhere.mkdir()
    for out, extra in [(plain, []), (fresh, ["--resume"]),
                       (custom, ["--resume", "--checkpoint", elsewhere / "c.h5"])]:
        proc = run_dem(dem, "run", scene, "-o", out, "--quiet", "--threads", 1, *extra)
        assert proc.returncode == 0, proc.stderr
    a = root_attrs(plain)
    with h5py.File(plain, "r") as f:
        stage_steps = [int(f["timeseries"][st].attrs["steps"])
                       for st in attr_text(f.attrs["stages"]).split(",")]
    assert len(checkpoint_schedule(stage_steps, 200)) > 10  # a checkpoint every 200 steps
    assert a["resumed"] == 0 and a["checkpoints_written"] == len(checkpoint_schedule(stage_steps, 200))
    for out in (fresh, custom):
        assert contents(out) == contents(plain), f"{out.name} differs from the plain run"
    assert not {"resumed_from", "resumed_stage", "resumed_at_step"} & set(a)
    # every run wrote checkpoints, and each removed its own when it finished
    assert debris(tmp_path) == []
    assert list(elsewhere.iterdir()) == []


def test_resume_needs_a_checkpoint_path(dem, tmp_path):
    scene = write_scene(tmp_path, FAST_SCENE)
    proc = run_dem(dem, "run", scene, "-o", tmp_path / "out.h5", "--resume", "--quiet")
    assert proc.returncode == 1, proc.stderr
    assert "--resume needs a checkpoint" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


# ---- stop signals ---------------------------------------------------------------------------


def stopped_by(dem, scene, out, sig, delay):
    """Start a run, send `sig` after `delay` s; returns the finished process and its stderr."""
    proc = subprocess.Popen(
        [str(dem), "run", str(scene), "-o", str(out), "--resume", "--quiet", "--threads", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=tool_env())
    time.sleep(delay)
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    return proc, err.decode()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_stop_signal_checkpoints_at_that_step_and_resumes_to_the_same_bits(bonded_ref, sig):
    """SIGTERM or SIGINT mid-run: the run stops at the end of its step with exit 128 + signal,
    names the checkpoint it wrote there (a step off the every-200 schedule, in general), leaves
    no output; --resume goes on from that step to the uninterrupted run's bits."""
    ref = bonded_ref
    out = ref.dir / f"stopped_{sig.name}.h5"
    proc, err = stopped_by(ref.dem, ref.scene, out, sig, 0.4 * ref.wall)
    assert proc.returncode == 128 + sig, f"exit {proc.returncode}: {err}"
    assert f"stopped by signal {int(sig)} at step " in err and "rerun with --resume" in err, err
    assert str(ckpt_of(out)) in err, err
    assert not out.exists(), "a stopped run wrote its output"
    a = read_checkpoint(ckpt_of(out))
    step = int(a["step"])
    assert f"at step {step} (stage {a['stage']}," in err, (err, a)
    assert 0 < step < ref.total_steps and a["stage"] == ref.stage_at(step - 1), a
    done = run_dem(ref.dem, "run", ref.scene, "-o", out, "--resume", "--quiet", "--threads", 1,
                   timeout=300)
    assert done.returncode == 0, done.stderr
    assert_same_result(out, ref.out, f"{out.name} (stopped at step {step})")
    b = root_attrs(out)
    assert b["resumed"] == 1 and b["resumed_at_step"] == step, b
    assert not ckpt_of(out).exists()


def test_stop_signal_without_checkpoint_says_it_starts_over(bonded_ref, tmp_path):
    """No checkpoint configured: SIGTERM stops the run (exit 143), says a rerun starts over,
    leaves neither output nor checkpoint. The bonded scene without its checkpoint key and with a
    relaxation of millions of steps (so that it cannot end before the signal on a loaded
    machine), signalled at 40 % of the checkpointed run's wall time."""
    assert "    steps: 2000\n" in BONDED
    scene = write_scene(tmp_path, BONDED.replace("    steps: 2000\n", "    steps: 50000000\n"))
    out = tmp_path / "plain.h5"
    proc = subprocess.Popen([str(bonded_ref.dem), "run", str(scene), "-o", str(out), "--quiet",
                             "--threads", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=tool_env())
    time.sleep(0.4 * bonded_ref.wall)
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    err = err.decode()
    assert proc.returncode == 143, f"exit {proc.returncode}: {err}"
    assert "no checkpoint" in err and "starts over" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]
