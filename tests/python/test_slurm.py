"""The SLURM profile (profiles/slurm) on a single-node SLURM cluster on localhost.

The fixture starts munged (as the munge user), slurmctld and slurmd with a slurm.conf of its own,
every state, spool, pid and log file in a temporary directory, and stops them by the PIDs in
their pid files afterwards. The test runs the smoke pipeline through the profile and checks,
from the controller's job-completion records (jobcomp/filetxt), that every job Snakemake ran
was a SLURM job that completed, with the rule's threads as its CPUs and the profile's wall time
and memory.
"""

import os
import pwd
import re
import shutil
import signal
import socket
import stat
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
import yaml

from test_pipeline import SMALL_STUDIES
from conftest import REPO, tool_env

SEARCH_PATH = "/usr/sbin:/usr/bin:/sbin:/bin:" + os.environ.get("PATH", "")
BINARIES = ["munged", "slurmctld", "slurmd", "sbatch", "srun", "sinfo", "squeue", "scancel"]
BIN = {name: shutil.which(name, path=SEARCH_PATH) for name in BINARIES}
MISSING = sorted(name for name, path in BIN.items() if path is None)

pytestmark = pytest.mark.skipif(
    bool(MISSING),
    reason=f"SLURM/munge binaries not installed ({', '.join(MISSING)}): scripts/setup.sh installs them",
)

START_TIMEOUT_S = 60
STOP_TIMEOUT_S = 15
PIPELINE_TIMEOUT_S = 1800   # room for a rebuild of the solver inside a SLURM job

# The smoke profile runs every job on 1 thread (and Snakemake 7.21's --set-threads changes only
# rules that declare `threads:`), so a one-rule workflow next to it shows that a rule's
# threads become the job's CPUs. It runs at the same time as the pipeline.
TWO_THREAD_SNAKEFILE = """\
rule two_threads:
    output:
        "cpus.txt",
    threads: 2
    shell:
        "echo {threads} $SLURM_CPUS_PER_TASK > {output}"
"""


def _free_ports(n):
    """n distinct TCP ports that nothing listens on (the cluster must not meet another one)."""
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _alive(pid):
    """True while pid is a process that has not exited (a zombie counts as exited)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return fields[0] not in ("Z", "X")


def _read_pid(path):
    try:
        return int(path.read_text().split()[0])
    except (FileNotFoundError, ValueError, IndexError):
        return None


def _processes_with_env(key, value):
    """PIDs of the processes whose environment holds key=value."""
    needle = f"{key}={value}".encode()
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / "environ").read_bytes()
        except OSError:
            continue
        if needle in environ.split(b"\0") and _alive(int(entry.name)):
            pids.append(int(entry.name))
    return pids


def _tail(path, n=40):
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except FileNotFoundError:
        return f"--- {path}: missing\n"
    return f"--- {path} (last {n} lines)\n" + "\n".join(lines[-n:]) + "\n"


class Cluster:
    def __init__(self, root):
        self.root = root
        self.conf = root / "slurm.conf"
        self.munge_dir = root / "munge"
        self.socket = self.munge_dir / "munge.sock"
        self.jobcomp = root / "jobcomp.txt"
        self.node = None   # slurmd's name for this host; set by write_conf
        self.pid_files = {   # stopped in this order
            "slurmd": root / "slurmd.pid",
            "slurmctld": root / "slurmctld.pid",
            "munged": self.munge_dir / "munged.pid",
        }
        self.logs = [root / "slurmctld.log", root / "slurmd.log", self.munge_dir / "munged.log"]
        env = {k: v for k, v in tool_env().items()
               if not k.startswith(("SLURM_", "SBATCH_", "SALLOC_", "SRUN_"))}
        env["SLURM_CONF"] = str(self.conf)
        # Snakemake's SLURM executor reads USER (to look for an account).
        env["USER"] = env.get("USER") or pwd.getpwuid(os.getuid()).pw_name
        self.env = env

    def logs_text(self):
        return "".join(_tail(p) for p in self.logs)

    def run(self, *args, timeout=30):
        return subprocess.run(list(args), env=self.env, capture_output=True, text=True,
                              timeout=timeout)

    def write_conf(self):
        r = self.root
        # The node as slurmd finds it (name, CPUs, memory), so that it registers as configured.
        found = dict(f.split("=", 1) for f in
                     self.run(BIN["slurmd"], "-C").stdout.split() if "=" in f)
        self.node = found["NodeName"]
        ctld_port, slurmd_port = _free_ports(2)
        self.conf.write_text(f"""\
ClusterName=demtest
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.socket}
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
# One line per finished job: the record the test checks.
JobCompType=jobcomp/filetxt
JobCompLoc={self.jobcomp}
ReturnToService=2
# Without accounting, Snakemake asks scontrol for a job's state: keep finished jobs listed.
MinJobAge=3600
StateSaveLocation={r / "state"}
SlurmdSpoolDir={r / "spool"}
SlurmctldPidFile={self.pid_files["slurmctld"]}
SlurmdPidFile={self.pid_files["slurmd"]}
SlurmctldLogFile={r / "slurmctld.log"}
SlurmdLogFile={r / "slurmd.log"}
SlurmctldDebug=info
SlurmdDebug=info
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={found["CPUs"]} RealMemory={found["RealMemory"]} State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
""")

    def wait_for(self, what, predicate, timeout=START_TIMEOUT_S):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return
            time.sleep(0.2)
        pytest.fail(f"test cluster: {what} within {timeout} s\n{self.logs_text()}")

    def start(self):
        for d in ("state", "spool"):
            (self.root / d).mkdir()
        self.munge_dir.mkdir()
        shutil.chown(self.munge_dir, "munge", "munge")
        self.munge_dir.chmod(0o711)   # munged wants its socket directory searchable by all
        self.write_conf()

        m = self.munge_dir
        proc = subprocess.run(
            [BIN["munged"], f"--socket={self.socket}", f"--pid-file={m / 'munged.pid'}",
             f"--log-file={m / 'munged.log'}", f"--seed-file={m / 'munged.seed'}"],
            user="munge", group="munge", extra_groups=[], env=self.env,
            capture_output=True, text=True, timeout=30)
        if proc.returncode != 0:
            pytest.fail(f"munged did not start ({proc.returncode}): {proc.stderr}\n{self.logs_text()}")
        self.wait_for("munged made no socket", self.socket.exists)

        for daemon in ("slurmctld", "slurmd"):
            proc = self.run(BIN[daemon], "-f", str(self.conf))
            if proc.returncode != 0:
                pytest.fail(f"{daemon} did not start ({proc.returncode}): {proc.stdout}{proc.stderr}\n"
                            f"{self.logs_text()}")
            self.wait_for(f"{daemon} wrote no pid file", self.pid_files[daemon].exists)

        def node_idle():
            out = self.run(BIN["sinfo"], "-h", "-N", "-o", "%N %T").stdout.split()
            return out == [self.node, "idle"]
        self.wait_for(f"node {self.node} not idle in sinfo", node_idle)

    def stop(self):
        """Cancels what is left in the queue, stops the daemons by PID, then ends any process
        still started by this cluster (its environment carries this cluster's SLURM_CONF).
        Returns a description of what had to be killed or could not be stopped."""
        problems = []
        if self.pid_files["slurmctld"].exists():
            try:
                ids = self.run(BIN["squeue"], "-h", "-o", "%i").stdout.split()
                if ids:
                    self.run(BIN["scancel"], *ids)
                    deadline = time.monotonic() + STOP_TIMEOUT_S
                    while time.monotonic() < deadline and \
                            self.run(BIN["squeue"], "-h", "-o", "%i").stdout.split():
                        time.sleep(0.5)
            except subprocess.TimeoutExpired:
                problems.append("squeue/scancel timed out")
        for name, pid_file in self.pid_files.items():
            pid = _read_pid(pid_file)
            if pid is None or not _alive(pid):
                continue
            os.kill(pid, signal.SIGTERM)
            deadline = time.monotonic() + STOP_TIMEOUT_S
            while _alive(pid) and time.monotonic() < deadline:
                time.sleep(0.1)
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
                problems.append(f"{name} (pid {pid}) ignored SIGTERM, killed")
        for pid in _processes_with_env("SLURM_CONF", self.conf):
            problems.append(f"left-over process {pid} killed")
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.2)
        left = _processes_with_env("SLURM_CONF", self.conf)
        if left:
            problems.append(f"processes still running: {left}")
        return problems


@pytest.fixture
def slurm_cluster(tmp_path_factory, request):
    if os.geteuid() != 0:
        pytest.fail("the test cluster runs its daemons as root (SlurmUser=root) and munged as munge")
    root = tmp_path_factory.mktemp("slurm")
    cluster = Cluster(root)
    if len(str(cluster.socket)) > 100:
        pytest.fail(f"munge socket path too long for a Unix socket: {cluster.socket}")

    # munged (user munge) must reach its directory: make the private pytest directories above it
    # searchable (not readable) while the cluster runs, and put their modes back afterwards.
    modes = {}
    for d in [root, *root.parents]:
        mode = stat.S_IMODE(d.stat().st_mode)
        if mode & 0o001 == 0:
            modes[d] = mode
            d.chmod(mode | 0o011)

    def finish():
        problems = cluster.stop()
        for d, mode in modes.items():
            d.chmod(mode)
        assert not problems, "test cluster teardown: " + "; ".join(problems)

    request.addfinalizer(finish)
    cluster.start()
    return cluster


def _job_stats(log):
    """Snakemake's planned job count per rule (the 'Job stats' table)."""
    m = re.search(r"^Job stats:\n.*\n-+.*\n((?:.*\n)*?)total\s+(\d+)", log, re.M)
    assert m, "no 'Job stats' table in the Snakemake log:\n" + log[-4000:]
    counts = Counter()
    for line in m.group(1).splitlines():
        name, count = line.split()[:2]
        counts[name] = int(count)
    assert sum(counts.values()) == int(m.group(2))
    return counts


def _jobs(log):
    """Every job Snakemake started: (local, rule, jobid, threads, resources, info block)."""
    jobs = []
    for m in re.finditer(r"^(local)?rule (\w+):\n((?:    .*\n)+)", log, re.M):
        block = m.group(3)
        jobid = int(re.search(r"^    jobid: (\d+)$", block, re.M).group(1))
        threads = re.search(r"^    threads: (\d+)$", block, re.M)
        res = re.search(r"^    resources: (.*)$", block, re.M)
        resources = dict(kv.split("=", 1) for kv in res.group(1).split(", ")) if res else {}
        jobs.append((bool(m.group(1)), m.group(2), jobid,
                     int(threads.group(1)) if threads else 1, resources, block))
    return jobs


def _jobcomp_records(path):
    """jobcomp/filetxt: one line of KEY=VALUE fields per finished job, keyed by JobId."""
    records = {}
    if path.exists():
        for line in path.read_text().splitlines():
            fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
            if "JobId" in fields:
                records[fields["JobId"]] = fields
    return records


def test_smoke_pipeline_runs_every_job_through_slurm(slurm_cluster, dem, tmp_path):
    results = tmp_path / "results"
    # the smoke profile, with the accuracy-cost study and the stability map kept small
    small = tmp_path / "small_studies.yaml"
    small.write_text(yaml.safe_dump(SMALL_STUDIES))
    side = tmp_path / "two_threads"
    side.mkdir()
    (side / "Snakefile").write_text(TWO_THREAD_SNAKEFILE)
    started = time.monotonic()
    # Targets come first: Snakemake appends the profile's options to the command line, so
    # after a `--` they would be read as targets.
    side_proc = subprocess.Popen(
        [sys.executable, "-m", "snakemake", "cpus.txt", "--profile", str(REPO / "profiles" / "slurm")],
        cwd=side, env=slurm_cluster.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "snakemake", "all", "--profile", "profiles/slurm",
             "--configfile", "studies/config.yaml", str(small),
             "--config", "profile=smoke", f"results={results}"],
            cwd=REPO, env=slurm_cluster.env, capture_output=True, text=True,
            timeout=PIPELINE_TIMEOUT_S,
        )
        side_log, _ = side_proc.communicate(timeout=120)
    finally:
        if side_proc.poll() is None:
            side_proc.kill()
            side_proc.wait()
    wall = time.monotonic() - started
    log = proc.stdout + proc.stderr
    context = f"\n{log[-6000:]}\n{slurm_cluster.logs_text()}"
    assert proc.returncode == 0, f"snakemake failed ({proc.returncode}) after {wall:.0f} s{context}"
    assert side_proc.returncode == 0, f"two-thread workflow failed:\n{side_log[-3000:]}"
    # The 2-thread rule got 2 CPUs from SLURM and ran with 2 threads.
    assert (side / "cpus.txt").read_text().split() == ["2", "2"]
    records = _jobcomp_records(slurm_cluster.jobcomp)
    [side_id] = re.findall(r"has been submitted with SLURM jobid (\d+)", side_log)
    side_rec = records.pop(side_id)
    assert re.fullmatch(r"snakejob_two_threads_\d+", side_rec["Name"]), side_rec
    assert side_rec["ProcCnt"] == "2", side_rec
    assert side_rec["JobState"] == "COMPLETED", side_rec

    jobs = _jobs(log)
    stats = _job_stats(log)
    assert Counter(rule for _, rule, *_ in jobs) == stats, (stats, jobs)

    # Every output of `all` exists.
    [all_job] = [j for j in jobs if j[1] == "all"]
    inputs = re.search(r"^    input: (.*)$", all_job[5], re.M).group(1).split(", ")
    assert len(inputs) >= 9, inputs
    for f in inputs:
        assert Path(f).is_file() and Path(f).stat().st_size > 0, f
        assert Path(f).is_relative_to(results), f

    # Only `all` (no command) ran in the Snakemake process itself; every other job was
    # submitted, and the controller recorded it as a completed SLURM job of that rule.
    assert [rule for local, rule, *_ in jobs if local] == ["all"], jobs
    submitted = {int(a): b for a, b in
                 re.findall(r"Job (\d+) has been submitted with SLURM jobid (\d+)", log)}
    slurm_jobs = [j for j in jobs if not j[0]]
    assert slurm_jobs, "no job was run"
    assert len(records) == len(slurm_jobs), (
        f"{len(slurm_jobs)} Snakemake jobs, {len(records)} SLURM job records{context}")
    for _, rule, jobid, threads, resources, _ in slurm_jobs:
        assert jobid in submitted, f"{rule} (job {jobid}) not submitted to SLURM"
        rec = records.get(submitted[jobid])
        assert rec is not None, f"no SLURM record of {rule} (SLURM job {submitted[jobid]})"
        what = f"{rule}, SLURM job {submitted[jobid]}: {rec}"
        assert rec["Name"] == f"snakejob_{rule}_{jobid}", what
        assert rec["JobState"] == "COMPLETED" and rec["ExitCode"] == "0:0", what
        assert int(rec["ProcCnt"]) == threads, what
        assert rec["TimeLimit"] == resources["runtime"], what
        assert f"mem={resources['mem_mb']}M" in rec["Tres"].split(","), what
    assert Counter(r["Name"].split("_", 1)[1].rsplit("_", 1)[0] for r in records.values()) == \
        stats - Counter({"all": 1})

    # This run's SLURM job logs, which the executor writes under the repository's
    # .snakemake/slurm_logs (job ids start again at 1 on every test cluster).
    for slurm_id in submitted.values():
        for f in (REPO / ".snakemake" / "slurm_logs").glob(f"rule_*/{slurm_id}.log"):
            f.unlink()
    print(f"smoke pipeline through SLURM: {len(slurm_jobs)} jobs, {wall:.0f} s")
