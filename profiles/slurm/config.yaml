# Snakemake 7 profile: every job of the pipeline but `all` (which has no command) runs as a
# SLURM batch job.  Use (targets first, see README "Sweeps on a cluster"):
#   snakemake all --profile profiles/slurm --config profile=preview
#
# Executor: Snakemake's own SLURM executor (`slurm: true`) rather than the generic
# `cluster: "sbatch ..."` mode.  It submits each job with sbatch and then asks SLURM for the
# job's state (sacct, or scontrol where accounting is disabled), so a job that SLURM ends (time
# limit, memory, node failure, scancel) is reported as failed.  The generic mode only watches for
# marker files that the job script writes itself: a job killed by SLURM writes none and the
# workflow waits for ever unless a separate status script is supplied; it also polls only every
# 10 s.  Inside its allocation the rule runs under `srun -n1`, so it is also a step of its job.
# Job logs: .snakemake/slurm_logs/rule_NAME/JOBID.log.  The executor reads USER from the
# environment (`export USER=$(id -un)` where it is not set).
#
# Threads: the executor passes each job's `threads` as `sbatch --cpus-per-task`; run_case gets the
# fidelity profile's `threads` (1 for smoke, 2 for preview and paper), build_solver 2.
#
# Site settings are resources: slurm_partition, slurm_account (and constraint).  Without them the
# cluster's default partition is used, and the account of the user's recent jobs if sacct finds
# one.  A --default-resources or --set-resources given on the command line replaces the list of
# the same name below, so repeat its entries, e.g.
#   --default-resources runtime=10 mem_mb=500 slurm_partition=NAME slurm_account=NAME
# or copy this directory and add them to `default-resources` (README, "Sweeps on a cluster").

slurm: true

# Jobs submitted or running at the same time; SLURM queues what does not fit.
jobs: 20

# Job-state queries per second.  With `slurm: true` Snakemake replaces any value above 1 by 0.03
# (one query every 33 s), so 1 is the most it allows; a round queries every active job once.
max-status-checks-per-second: 1

# Every job: 10 min wall time (sbatch -t, in minutes) and 500 MiB (sbatch --mem).  Scenes,
# figures, tables and smoke runs need far less of both.
default-resources:
  - runtime=10
  - mem_mb=500

# Solver runs of the preview and paper profiles take hours (the paper's fill at 1 g alone needs
# >= 4e6 steps).  Compiling the solver (every contact-law combination is instantiated) takes
# about 1.1 GB per compiler process (stages/simulation.cpp, measured) and runs 2 of them.
set-resources:
  - run_case:runtime=1440
  - build_solver:runtime=30
  - build_solver:mem_mb=4000

# Outputs written on a compute node can reach the submit host's view of a network file system
# late; Snakemake waits this many seconds for them before calling a job failed.
latency-wait: 60
