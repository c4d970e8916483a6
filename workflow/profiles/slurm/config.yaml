# Snakemake profile for SLURM clusters (snakemake-executor-plugin-slurm):
#   snakemake --profile workflow/profiles/slurm [--configfile config/paper.yaml]
# docs/clusters.md explains each choice. Replace the placeholders (<...>) first.
executor: slurm
jobs: 100                      # SLURM jobs queued at once
latency-wait: 60               # a network file system may show a finished job's files late
rerun-incomplete: true         # a run that was killed resumes; finished chunks are kept
printshellcmds: true
# Job status: sacct (the default) needs the accounting daemon slurmdbd. Without it, use squeue
# (and a MinJobAge in slurm.conf long enough that finished jobs stay visible):
# slurm-status-command: squeue
default-resources:
  slurm_partition: "<partition>"     # sinfo -s lists them
  # slurm_account: "<account>"       # where the cluster asks for one (sacctmgr show assoc user=$USER)
  runtime: 60                        # minutes
  mem_mb_per_cpu: 1000
  cpus_per_task: 1
set-resources:
  sweep:
    # Each chunk is one MPI job of `tasks` ranks, one CPU each; srun starts them through
    # Slurm's PMI-2 (mpi4py must be built against an MPI that speaks it: docs/clusters.md).
    # HDF5 file locking is also switched off by the workflow for every job. --kill-on-bad-exit:
    # a task that dies ends the step (srun's default lets the others wait until the time limit;
    # docs/reliability.md).
    mpi: "srun --mpi=pmi2 --kill-on-bad-exit=1 --export=ALL,HDF5_USE_FILE_LOCKING=FALSE"
    tasks: 32
    cpus_per_task: 1
    mem_mb_per_cpu: 1000
    runtime: 240
  merge:
    mem_mb: 8000
    runtime: 120
