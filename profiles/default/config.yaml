# Local defaults: `snakemake` picks this profile up through the Makefile (--profile profiles/default).
# On a cluster, make a profile beside it (see README "Running on a cluster").
cores: 2
keep-going: true          # a failing job never stops the independent ones (failure policy)
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
latency-wait: 5
