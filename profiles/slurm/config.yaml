# Cluster profile for Snakemake's SLURM executor plugin (`pip install snakemake-executor-plugin-slurm`
# on the login node, best in a venv of its own: with the plugin installed every `snakemake` start
# queries Slurm). Every trade-space case is its own sbatch job.
# Checked against a real single-node Slurm (Debian's slurm-wlm 22.05 with munge, no accounting
# database) by .ci/slurm/run.sh (the plugin in .venv-slurm); on a site cluster set slurm_partition
# (and drop slurm-no-account / slurm-status-command when the site has accounting).
executor: slurm
jobs: 100
keep-going: true
rerun-incomplete: true
latency-wait: 60
# Without slurmdbd `sacct` answers "accounting storage is disabled": the plugin then asks `squeue`,
# which sees finished jobs for MinJobAge seconds (600 in .ci/slurm/setup.sh's slurm.conf).
slurm-status-command: squeue
slurm-no-account: true
slurm-init-seconds-before-status-checks: 5
seconds-between-status-checks: 5
default-resources:
  slurm_partition: "short"
  runtime: 30
  mem_mb: 2000
  cpus_per_task: 1
