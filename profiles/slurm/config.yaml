# Example cluster profile: needs `pip install snakemake-executor-plugin-slurm` on the login node.
# Every per-log fit and every trade-space case is its own job, so they spread over the cluster.
executor: slurm
jobs: 100
keep-going: true
rerun-incomplete: true
latency-wait: 60
default-resources:
  slurm_partition: "short"
  runtime: 30
  mem_mb: 2000
  cpus_per_task: 1
