# Local defaults: `snakemake` picks this profile up through the Makefile (--profile profiles/default).
# On a cluster, make a profile beside it (see README "Running on a cluster").
cores: 2
keep-going: true          # a failing job never stops the independent ones (failure policy)
rerun-incomplete: true
quiet: [rules]            # progress and the verdict on the terminal; each job's detail is in its log
show-failed-logs: true
latency-wait: 5
